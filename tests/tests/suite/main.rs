//! Contact, Neo-Hookean pads, textbook models, the language reference's examples, located
//! errors, the source tree's rules and the twin's property tests.
//!
//! The crate's tests are three binaries, so that they build side by side and each links once;
//! one module: `cargo test -p bgdsl-tests --test suite -- MODULE::`.

mod contact;
mod contact_friction;
mod contact_neo_hookean;
mod contact_options;
mod language_examples;
mod located_errors;
mod neo_hookean;
mod neo_hookean_inversion;
mod structure;
mod textbook_agreement;
mod textbook_analytic;
mod textbook_causality;
mod textbook_equations;
mod textbook_power;
mod twin_proptest;
