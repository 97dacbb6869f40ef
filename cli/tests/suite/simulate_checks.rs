//! `bgsim simulate` on hostile or careless input (issue 15): every run is right, warned, or
//! refused with a message that names the place and the fix; output files are written whole
//! or not at all. docs/CLI.md, "What is refused or warned", is the list these tests follow.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const MSD: &str = "../models/mass_spring_damper.bg";
const FINGERTIP: &str = "../models/fingertip.bg";

fn bgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("bgsim runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn model_text(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

/// A copy of a model file with one replacement, in `dir`.
fn variant(dir: &Path, rel: &str, from: &str, to: &str) -> PathBuf {
    let text = model_text(rel);
    assert!(text.contains(from), "{rel} has no `{from}`");
    let name = Path::new(rel).file_name().unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text.replace(from, to)).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Fails with exit status 1 and a message containing every `needle`.
fn refused(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in:\n{err}");
    }
}

/// A model that passes `check` (every value is finite at the initial state) but whose energy
/// overflows during the run: a unit mass pushed by `1e300 t` has `p = 5e299 t^2`, so the
/// energy `p^2 / 2` is inf from the first sample after t = 0 while the state stays finite.
/// (The issue's own examples, m = 1e-300 and the like, are now refused when the model is
/// checked: codegen/tests/suite/check_values.rs and cli/tests/suite/check_input.rs.)
fn overflowing_model(dir: &Path) -> PathBuf {
    let p = dir.join("overflow.bg");
    std::fs::write(
        &p,
        "model overflow { Se push = 1e300 * t; 1 j; I mass = 1.0; bond push -> j; \
         bond j -> mass; output mass.p, energy; horizon 1; sample 0.1; }",
    )
    .unwrap();
    p
}

#[test]
fn non_finite_outputs_stop_the_run_naming_the_column_and_the_time() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let model = overflowing_model(dir.path());
    for method in ["rodas4", "rk4"] {
        std::fs::write(&csv, "an earlier good file\n").unwrap();
        let o = bgsim(&["simulate", s(&model), "--method", method, "--csv", s(&csv)]);
        refused(
            &o,
            &[
                "error: output `energy`",
                " at t = ",
                "unusable",
                "left untouched",
            ],
        );
        assert_eq!(
            std::fs::read_to_string(&csv).unwrap(),
            "an earlier good file\n",
            "{method}"
        );
        // Whatever rows were kept hold only finite numbers.
        let partial = dir.path().join("out.csv.partial");
        if partial.exists() {
            let text = std::fs::read_to_string(&partial).unwrap();
            for line in text.lines().skip(1) {
                for f in line.split(',') {
                    assert!(f.parse::<f64>().unwrap().is_finite(), "{method}: {line}");
                }
            }
            std::fs::remove_file(&partial).unwrap();
        }
    }
}

#[test]
fn grids_that_collapse_to_one_row_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--t-end",
        "1e308",
        "--csv",
        s(&csv),
    ]);
    refused(&o, &["rows", "--max-rows"]);
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--dt-out",
        "1e-320",
        "--csv",
        s(&csv),
    ]);
    refused(&o, &["rows", "--dt-out"]);
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--dt-out",
        "100",
        "--t-end",
        "10",
        "--csv",
        s(&csv),
    ]);
    refused(&o, &["longer than the run", "only the row at t = 0"]);
    let short = dir.path().join("short.bg");
    std::fs::write(
        &short,
        "model short { Sf src = 0.0; 0 j; C cap = 2.0; R res = 0.5; bond src -> j; \
         bond j -> cap; bond j -> res; init cap.q = 1.0; output cap.q; horizon 1; sample 5; }",
    )
    .unwrap();
    let o = bgsim(&["simulate", s(&short), "--csv", s(&csv)]);
    refused(
        &o,
        &["short.bg: error: the output interval 5 is longer than the run (1 s)"],
    );
    let empty = dir.path().join("empty.bg");
    std::fs::write(&empty, "model empty { }\n").unwrap();
    let o = bgsim(&["simulate", s(&empty), "--csv", s(&csv)]);
    refused(&o, &["empty.bg: error: the scene has no outputs", "output"]);
    assert!(!csv.exists());
}

#[test]
fn grids_above_the_row_limit_are_refused_before_the_run_and_max_rows_raises_it() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    // Refused at once for every kind of method (rodas4 used to stay in its pilot run).
    for method in ["rodas4", "rk4", "exact"] {
        let o = bgsim(&[
            "simulate",
            MSD,
            "--scene",
            "nominal",
            "--method",
            method,
            "--dt-out",
            "1e-300",
            "--csv",
            s(&csv),
        ]);
        refused(&o, &["rows, above the limit of 10000000", "--max-rows"]);
    }
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--t-end",
        "1e9",
        "--dt-out",
        "1e-3",
        "--csv",
        s(&csv),
    ]);
    refused(&o, &["1000000000001 rows", "--max-rows"]);
    // The limit is an option: 11 rows need --max-rows 11.
    let args = |max: &'static str| {
        vec![
            "simulate".to_string(),
            MSD.into(),
            "--scene".into(),
            "nominal".into(),
            "--t-end".into(),
            "1".into(),
            "--dt-out".into(),
            "0.1".into(),
            "--max-rows".into(),
            max.into(),
            "--csv".into(),
            s(&csv).into(),
        ]
    };
    let run = |a: Vec<String>| bgsim(&a.iter().map(String::as_str).collect::<Vec<_>>());
    refused(&run(args("10")), &["11 rows, above the limit of 10"]);
    let o = run(args("11"));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 12);
}

#[test]
fn a_fixed_step_that_no_run_can_finish_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--method",
        "rk4",
        "--dt",
        "1e-300",
        "--csv",
        s(&csv),
    ]);
    refused(&o, &["steps of `rk4`", "larger --dt"]);
}

#[test]
fn csv_equal_to_the_model_file_is_refused_and_the_model_kept() {
    let dir = tempfile::tempdir().unwrap();
    let model = variant(dir.path(), MSD, "param k = 50.0;", "param k = 50.0;");
    let before = std::fs::read_to_string(&model).unwrap();
    // The same file under another spelling too.
    let other = dir.path().join(".").join("mass_spring_damper.bg");
    for csv in [s(&model), s(&other)] {
        let o = bgsim(&["simulate", s(&model), "--scene", "nominal", "--csv", csv]);
        refused(
            &o,
            &["--csv names the model file", "choose another output file"],
        );
        assert_eq!(std::fs::read_to_string(&model).unwrap(), before);
    }
    // `generate -o` as well.
    let o = bgsim(&["generate", s(&model), "-o", s(&model)]);
    refused(&o, &["-o names the model file"]);
    assert_eq!(std::fs::read_to_string(&model).unwrap(), before);
}

#[test]
fn failed_runs_leave_the_earlier_csv_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let good = "t,x\n0,1\n";
    // rk4 beyond its stable step fails before the first sample; verlet does not apply to a
    // damped scene; exact does not apply to a nonlinear one.
    for (model, scene, extra) in [
        (FINGERTIP, "case1", vec!["--method", "rk4", "--dt", "1"]),
        (MSD, "nominal", vec!["--method", "verlet"]),
        ("../models/duffing.bg", "nominal", vec!["--method", "exact"]),
    ] {
        std::fs::write(&csv, good).unwrap();
        let mut args = vec!["simulate", model, "--scene", scene, "--csv", s(&csv)];
        args.extend(extra);
        let o = bgsim(&args);
        refused(&o, &["error: ", "left untouched"]);
        assert_eq!(std::fs::read_to_string(&csv).unwrap(), good, "{model}");
        // Nothing else is left in the folder but, where the run delivered its t = 0 row
        // before failing, a partial file of whole rows: no temporary file.
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        let partial = dir.path().join("out.csv.partial");
        if names.len() == 2 {
            assert_eq!(names, ["out.csv", "out.csv.partial"], "{model}");
            let text = std::fs::read_to_string(&partial).unwrap();
            let header = text.lines().next().unwrap().split(',').count();
            assert!(
                text.lines().all(|l| l.split(',').count() == header),
                "{model}"
            );
            std::fs::remove_file(&partial).unwrap();
        } else {
            assert_eq!(names, ["out.csv"], "{model}");
        }
    }
}

#[test]
fn a_run_that_fails_midway_keeps_its_whole_rows_in_a_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let model = overflowing_model(dir.path());
    let csv = dir.path().join("out.csv");
    let o = bgsim(&["simulate", s(&model), "--csv", s(&csv)]);
    refused(
        &o,
        &["out.csv.partial: note: holds the 1 row computed before the failure"],
    );
    assert!(!csv.exists());
    let text = std::fs::read_to_string(dir.path().join("out.csv.partial")).unwrap();
    let header = text.lines().next().unwrap().split(',').count();
    assert!(text.ends_with('\n'));
    for line in text.lines() {
        assert_eq!(line.split(',').count(), header, "{line}");
    }
}

/// Waits for `child` at most `limit`, then kills it; the exit status, or None when killed.
fn wait_at_most(
    child: &mut std::process::Child,
    limit: Duration,
) -> Option<std::process::ExitStatus> {
    let start = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            return Some(st);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_the_old_csv_and_whole_rows_in_the_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    std::fs::write(&csv, "old\n").unwrap();
    // Long enough that it is still running when interrupted (1e5 rows of 10^8 small steps).
    let mut child = Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args([
            "simulate",
            FINGERTIP,
            "--scene",
            "case3_damped",
            "--method",
            "rk4",
            "--dt",
            "1e-5",
            "--t-end",
            "1000",
            "--dt-out",
            "0.01",
            "--csv",
            s(&csv),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until rows are being written to the temporary file.
    let start = Instant::now();
    loop {
        let tmp_rows = std::fs::read_dir(dir.path()).unwrap().any(|e| {
            let e = e.unwrap();
            e.file_name().to_string_lossy().ends_with(".tmp")
                && e.metadata().unwrap().len() > 100_000
        });
        if tmp_rows {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the run never wrote rows"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let status = wait_at_most(&mut child, Duration::from_secs(120)).expect("bgsim stops on SIGINT");
    assert_eq!(status.code(), Some(130));
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(
        err.contains("interrupted") && err.contains("out.csv.partial: note: holds the"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "old\n");
    let text = std::fs::read_to_string(dir.path().join("out.csv.partial")).unwrap();
    let header = text.lines().next().unwrap().split(',').count();
    assert!(text.ends_with('\n'), "the last row is whole");
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), header, "{line}");
        assert!(f.iter().all(|v| v.parse::<f64>().is_ok()), "{line}");
    }
    let leftovers: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn generate_writes_code_to_stdout_and_messages_to_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("msd.rs");
    let o = bgsim(&["generate", MSD, "-o", s(&file)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "messages go to stderr");
    assert!(stderr(&o).contains("written"));
    let code = std::fs::read(&file).unwrap();
    let body = |b: &[u8]| {
        // The header line names the command, which differs in -o.
        let t = String::from_utf8(b.to_vec()).unwrap();
        t.split_once('\n').unwrap().1.to_string()
    };
    for args in [vec!["generate", MSD], vec!["generate", MSD, "-o", "-"]] {
        let o = bgsim(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(body(&o.stdout), body(&code), "{args:?}");
        assert!(!dir.path().join("-").exists());
    }
    let o = bgsim(&["generate", MSD, "--stats"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("// @generated"));
    assert!(stderr(&o).contains("jac_nnz"), "the table goes to stderr");
    // -o /dev/stdout into a pipe: written, never read (reading it used to wait forever).
    if Path::new("/dev/stdout").exists() {
        let mut child = Command::new(env!("CARGO_BIN_EXE_bgsim"))
            .args(["generate", MSD, "-o", "/dev/stdout"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut out = Vec::new();
        std::io::Read::read_to_end(&mut child.stdout.take().unwrap(), &mut out).unwrap();
        let status = wait_at_most(&mut child, Duration::from_secs(120)).expect("no hang");
        assert!(status.success());
        assert_eq!(body(&out), body(&code));
    }
}

#[test]
fn a_grid_past_its_end_is_refused_and_a_short_one_warned() {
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
        "0.4",
        "--csv",
        s(&csv),
    ]);
    refused(
        &o,
        &[
            "does not divide",
            "past the end",
            "--dt-out 0.3333333333333333",
        ],
    );
    assert!(!csv.exists());
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--t-end",
        "1",
        "--dt-out",
        "0.3",
        "--csv",
        s(&csv),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: the output interval 0.3 does not divide t-end 1"));
    let text = std::fs::read_to_string(&csv).unwrap();
    let last: f64 = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(last <= 1.0);
    // H = T / 100 may put the last row an ulp past T: that is T, no warning.
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--t-end",
        "3",
        "--csv",
        s(&csv),
    ]);
    assert!(
        o.status.success() && !stderr(&o).contains("warning"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn tolerances_outside_their_range_are_refused_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    for bad in ["1e10", "1", "0", "-1e-6", "1e-15", "nan"] {
        let o = bgsim(&[
            "simulate",
            MSD,
            "--scene",
            "nominal",
            "--rtol",
            bad,
            "--csv",
            s(&csv),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--rtol"), "{bad}: {err}");
        assert!(!err.contains("unexpected argument"), "{bad}: {err}");
        if bad != "nan" {
            assert!(err.contains("1e-14 <= rtol < 1"), "{bad}: {err}");
        }
    }
    for ok in ["1e-14", "0.5", "1e-6"] {
        let o = bgsim(&[
            "simulate",
            MSD,
            "--scene",
            "nominal",
            "--t-end",
            "0.1",
            "--rtol",
            ok,
            "--csv",
            s(&csv),
        ]);
        assert!(o.status.success(), "{ok}: {}", stderr(&o));
    }
    // Negative values of any option are read as values, then rejected with a message.
    for (flag, v) in [
        ("--t-end", "-1"),
        ("--dt-out", "-0.5"),
        ("--dt", "-1e-3"),
        ("--atol", "-1e-9"),
    ] {
        let o = bgsim(&[
            "simulate",
            MSD,
            "--scene",
            "nominal",
            flag,
            v,
            "--csv",
            s(&csv),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{flag} {v}: {err}");
        assert!(
            err.contains(&format!("invalid value '{v}' for '{flag}")),
            "{err}"
        );
        assert!(err.contains("is not allowed: the value must be"), "{err}");
    }
    // A tolerance given to a fixed-step method is named as ignored.
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--method",
        "rk4",
        "--rtol",
        "1e-3",
        "--csv",
        s(&csv),
    ]);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("warning: --rtol has no effect on `rk4`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn large_strains_are_warned_naming_the_element_and_the_time() {
    let dir = tempfile::tempdir().unwrap();
    let model = variant(
        dir.path(),
        FINGERTIP,
        "param force = 0.01;",
        "param force = 1e6;",
    );
    let csv = dir.path().join("out.csv");
    let o = bgsim(&["simulate", s(&model), "--scene", "case1", "--csv", s(&csv)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: strain")
            && err.contains("in element ")
            && err.contains("of mesh `pad`"),
        "{err}"
    );
    assert!(
        err.contains(" at t = ") && err.contains("small-strain"),
        "{err}"
    );
    // 0.001 N stays below 5 % everywhere: no warning.
    let o = bgsim(&[
        "simulate",
        FINGERTIP,
        "--scene",
        "case3_damped",
        "--csv",
        s(&csv),
    ]);
    assert!(o.status.success());
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn csv_numbers_are_shortest_round_trip_with_exponents_at_the_extremes() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let model = dir.path().join("tiny.bg");
    // A subnormal, a huge and an ordinary charge decaying slowly: three columns of extremes.
    for (init, expect) in [
        ("1e-310", "1e-310"),
        ("1.5e150", "1.5e150"),
        ("0.25", "0.25"),
    ] {
        std::fs::write(
            &model,
            format!(
                "model tiny {{ Sf src = 0.0; 0 j; C cap = 1.0; R res = 1e12; bond src -> j; \
                 bond j -> cap; bond j -> res; init cap.q = {init}; output cap.q; \
                 horizon 1; sample 0.25; }}"
            ),
        )
        .unwrap();
        let o = bgsim(&["simulate", s(&model), "--csv", s(&csv)]);
        assert!(o.status.success(), "{init}: {}", stderr(&o));
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<Vec<&str>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect())
            .collect();
        assert_eq!(rows[0][1], expect, "{text}");
        let times: Vec<&str> = rows.iter().map(|r| r[0]).collect();
        assert_eq!(times, ["0", "0.25", "0.5", "0.75", "1"]);
        for r in &rows {
            for f in r {
                // Shortest round-trip: at most 24 characters, and parsing and printing again
                // gives the same text.
                assert!(f.len() <= 24, "{f}");
                let v: f64 = f.parse().unwrap();
                let again = format!("{v:?}");
                let again = if again.contains('e') {
                    again
                } else {
                    format!("{v}")
                };
                assert_eq!(&again, f);
            }
        }
    }
}

#[test]
fn the_engine_that_ran_is_stated_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--t-end",
        "0.1",
        "--csv",
        s(&csv),
    ]);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("note: engine: generated"),
        "{}",
        stderr(&o)
    );
    let o = bgsim(&[
        "simulate",
        MSD,
        "--scene",
        "nominal",
        "--t-end",
        "0.1",
        "--engine",
        "runtime",
        "--csv",
        s(&csv),
    ]);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("note: engine: runtime"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_user_file_named_like_a_compiled_model_is_called_another_file_not_a_stale_build() {
    let dir = tempfile::tempdir().unwrap();
    let copy = variant(dir.path(), MSD, "param k = 50.0;", "param k = 60.0;");
    let csv = dir.path().join("out.csv");
    let o = bgsim(&[
        "simulate",
        s(&copy),
        "--scene",
        "nominal",
        "--engine",
        "generated",
        "--csv",
        s(&csv),
    ]);
    refused(
        &o,
        &[
            "is not the compiled-in model file",
            "content hash",
            "--engine runtime",
        ],
    );
    assert!(!stderr(&o).contains("rebuild bgsim"), "{}", stderr(&o));
}

#[test]
fn each_quantity_has_one_column_and_named_nodes_keep_their_names() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let o = bgsim(&[
        "simulate",
        FINGERTIP,
        "--scene",
        "case1",
        "--t-end",
        "0.2",
        "--csv",
        s(&csv),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header[..4], ["t", "r4.ux", "r4.uy", "energy"]);
    let mut seen = std::collections::HashSet::new();
    for h in &header {
        assert!(seen.insert(*h), "column `{h}` twice");
    }
    // Every node of the pad once: 21 nodes, 2 columns each, plus t and energy.
    assert_eq!(header.len(), 2 + 42);
    assert!(header.contains(&"r7.uy") && header.contains(&"pad.n0.ux"));
}

/// `--h-max` bounds the step of every method: rk4 at the default step (the output interval,
/// 0.1 s) is refused as unstable on the undamped pad (h w_max = 6.2 > 2.785), and runs once
/// `--h-max 0.01` caps the step; a non-positive value is refused naming the option.
#[test]
fn h_max_caps_the_step_of_every_method() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let base = [
        "simulate",
        FINGERTIP,
        "--scene",
        "case3_undamped",
        "--method",
        "rk4",
        "--t-end",
        "1",
        "--csv",
        s(&csv),
    ];
    let unstable = bgsim(&base);
    assert_ne!(unstable.status.code(), Some(0), "{}", stderr(&unstable));
    assert!(!csv.exists());
    let mut capped = base.to_vec();
    capped.extend(["--h-max", "0.01"]);
    let o = bgsim(&capped);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows, 1 + 11, "header and the scene sample's 11 rows");
    let mut bad = base.to_vec();
    bad.extend(["--h-max", "-1"]);
    let o = bgsim(&bad);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--h-max"), "{}", stderr(&o));
}

/// `trbdf2` at rtol 1e-9 (atol 1e-11) on the late pulse of `models/rc_loads.bg` takes about
/// 110 000 steps,
/// past the default step limit: the run stops naming `--max-steps` and keeps no CSV; with a
/// higher limit it runs, every row within 10 rtol of the closed-form charge.
#[test]
fn the_step_limit_is_an_option_and_its_error_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let args = |max: Option<&'static str>| {
        let mut a = vec![
            "simulate",
            "../models/rc_loads.bg",
            "--scene",
            "late_pulse",
            "--method",
            "trbdf2",
            "--rtol",
            "1e-9",
            "--atol",
            "1e-11",
            "--csv",
        ];
        a.push(s(&csv));
        if let Some(m) = max {
            a.extend(["--max-steps", m]);
        }
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |a: Vec<String>| bgsim(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let o = run(args(None));
    refused(
        &o,
        &[
            "maximum number of steps (100000)",
            "raise --max-steps, now 100000",
        ],
    );
    assert!(!csv.exists(), "no CSV after a failed run");
    let o = run(args(Some("1000000")));
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let q = header.iter().position(|&h| h == "cap.q").unwrap();
    // q(t) = E(t, 50) - E(t, 51), E(t, t0) = 1 - e^-(t - t0) from t0 on.
    let e = |t: f64, t0: f64| if t >= t0 { -(-(t - t0)).exp_m1() } else { 0.0 };
    let mut worst: f64 = 0.0;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        worst = worst.max((v[q] - (e(v[0], 50.0) - e(v[0], 51.0))).abs());
    }
    // The peak is 0.632: 10 rtol of it.
    assert!(worst <= 10.0 * 1e-9 * 0.632, "worst error {worst:e}");
}
