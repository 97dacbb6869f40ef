//! Check-time refusals and warnings on legal but hostile values (issue 15): parameters so small
//! or large that a scene's own numbers overflow f64 are refused with the element and the value
//! (item 2); a stored energy without a minimum at its initial state is a warning (the
//! "Energies" trap); `1e400` is out of range, not "invalid" (item 11); rendering is capped.

use bgdsl_codegen::diagnostic::{MAX_SHOWN, Severity, SourceFile};

fn model(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(name);
    std::fs::read_to_string(path).expect("a textbook model")
}

/// `text` with `from` replaced once by `to` (which must occur).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the model");
    text.replacen(from, to, 1)
}

/// The rendered errors of a model that must be refused.
fn refused(file: &str, text: &str) -> String {
    match bgdsl_codegen::compile_text(text) {
        Ok(_) => panic!("{file} compiled"),
        Err(d) => SourceFile::new(file, text).render(&d),
    }
}

/// The `FILE:LINE:COL` where `needle` starts in `text`.
fn at(file: &str, text: &str, needle: &str) -> String {
    let off = text.find(needle).expect("needle in the text");
    let sf = SourceFile::new(file, text);
    let (l, c) = sf.line_col(off);
    format!("{file}:{l}:{c}")
}

#[test]
fn a_tiny_mass_is_refused_at_the_mass() {
    let text = edit(
        &model("hydraulic_piston.bg"),
        "param m = 5.0;",
        "param m = 1e-300;",
    );
    let r = refused("hp.bg", &text);
    let first = r.lines().next().unwrap();
    assert!(
        first.starts_with(&format!("{}: error:", at("hp.bg", &text, "mass = m"))),
        "{r}"
    );
    assert!(
        first.contains("I `mass` has the inertia 1e-300, too large or small"),
        "{r}"
    );
    assert_eq!(r.lines().count(), 1, "one error for the one culprit: {r}");
    assert!(first.contains("rescale the model's units"), "{r}");
}

#[test]
fn a_tiny_rotor_inertia_is_refused_at_the_rotor() {
    let text = edit(
        &model("dc_motor.bg"),
        "param Jr = 2.0e-4;",
        "param Jr = 1e-308;",
    );
    let r = refused("dc.bg", &text);
    assert!(
        r.starts_with(&format!("{}: error:", at("dc.bg", &text, "rotor = Jr"))),
        "{r}"
    );
    assert!(r.contains("I `rotor` has the inertia 1e-308"), "{r}");
}

#[test]
fn a_huge_initial_momentum_is_refused_at_the_inductor() {
    let text = edit(
        &model("series_rlc.bg"),
        "init inductor.p = 0.0;",
        "init inductor.p = 1e308;",
    );
    let r = refused("rlc.bg", &text);
    assert!(
        r.starts_with(&format!(
            "{}: error:",
            at("rlc.bg", &text, "inductor = Lval")
        )),
        "{r}"
    );
    assert!(r.contains("at the initial state"), "{r}");
    assert!(
        r.contains("I `inductor` has the initial state 1e308"),
        "{r}"
    );
}

#[test]
fn moderate_extremes_still_compile() {
    // Stiff but representable: a dashpot of 1e9, a mass of 1e-30, a capacitance of 1e-12.
    for (file, from, to) in [
        ("hydraulic_piston.bg", "param m = 5.0;", "param m = 1e-30;"),
        (
            "series_rlc.bg",
            "param Cval = 1.0e-3;",
            "param Cval = 1e-12;",
        ),
        ("mass_spring_damper.bg", "", ""),
        (
            "fingertip.bg",
            "R D = pad.dashpot(10.0);",
            "R D = pad.dashpot(1e9);",
        ),
    ] {
        let text = model(file);
        let text = if from.is_empty() {
            text
        } else {
            edit(&text, from, to)
        };
        if let Err(d) = bgdsl_codegen::compile_text(&text) {
            panic!("{}", SourceFile::new(file, text.as_str()).render(&d));
        }
    }
}

fn storage_model(law: &str, init: &str) -> String {
    format!(
        "model e {{ Se s = 0.0; 1 j; I m {{ H: {law} }}; R d = 1.0; \
         bond s -> j; bond j -> m; bond j -> d; {init} output m.p; }}"
    )
}

fn warnings(text: &str) -> String {
    let c = match bgdsl_codegen::compile_text(text) {
        Ok(c) => c,
        Err(d) => panic!("{}", SourceFile::new("e.bg", text).render(&d)),
    };
    assert!(c.warnings.iter().all(|w| w.severity == Severity::Warning));
    SourceFile::new("e.bg", text).render_list(&c.warnings)
}

#[test]
fn an_energy_without_a_minimum_is_a_located_warning() {
    for (law, init, why) in [
        ("-p^2/2", "", "< 0: a maximum"),
        ("p^3", "", "an inflection"),
        ("-p^4", "", "a maximum"),
        ("p^2/2 - p^4", "init m.p = 1.0;", "< 0: a maximum"),
    ] {
        let text = storage_model(law, init);
        let w = warnings(&text);
        let loc = at("e.bg", &text, law);
        assert!(
            w.starts_with(&format!(
                "{loc}: warning: the stored energy of I `m` has no minimum"
            )),
            "{law}: {w}"
        );
        assert!(w.contains(why), "{law}: {w}");
        assert_eq!(w.lines().count(), 1, "one warning for one element: {w}");
    }
}

#[test]
fn convex_energies_give_no_warning() {
    for (law, init) in [
        ("p^2/2", ""),
        ("p^4", ""),
        ("0.5*p^2 + 0.25*p^4", "init m.p = 3.0;"),
        ("p^2/2 - p^4", "init m.p = 0.1;"),
        ("cosh(p)", ""),
    ] {
        assert_eq!(warnings(&storage_model(law, init)), "", "{law}");
    }
    for file in ["duffing.bg", "mass_spring_damper.bg", "fingertip.bg"] {
        assert_eq!(warnings(&model(file)), "", "{file}");
    }
}

#[test]
fn a_number_beyond_f64_is_out_of_range() {
    for lit in ["1e400", "1e-400", &"9".repeat(400)] {
        let text = storage_model(&format!("p^2 / {lit}"), "");
        let r = refused("e.bg", &text);
        assert!(
            r.starts_with(&format!(
                "{}: error: number out of range: `{lit}`",
                at("e.bg", &text, lit)
            )),
            "{r}"
        );
    }
    // Subnormal numbers are representable.
    warnings(&storage_model("p^2 / 2 + 1e-320 * p^2", ""));
}

#[test]
fn rendering_is_capped() {
    let text = "@ ".repeat(500);
    let r = refused("junk.bg", &text);
    let lines: Vec<&str> = r.lines().collect();
    assert_eq!(lines.len(), MAX_SHOWN + 1, "{r}");
    let last = lines[MAX_SHOWN];
    assert!(
        last.starts_with(&format!(
            "junk.bg:1:{}: note: and 450 more errors",
            2 * MAX_SHOWN + 1
        )),
        "{last}"
    );
    assert!(last.contains(&format!("only the first {MAX_SHOWN} are shown")));
}

#[test]
fn the_macro_emits_at_most_the_cap_plus_a_count() {
    use std::str::FromStr;
    // 500 unknown element kinds: one error each, inside a model the macro parses.
    let items = "Q x = 1; ".repeat(500);
    let tokens = proc_macro2::TokenStream::from_str(&format!("model junk {{ {items} }}")).unwrap();
    let out = bgdsl_codegen::expand(tokens, None).to_string();
    assert_eq!(out.matches("compile_error").count(), MAX_SHOWN + 1, "{out}");
    assert!(out.contains("and 450 more errors from here on"), "{out}");
}
