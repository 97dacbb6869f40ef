//! No code of its own: this crate holds the compile-fail (UI) tests of `bgdsl::model!`'s
//! diagnostics, `tests/ui.rs` over the cases in `cases/<category>/`.
