//! End-to-end tests of the `bgsim` binary: its output formats and exit codes are a contract
//! (CONVENTIONS §5) that scripts and benchmarks rely on.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use bgdsl::System;

const MSD: &str = "../models/mass_spring_damper.bg";

fn bgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("bgsim runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

fn models() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bg"))
        .collect();
    v.sort();
    v
}

/// Parses a CSV written by `simulate`: header and rows as strings.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn numbers(rows: &[Vec<String>]) -> Vec<Vec<f64>> {
    rows.iter()
        .map(|r| r.iter().map(|v| v.parse::<f64>().unwrap()).collect())
        .collect()
}

#[test]
fn methods_lists_every_method_once_a_line() {
    let o = bgsim(&["methods"]);
    assert!(o.status.success());
    let names: Vec<String> = stdout(&o).lines().map(String::from).collect();
    let expected: Vec<String> = bgdsl::integrate::Method::ALL
        .iter()
        .map(|m| m.name().to_string())
        .collect();
    assert_eq!(names, expected);
}

#[test]
fn check_accepts_every_model_file() {
    let files = models();
    assert!(!files.is_empty());
    for f in files {
        let o = bgsim(&["check", f.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{}: {}{}",
            f.display(),
            stdout(&o),
            stderr(&o)
        );
        assert!(stdout(&o).contains("ok"), "{}", stdout(&o));
    }
}

#[test]
fn check_reports_file_line_col_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.bg");
    // Line 3, column 5: an unknown element kind.
    std::fs::write(&bad, "model broken {\n    Se F = 1.0;\n    Q x = 2.0;\n}\n").unwrap();
    let typed = bad.to_str().unwrap();
    let o = bgsim(&["check", typed]);
    assert_eq!(o.status.code(), Some(1));
    // The diagnostics are the command's output (stdout); stderr sums up.
    let out = stdout(&o);
    assert!(out.starts_with(&format!("{typed}:3:5: error: ")), "{out}");
    assert!(stderr(&o).contains("1 error"), "{}", stderr(&o));

    // FILE as typed: a relative path stays relative.
    let o = Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(["check", "broken.bg"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stdout(&o).starts_with("broken.bg:3:5: error: "),
        "{}",
        stdout(&o)
    );

    let o = bgsim(&["check", "does/not/exist.bg"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).starts_with("does/not/exist.bg: error: "));
}

#[test]
fn simulate_writes_header_rows_and_exact_times() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--t-end",
        "1",
        "--dt-out",
        "0.1",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&csv);
    // `t`, then the declared outputs in order.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(MSD);
    let twin = bgdsl_runtime::RuntimeModel::load(&path).unwrap();
    let scene = twin.scene("nominal").unwrap();
    let mut expected = vec!["t".to_string()];
    expected.extend((0..scene.n_outputs()).map(|i| scene.output_name(i).to_string()));
    assert_eq!(header, expected);
    assert_eq!(header[1], "spring.q");
    assert_eq!(rows.len(), 11);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len());
        assert_eq!(r[0], format!("{}", k as f64 * 0.1));
    }
    // The initial state is the first row: spring.q = 0.05.
    assert_eq!(rows[0][1], "0.05");

    // round(T / H) + 1 rows when H does not divide T.
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "undamped",
        "--t-end",
        "1",
        "--dt-out",
        "0.3",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[3][0], format!("{}", 3.0 * 0.3));
}

#[test]
fn simulate_defaults_follow_horizon_and_sample() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    // A declared horizon and sample set T and H.
    let bg = dir.path().join("decay.bg");
    let model = |extra: &str| {
        format!(
            "model decay {{ Sf src = 0.0; 0 j; C cap = 2.0; R res = 0.5; bond src -> j; \
             bond j -> cap; bond j -> res; init cap.q = 1.0; output cap.q; {extra} }}"
        )
    };
    std::fs::write(&bg, model("horizon 2.0; sample 0.5;")).unwrap();
    let o = bgsim(&[
        "simulate",
        bg.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&csv);
    assert_eq!(header, ["t", "cap.q"]);
    let times: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(times, ["0", "0.5", "1", "1.5", "2"]);
    // Without them: 10 s in 100 intervals; a horizon alone gives T / 100.
    std::fs::write(&bg, model("")).unwrap();
    let o = bgsim(&[
        "simulate",
        bg.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 101);
    assert_eq!(rows[1][0], "0.1");
    assert_eq!(rows[100][0], "10");
    std::fs::write(&bg, model("horizon 3.0;")).unwrap();
    let o = bgsim(&[
        "simulate",
        bg.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 101);
    assert_eq!(rows[100][0], format!("{}", 100.0 * (3.0 / 100.0)));
    // The analytic solution q = exp(-t / (R C)) at t = 3, to the default tolerance.
    let q: f64 = rows[100][1].parse().unwrap();
    assert!(
        (q - (-3.0f64).exp()).abs() < 1e-5 * (-3.0f64).exp() + 1e-9,
        "{q}"
    );
}

#[test]
fn simulate_needs_a_scene_when_there_are_several() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = bgsim(&["simulate", MSD, "--csv", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("--scene") && err.contains("nominal, undamped, driven"),
        "{err}"
    );
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nope",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no scene `nope`"), "{}", stderr(&o));
}

#[test]
fn both_engines_agree_on_mass_spring_damper() {
    let dir = tempfile::tempdir().unwrap();
    for (method, extra) in [("rodas4", ["--rtol", "1e-12"]), ("rk4", ["--dt", "0.001"])] {
        let mut runs = Vec::new();
        for engine in ["generated", "runtime"] {
            let csv = dir.path().join(format!("{engine}-{method}.csv"));
            let mut args = vec![
                "simulate",
                MSD,
                "--scene",
                "nominal",
                "--engine",
                engine,
                "--method",
                method,
                "--t-end",
                "2",
                "--csv",
                csv.to_str().unwrap(),
            ];
            args.extend(extra);
            let o = bgsim(&args);
            assert!(o.status.success(), "{engine} {method}: {}", stderr(&o));
            runs.push(read_csv(&csv));
        }
        assert_eq!(runs[0].0, runs[1].0);
        let (a, b) = (numbers(&runs[0].1), numbers(&runs[1].1));
        assert_eq!(a.len(), b.len());
        // Column-wise, relative to the column's max-norm (CONVENTIONS §6).
        for col in 1..a[0].len() {
            let scale = b.iter().fold(0.0f64, |m, r| m.max(r[col].abs()));
            let diff = a
                .iter()
                .zip(&b)
                .fold(0.0f64, |m, (x, y)| m.max((x[col] - y[col]).abs()));
            assert!(
                diff <= 1e-9 * scale.max(f64::MIN_POSITIVE),
                "{method}: column {col}: {diff} vs scale {scale}"
            );
        }
    }
}

#[test]
fn generated_engine_refuses_a_stale_model() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("msd.bg");
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(MSD)).unwrap();
    std::fs::write(&copy, text.replace("param k = 50.0;", "param k = 60.0;")).unwrap();
    let csv = dir.path().join("out.csv");
    let args = |engine: &'static str| {
        vec![
            "simulate".to_string(),
            copy.to_str().unwrap().to_string(),
            "--scene".into(),
            "nominal".into(),
            "--engine".into(),
            engine.into(),
            "--csv".into(),
            csv.to_str().unwrap().to_string(),
        ]
    };
    let a = args("generated");
    let o = bgsim(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    // A copy elsewhere is another file, not a stale build (the real model file is unchanged).
    assert!(
        err.contains("not the compiled-in model file") && err.contains("content hash"),
        "{err}"
    );
    // The run-time engine simulates the modified file, and so does the default engine.
    let a = args("runtime");
    assert!(
        bgsim(&a.iter().map(String::as_str).collect::<Vec<_>>())
            .status
            .success()
    );
    let o = bgsim(&[
        "simulate",
        copy.to_str().unwrap(),
        "--scene",
        "nominal",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn numerical_failure_is_a_clean_error() {
    // verlet does not apply to a damped scene: an integrate::Error, not a panic.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--method",
        "verlet",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("verlet") && !err.contains("panicked"), "{err}");
}

#[test]
fn bad_flags_are_reported_by_clap() {
    let o = bgsim(&["simulate", MSD, "--method", "euler", "--csv", "x.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("rodas4"), "{}", stderr(&o));
    let o = bgsim(&["simulate", MSD, "--dt-out", "-1", "--csv", "x.csv"]);
    assert_eq!(o.status.code(), Some(2));
    let o = bgsim(&["simulate", "--help"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("--t-end"));
}

#[test]
fn generate_check_passes_fresh_and_fails_modified() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("msd.rs");
    let out_s = out.to_str().unwrap();
    let o = bgsim(&["generate", MSD, "-o", out_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("// @generated by `bgsim generate"));
    assert!(text.contains("pub mod nominal"));

    let o = bgsim(&["generate", MSD, "-o", out_s, "--check"]);
    assert!(o.status.success(), "{}", stderr(&o));

    // Rewriting identical bytes leaves the file alone.
    let before = std::fs::metadata(&out).unwrap().modified().unwrap();
    let o = bgsim(&["generate", MSD, "-o", out_s]);
    assert!(o.status.success());
    assert!(stderr(&o).contains("unchanged"));
    assert_eq!(std::fs::metadata(&out).unwrap().modified().unwrap(), before);

    std::fs::write(&out, text.replace("pub mod nominal", "pub mod nominal2")).unwrap();
    let o = bgsim(&["generate", MSD, "-o", out_s, "--check"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("regenerate"), "{}", stderr(&o));

    let missing = dir.path().join("missing.rs");
    let o = bgsim(&["generate", MSD, "-o", missing.to_str().unwrap(), "--check"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!missing.exists());
}

#[test]
fn generate_f32_writes_single_precision_and_refuses_out_of_range_constants() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("msd32.rs");
    let out_s = out.to_str().unwrap();
    let o = bgsim(&["generate", MSD, "-o", out_s, "--precision", "f32"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("--precision f32` from"),
        "the header names the flag"
    );
    assert!(text.contains("pub type Scalar = f32;"));
    assert!(text.contains("impl ::bgdsl::GeneratedScene<f64> for Scene"));

    // 1e40 N/m does not fit f32: an error at the scene, not code that fails to compile.
    let model = dir.path().join("stiff.bg");
    std::fs::write(
        &model,
        "model stiff {\n    1 v;  I mass = 1.0;  C spring { stiffness: 1e40 };\n    \
         bond v -> mass;  bond v -> spring;\n    output spring.q;\n    scene huge { }\n}\n",
    )
    .unwrap();
    let o = bgsim(&[
        "generate",
        model.to_str().unwrap(),
        "-o",
        out_s,
        "--precision",
        "f32",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("stiff.bg:5:11: error: scene `huge`"), "{err}");
    assert!(
        err.contains("beyond the range of f32") && err.contains("generate it in f64"),
        "{err}"
    );
    // The same model is fine in f64.
    let o = bgsim(&["generate", model.to_str().unwrap(), "-o", out_s]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn dot_has_one_edge_per_bond_and_causal_strokes() {
    let o = bgsim(&["dot", MSD, "--scene", "nominal"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dot = stdout(&o);
    assert!(dot.starts_with("digraph "));
    assert!(dot.trim_end().ends_with('}'));
    assert_eq!(dot.matches('{').count(), dot.matches('}').count());
    let edges: Vec<&str> = dot.lines().filter(|l| l.contains(" -> ")).collect();
    assert_eq!(edges.len(), 4, "{dot}");
    for (i, e) in edges.iter().enumerate() {
        assert!(e.contains(&format!("label=\"{}\"", i + 1)), "{e}");
        assert!(e.contains("tee"), "{e}");
        assert!(e.trim_end().ends_with("];"), "{e}");
    }
    let o = bgsim(&["dot", MSD, "--scene", "nope"]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn paper_without_fingertip_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = bgsim(&["paper", "--out", dir.path().to_str().unwrap()]);
    let compiled_in = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../studies/src/engines.rs")
        .to_str()
        .map(|p| {
            std::fs::read_to_string(p)
                .unwrap()
                .contains("fingertip.bg\"")
        })
        .unwrap();
    if compiled_in {
        assert!(o.status.success(), "{}", stderr(&o));
        for case in ["case1", "case3_undamped", "case3_damped", "case4", "case5"] {
            assert!(dir.path().join(format!("{case}.csv")).exists());
        }
    } else {
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains("models/fingertip.bg is not compiled in yet"));
    }
}

#[test]
fn simulate_warns_when_trapezoid_leaves_the_fastest_modes_unresolved() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("trap.csv");
    let run = |dt: &str| {
        bgsim(&[
            "simulate",
            "../models/fingertip.bg",
            "--scene",
            "case3_undamped",
            "--method",
            "trapezoid",
            "--t-end",
            "0.2",
            "--dt",
            dt,
            "--csv",
            csv.to_str().unwrap(),
        ])
    };
    // Undamped pad: spectral radius bound 100 1/s, so h = 0.1 s gives h rho = 10.
    let o = run("0.1");
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains(
            "warning: step 0.1 leaves this scene's fastest modes unresolved with `trapezoid`"
        ) && err.contains("is 10.0"),
        "{err}"
    );
    // h rho = 1: resolved, no warning.
    let o = run("0.01");
    assert!(
        o.status.success() && !stderr(&o).contains("warning"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn simulate_warns_when_an_explicit_step_exceeds_its_stable_limit() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("rk4.csv");
    // case1's fastest mode is -1000 1/s: rk4 is stable below about 2.8 ms.
    let o = bgsim(&[
        "simulate",
        "../models/fingertip.bg",
        "--scene",
        "case1",
        "--method",
        "rk4",
        "--t-end",
        "0.2",
        "--dt",
        "0.01",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains("warning: step 0.01 exceeds the stable limit of `rk4`"),
        "{}",
        stderr(&o)
    );
    let o = bgsim(&[
        "simulate",
        "../models/fingertip.bg",
        "--scene",
        "case1",
        "--method",
        "rk4",
        "--t-end",
        "0.2",
        "--dt",
        "0.001",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}
