//! The macro's error output: every bad option is reported, and the stub beside the errors
//! declares the model's scene modules.

use std::str::FromStr;

fn expand(text: &str) -> String {
    let tokens = proc_macro2::TokenStream::from_str(text).expect("lexes");
    bgdsl_codegen::expand(tokens, None).to_string()
}

const MODEL: &str = "model m { 1 v; I mass = 1.0; C spring { stiffness: 1.0 }; bond v -> mass; bond v -> spring; scene heavy { mass = 2.0; } scene light { } }";

#[test]
fn every_bad_option_is_an_error() {
    let out = expand(&format!(
        "precision = f16, table_threshold = many, colour = blue, {MODEL}"
    ));
    assert_eq!(out.matches("compile_error").count(), 3, "{out}");
    assert!(out.contains("unknown precision `f16`"), "{out}");
    assert!(
        out.contains("expected a number of nonzeros, found `many`"),
        "{out}"
    );
    assert!(out.contains("unknown option `colour`"), "{out}");
    // The model after the options still gets its stub.
    assert!(out.contains("pub mod m"), "{out}");
    assert!(out.contains("pub mod heavy"), "{out}");
}

#[test]
fn a_bad_form_is_an_error_and_each_form_expands() {
    let out = expand(&format!("form = sparse, {MODEL}"));
    assert_eq!(out.matches("compile_error").count(), 1, "{out}");
    assert!(
        out.contains(
            "unknown derivative form `sparse`: expected `auto`, `straight`, `dense`, `tables` or `blocks`"
        ),
        "{out}"
    );
    // Each form of this linear model: dense holds `A_COLS`, tables the stencil helper `at`,
    // straight-line none, and blocks none either: this model's one block, [[0, 1/m], [-k, 0]],
    // has a lane of 0 or ±1 in both parts, so its entries are plain terms (no 2-lane `mul`).
    // The Jacobian is one copy of `A_VALUES` in all four.
    for (form, has) in [
        ("straight", None),
        ("dense", Some("A_COLS")),
        ("tables", Some("fn at")),
        ("blocks", None),
    ] {
        let out = expand(&format!("form = {form}, {MODEL}"));
        assert!(!out.contains("compile_error"), "{form}: {out}");
        assert!(out.contains("* jac = A_VALUES"), "{form}: {out}");
        for other in ["A_COLS", "fn at", "fn mul"] {
            assert_eq!(out.contains(other), has == Some(other), "{form}: {other}");
        }
    }
}

#[test]
fn a_missing_comma_ends_the_options() {
    let out = expand(&format!("precision = f16 table_threshold = 3, {MODEL}"));
    assert_eq!(out.matches("compile_error").count(), 2, "{out}");
    assert!(
        out.contains("expected `,` after the option `precision = ...`"),
        "{out}"
    );
}

#[test]
fn the_error_stub_declares_every_scene_module() {
    let broken = MODEL.replace("bond v -> spring;", "bond v -> sprung;");
    let out = expand(&broken);
    assert_eq!(out.matches("compile_error").count(), 1, "{out}");
    for scene in ["heavy", "light"] {
        assert!(out.contains(&format!("pub mod {scene}")), "{out}");
    }
    assert!(out.contains("pub const N : usize"), "{out}");
    assert!(!out.contains("pub mod nominal"), "{out}");
}

#[test]
fn a_model_without_scenes_stubs_nominal() {
    let out = expand("model m { 1 v; I mass = 1.0; bond v -> mas; }");
    assert!(out.contains("pub mod m"), "{out}");
    assert!(out.contains("pub mod nominal"), "{out}");
}

#[test]
fn scenes_selects_the_scenes_emitted() {
    let out = expand(&format!("scenes = [light], {MODEL}"));
    assert!(!out.contains("compile_error"), "{out}");
    assert!(out.contains("pub mod light"), "{out}");
    assert!(!out.contains("pub mod heavy"), "{out}");
    let both = expand(&format!("scenes = [heavy, light], {MODEL}"));
    assert!(both.contains("pub mod light") && both.contains("pub mod heavy"));
}

#[test]
fn a_scene_the_model_lacks_is_an_error_naming_the_scenes() {
    let out = expand(&format!("scenes = [light, dark], {MODEL}"));
    assert_eq!(out.matches("compile_error").count(), 1, "{out}");
    assert!(
        out.contains("no scene `dark` in model `m`: its scenes are heavy, light"),
        "{out}"
    );
    for bad in [
        "scenes = [], ",
        "scenes = light, ",
        "scenes = [light; heavy], ",
    ] {
        let out = expand(&format!("{bad}{MODEL}"));
        assert_eq!(out.matches("compile_error").count(), 1, "{bad}: {out}");
    }
}
