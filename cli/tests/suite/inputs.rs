//! `bgsim simulate --input` (issue 9, item 4): a scene's `input` sources driven from a CSV
//! table or an expression of `t`. The round trips compare a driven scene with a scene of the
//! same model whose source is the equivalent time function, with rk4 at a fixed step of
//! 0.01 s, so every step ends on the table's rows (0.5, 0.8, 3) and both runs evaluate the
//! same inputs at the same times; and with rodas4 at rtol 1e-10 for the expression.

use std::path::Path;
use std::process::{Command, Output};

const MODEL: &str = "model rc_in {
    Se src = 0.0;
    1 loop;
    R res = 1.0;
    C cap = 1.0;
    bond src -> loop;
    bond loop -> res;
    bond loop -> cap;
    output cap.q, res.f, power, dissipation, energy;
    horizon 3.0;
    sample 0.05;
    scene ramped { src = ramp(2.0, 0.5); }
    scene pulsed { src = pulse(1.0, 0.5, 0.8); }
    scene driven { src = input; }
}
";

fn bgsim(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("bgsim runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Runs two simulations and requires the same header, times, and every column within `tol`
/// of the other relative to that column's max-norm (CONVENTIONS §6).
fn same_output(dir: &Path, a: &[&str], b: &[&str], tol: f64) {
    let mut runs = Vec::new();
    for (k, args) in [a, b].iter().enumerate() {
        let csv = format!("run{k}.csv");
        let mut v = vec!["simulate", "rc_in.bg"];
        v.extend_from_slice(args);
        v.extend(["--csv", &csv]);
        let o = bgsim(dir, &v);
        assert!(o.status.success(), "{v:?}: {}", stderr(&o));
        runs.push(table(&dir.join(&csv)));
    }
    assert_eq!(runs[0].0, runs[1].0);
    let (x, y) = (&runs[0].1, &runs[1].1);
    assert_eq!(x.len(), 61);
    assert_eq!(x.len(), y.len());
    for col in 0..x[0].len() {
        let scale = y.iter().fold(0.0f64, |m, r| m.max(r[col].abs()));
        assert!(
            scale > 0.0 || col == 0,
            "column {col} is all zeros: a vacuous comparison"
        );
        for (r, s) in x.iter().zip(y) {
            assert!(
                (r[col] - s[col]).abs() <= tol * scale,
                "{a:?} vs {b:?}: column {} at t = {}: {} vs {}",
                runs[0].0[col],
                r[0],
                r[col],
                s[col]
            );
        }
    }
}

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rc_in.bg"), MODEL).unwrap();
    dir
}

#[test]
fn a_linear_csv_input_equal_to_a_ramp_gives_the_ramps_output() {
    let dir = setup();
    // ramp(2, 0.5) is linear between these rows.
    std::fs::write(dir.path().join("ramp.csv"), "t,src\n0,0\n0.5,0\n3,5\n").unwrap();
    let rk4 = ["--method", "rk4", "--dt", "0.01"];
    let mut a = vec!["--scene", "driven", "--input", "ramp.csv"];
    a.extend(rk4);
    let mut b = vec!["--scene", "ramped"];
    b.extend(rk4);
    same_output(dir.path(), &a, &b, 1e-9);
}

#[test]
fn a_held_csv_input_equal_to_a_pulse_gives_the_pulses_output() {
    let dir = setup();
    std::fs::write(dir.path().join("pulse.csv"), "t,src\n0,0\n0.5,1\n0.8,0\n").unwrap();
    let rk4 = ["--method", "rk4", "--dt", "0.01"];
    let mut a = vec!["--scene", "driven", "--input", "pulse.csv", "--input-hold"];
    a.extend(rk4);
    let mut b = vec!["--scene", "pulsed"];
    b.extend(rk4);
    same_output(dir.path(), &a, &b, 1e-9);
    // Linear between the same rows is another input: the outputs differ.
    let o = bgsim(
        dir.path(),
        &[
            "simulate",
            "rc_in.bg",
            "--scene",
            "driven",
            "--input",
            "pulse.csv",
            "--method",
            "rk4",
            "--dt",
            "0.01",
            "--csv",
            "linear.csv",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, lin) = table(&dir.path().join("linear.csv"));
    let (_, held) = table(&dir.path().join("run0.csv"));
    assert!((lin[20][1] - held[20][1]).abs() > 1e-3);
}

#[test]
fn an_expression_input_gives_the_same_output_as_the_scenes_time_function() {
    let dir = setup();
    for (expr, scene) in [
        ("src=ramp(2.0, 0.5)", "ramped"),
        ("src=pulse(1, 0.5, 0.8)", "pulsed"),
    ] {
        for method in [
            ["--method", "rk4", "--dt", "0.01"],
            ["--method", "rodas4", "--rtol", "1e-10"],
        ] {
            let mut a = vec!["--scene", "driven", "--input", expr];
            a.extend(method);
            let mut b = vec!["--scene", scene];
            b.extend(method);
            same_output(dir.path(), &a, &b, 1e-9);
        }
    }
}

#[test]
fn a_scene_with_an_input_source_and_no_input_is_an_error_naming_the_source() {
    let dir = setup();
    let o = bgsim(
        dir.path(),
        &[
            "simulate", "rc_in.bg", "--scene", "driven", "--csv", "out.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("rc_in.bg: error: scene `driven` has input source `src` and no value"),
        "{err}"
    );
    assert!(err.contains("--input"), "{err}");
    assert!(!dir.path().join("out.csv").exists());
    // --input on a scene without input sources is refused too.
    let o = bgsim(
        dir.path(),
        &[
            "simulate", "rc_in.bg", "--scene", "ramped", "--input", "src=1", "--csv", "out.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("has no input sources"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn every_bad_input_file_gets_an_error_with_its_file_and_line() {
    let dir = setup();
    std::fs::write(dir.path().join("out.csv"), "an earlier good file\n").unwrap();
    let cases = [
        (
            "unknown.csv",
            "t,src,volts\n0,0,1\n",
            "unknown.csv:1: error: column `volts` is not an input of scene `driven`; its inputs: src",
        ),
        (
            "missing.csv",
            "t,other\n0,0\n",
            "missing.csv:1: error: column `other` is not an input",
        ),
        (
            "only_t.csv",
            "t\n0\n",
            "only_t.csv:1: error: the header names no input",
        ),
        (
            "time.csv",
            "time,src\n0,0\n",
            "time.csv:1: error: the first column must be `t`",
        ),
        (
            "twice.csv",
            "t,src,src\n0,0,0\n",
            "twice.csv:1: error: column `src` appears twice",
        ),
        (
            "back.csv",
            "t,src\n0,0\n1,1\n0.5,2\n",
            "back.csv:4: error: t = 0.5 does not come after the previous row's t = 1",
        ),
        (
            "same.csv",
            "t,src\n0,0\n1,1\n1,2\n",
            "same.csv:4: error: t = 1 does not come after",
        ),
        (
            "nan.csv",
            "t,src\n0,0\n1,NaN\n",
            "nan.csv:3: error: column `src`: NaN is not a finite number",
        ),
        (
            "inf.csv",
            "t,src\n0,0\n1,inf\n",
            "inf.csv:3: error: column `src`: inf is not a finite number",
        ),
        (
            "text.csv",
            "t,src\n0,zero\n",
            "text.csv:2: error: column `src`: `zero` is not a number",
        ),
        (
            "short.csv",
            "t,src\n0,0\n1\n",
            "short.csv:3: error: 1 field where the header has 2",
        ),
        (
            "late.csv",
            "t,src\n0.5,1\n1,1\n",
            "late.csv:2: error: the first row is at t = 0.5, after the start t = 0",
        ),
        ("empty.csv", "", "empty.csv: error: the input file is empty"),
        (
            "header.csv",
            "t,src\n",
            "header.csv:1: error: the header is not followed by any row",
        ),
    ];
    for (name, text, expect) in cases {
        std::fs::write(dir.path().join(name), text).unwrap();
        let o = bgsim(
            dir.path(),
            &[
                "simulate", "rc_in.bg", "--scene", "driven", "--input", name, "--csv", "out.csv",
            ],
        );
        assert_eq!(o.status.code(), Some(1), "{name}");
        let err = stderr(&o);
        assert!(err.contains(expect), "{name}: `{expect}` not in:\n{err}");
        assert_eq!(
            std::fs::read_to_string(dir.path().join("out.csv")).unwrap(),
            "an earlier good file\n",
            "{name}"
        );
        assert!(!dir.path().join("out.csv.partial").exists(), "{name}");
    }
}

#[test]
fn a_missing_file_an_input_given_twice_or_a_broken_expression_is_an_error() {
    let dir = setup();
    std::fs::write(dir.path().join("ok.csv"), "t,src\n0,0\n3,1\n").unwrap();
    for (args, expect) in [
        (
            vec!["--input", "nope.csv"],
            "--input nope.csv: error: no such file",
        ),
        (
            vec!["--input", "ok.csv", "--input", "src=1"],
            "input `src` is already given by ok.csv",
        ),
        (
            vec!["--input", "src=2*step(0.5"],
            "--input src=2*step(0.5: error: at column 11 of the expression: expected `)`, found the end of the expression",
        ),
        (
            vec!["--input", "volts=1"],
            "`volts` is not an input of scene `driven` (its inputs: src)",
        ),
    ] {
        let mut v = vec![
            "simulate", "rc_in.bg", "--scene", "driven", "--csv", "out.csv",
        ];
        v.extend(args);
        let o = bgsim(dir.path(), &v);
        assert_eq!(o.status.code(), Some(1), "{v:?}");
        assert!(
            stderr(&o).contains(expect),
            "`{expect}` not in:\n{}",
            stderr(&o)
        );
    }
}

#[test]
fn a_table_without_a_column_for_an_input_names_the_table_its_header_and_the_input() {
    let dir = setup();
    let two = "model two { Se a = input; Se b = input; 1 j; R r = 1.0; C c = 1.0; \
               bond a -> j; bond b -> j; bond j -> r; bond j -> c; output c.q; }";
    std::fs::write(dir.path().join("two.bg"), two).unwrap();
    std::fs::write(dir.path().join("only_a.csv"), "t,a\n0,1\n").unwrap();
    let o = bgsim(
        dir.path(),
        &[
            "simulate",
            "two.bg",
            "--input",
            "only_a.csv",
            "--csv",
            "out.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("only_a.csv:1: error: the header has no column for `b`"),
        "{}",
        stderr(&o)
    );
    let o = bgsim(
        dir.path(),
        &[
            "simulate",
            "two.bg",
            "--input",
            "only_a.csv",
            "--input",
            "b=0",
            "--csv",
            "two.csv",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn csv_over_the_input_file_is_an_error_that_leaves_it_untouched() {
    let dir = setup();
    std::fs::write(dir.path().join("ok.csv"), "t,src\n0,0\n3,1\n").unwrap();
    let o = bgsim(
        dir.path(),
        &[
            "simulate", "rc_in.bg", "--scene", "driven", "--input", "ok.csv", "--csv", "ok.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--csv names the input file"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("ok.csv")).unwrap(),
        "t,src\n0,0\n3,1\n"
    );
}

#[test]
fn a_table_that_ends_before_the_run_is_held_with_a_warning() {
    let dir = setup();
    std::fs::write(dir.path().join("brief.csv"), "t,src\n0,1\n1,1\n").unwrap();
    let o = bgsim(
        dir.path(),
        &[
            "simulate",
            "rc_in.bg",
            "--scene",
            "driven",
            "--input",
            "brief.csv",
            "--csv",
            "out.csv",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o)
            .contains("brief.csv: warning: the table ends at t = 1, before the end of the run"),
        "{}",
        stderr(&o)
    );
    // Held at 1 V: q = 1 - e^-t at t = 3.
    let (_, rows) = table(&dir.path().join("out.csv"));
    let q = rows.last().unwrap()[1];
    assert!((q - (1.0 - (-3.0f64).exp())).abs() < 1e-5, "{q}");
}
