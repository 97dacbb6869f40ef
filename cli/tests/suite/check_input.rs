//! `bgsim check` on hostile input (issue 15): deep and long expressions (item 9), huge junk
//! files, invalid UTF-8 and out-of-range numbers (item 11), parameters that make a scene
//! overflow (item 2) and energies without a minimum (a warning, exit status 0).

use std::path::Path;
use std::process::{Command, Output};

fn check(dir: &Path, name: &str, content: &[u8]) -> Output {
    std::fs::write(dir.join(name), content).unwrap();
    Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(["check", name])
        .current_dir(dir)
        .output()
        .expect("bgsim runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

fn model(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../models")
            .join(name),
    )
    .unwrap()
}

fn with_source(expr: &str) -> String {
    format!("model deep {{ Se s = {expr}; 1 j; I m = 1.0; bond s -> j; bond j -> m; }}")
}

#[test]
fn deep_and_long_expressions_never_crash_check() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 5,000 nested parentheses: a located error, no SIGABRT.
    let parens = with_source(&format!("{}1{}", "(".repeat(5000), ")".repeat(5000)));
    let o = check(d, "parens.bg", parens.as_bytes());
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    let out = text(&o.stdout);
    assert!(
        out.starts_with("parens.bg:1:") && out.contains("nested too deeply"),
        "{out}"
    );
    // A 20,000-term sum, 100,000 minus signs and a law with 20,000 terms compile.
    let law: Vec<String> = (0..20_000)
        .map(|k| format!("tanh(f / {})", k + 1))
        .collect();
    for (name, t) in [
        ("sum.bg", with_source(&vec!["1"; 20_000].join("+"))),
        (
            "minus.bg",
            with_source(&format!("{}1", "-".repeat(100_000))),
        ),
        (
            "law.bg",
            format!(
                "model law {{ Se s = 1.0; 1 j; I m = 1.0; R d {{ e: {} }}; \
                 bond s -> j; bond j -> m; bond j -> d; }}",
                law.join(" + ")
            ),
        ),
    ] {
        let o = check(d, name, t.as_bytes());
        assert_eq!(o.status.code(), Some(0), "{name}: {o:?}");
        assert!(text(&o.stdout).starts_with(&format!("{name}: ok")));
    }
}

#[test]
fn a_large_junk_file_prints_a_capped_list() {
    let dir = tempfile::tempdir().unwrap();
    // 2 MB of seeded random printable ASCII and newlines.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let junk: Vec<u8> = (0..2_000_000)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            match state % 97 {
                0..=94 => b' ' + (state % 95) as u8,
                _ => b'\n',
            }
        })
        .collect();
    let o = check(dir.path(), "junk.bg", &junk);
    assert_eq!(o.status.code(), Some(1));
    let out = text(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines.len() <= 51 + 50, "{} lines", lines.len());
    let last = lines.last().unwrap();
    assert!(
        last.starts_with("junk.bg:") && last.contains("more errors from here on"),
        "{last}"
    );
}

#[test]
fn invalid_utf8_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"model m {\n    Se s = 1.0; // caf\xc3\xa9 ".to_vec();
    bytes.extend_from_slice(b"\xff\xfe;\n}\n");
    let o = check(dir.path(), "latin.bg", &bytes);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    // Line 2; the column counts `é` as one character.
    assert!(
        err.starts_with("latin.bg:2:25: error: invalid UTF-8: byte 0xff at byte offset 35"),
        "{err}"
    );
}

#[test]
fn a_number_beyond_f64_says_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    let o = check(dir.path(), "big.bg", with_source("1e400").as_bytes());
    assert_eq!(o.status.code(), Some(1));
    let out = text(&o.stdout);
    assert!(
        out.starts_with("big.bg:1:21: error: number out of range: `1e400`"),
        "{out}"
    );
}

#[test]
fn overflowing_parameters_are_refused_with_element_and_value() {
    let dir = tempfile::tempdir().unwrap();
    for (file, from, to, blame) in [
        (
            "hydraulic_piston.bg",
            "param m = 5.0;",
            "param m = 1e-300;",
            "I `mass` has the inertia 1e-300",
        ),
        (
            "dc_motor.bg",
            "param Jr = 2.0e-4;",
            "param Jr = 1e-308;",
            "I `rotor` has the inertia 1e-308",
        ),
        (
            "series_rlc.bg",
            "init inductor.p = 0.0;",
            "init inductor.p = 1e308;",
            "I `inductor` has the initial state 1e308",
        ),
    ] {
        let t = model(file).replacen(from, to, 1);
        let o = check(dir.path(), file, t.as_bytes());
        assert_eq!(o.status.code(), Some(1), "{file}");
        let out = text(&o.stdout);
        assert!(
            out.starts_with(&format!("{file}:")) && out.contains(blame),
            "{file}: {out}"
        );
    }
}

#[test]
fn an_energy_without_a_minimum_warns_and_passes() {
    let dir = tempfile::tempdir().unwrap();
    for law in ["-p^2/2", "p^3"] {
        let t = format!(
            "model e {{ Se s = 0.0; 1 j; I m {{ H: {law} }}; R d = 1.0;\n\
             bond s -> j; bond j -> m; bond j -> d; }}"
        );
        let o = check(dir.path(), "e.bg", t.as_bytes());
        assert_eq!(o.status.code(), Some(0), "{law}: {o:?}");
        let out = text(&o.stdout);
        assert!(
            out.starts_with("e.bg:1:37: warning: the stored energy of I `m` has no minimum"),
            "{law}: {out}"
        );
        assert!(out.contains("e.bg: ok"), "{out}");
    }
}
