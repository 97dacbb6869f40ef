//! `bgsim paper --out DIR`: the five CSVs, the figures (PNG and SVG) and the summary, checked
//! against figures computed another way: CONVENTIONS §1's static deflection, the run-time twin
//! with the exact (matrix-exponential) method, and linearity between cases.

use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Output};

const CASES: [&str; 5] = ["case1", "case3_undamped", "case3_damped", "case4", "case5"];

fn bgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(args)
        .output()
        .expect("bgsim runs")
}

fn check(o: &Output) {
    assert!(
        o.status.success(),
        "bgsim failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A CSV as a header and rows of strings.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// The summary, keyed by case, then by column.
fn summary(dir: &Path) -> (Vec<String>, HashMap<String, HashMap<String, String>>) {
    let (header, rows) = read_csv(&dir.join("summary.csv"));
    let order = rows.iter().map(|r| r[0].clone()).collect();
    let map = rows
        .into_iter()
        .map(|r| {
            let row = header.iter().cloned().zip(r.iter().cloned()).collect();
            (r[0].clone(), row)
        })
        .collect();
    (order, map)
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    row[col]
        .parse()
        .unwrap_or_else(|e| panic!("{col} = {}: {e}", row[col]))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn paper_writes_csvs_figures_and_a_summary_that_agrees_with_independent_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let o = bgsim(&["paper", "--out", out.to_str().unwrap()]);
    check(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);

    // The five CSVs: `t` first, then the model's outputs in declared order, one row per 0.01 s.
    for case in CASES {
        let (header, rows) = read_csv(&out.join(format!("{case}.csv")));
        assert_eq!(header[..4], ["t", "r4.ux", "r4.uy", "energy"], "{case}");
        assert!(header.iter().any(|h| h == "pad.n0.ux") && header.iter().any(|h| h == "r7.uy"));
        assert_eq!(rows.len(), 1001, "{case}");
        assert_eq!(rows.last().unwrap()[0], "10", "{case}");
        assert!(rows.iter().all(|r| r.len() == header.len()), "{case}");
    }

    // At least five figures, each as a PNG and an SVG of the same stem.
    let mut pngs = 0;
    for entry in std::fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "png") {
            pngs += 1;
            let bytes = std::fs::read(&path).unwrap();
            assert!(bytes.len() > 10_000, "{} is nearly empty", path.display());
            assert_eq!(bytes[..8], *b"\x89PNG\r\n\x1a\n", "{}", path.display());
            let svg = std::fs::read_to_string(path.with_extension("svg")).unwrap();
            assert!(
                svg.contains("<svg") && svg.contains("</svg>"),
                "{}",
                path.display()
            );
            assert!(svg.contains("<text"), "{}: no text drawn", path.display());
        }
    }
    assert!(pngs >= 5, "{pngs} PNG figures");
    for stem in [
        "fig06_case1_deformed",
        "fig07_08_case3_r4",
        "fig09_10_case4_vs_case1_r4",
        "fig11_case5_vs_case3_damped",
    ] {
        assert!(out.join(format!("{stem}.png")).exists(), "{stem}.png");
    }

    // The summary: five rows in the paper's order, in the CSV, the Markdown file and stdout.
    let (order, s) = summary(out);
    assert_eq!(order, CASES);
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert_eq!(
        md.lines()
            .filter(|l| l.starts_with("| case") && !l.starts_with("| case |"))
            .count(),
        5
    );
    assert!(stdout.contains(&md), "the summary is printed");

    // Static deflection of case 1: CONVENTIONS §1's independent figures (6 digits).
    let c1 = &s["case1"];
    assert!(rel(num(c1, "static.r4.ux"), -3.25201e-4) < 1e-5);
    assert!(rel(num(c1, "static.r4.uy"), -2.19573e-3) < 1e-5);

    // r4 at 10 s: the slowest mode (1/0.0433 = 23 s) has not settled, so compare with the
    // run-time twin integrated by the exact method (matrix exponential) instead of rodas4.
    let exact = out.join("exact_case1.csv");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/fingertip.bg");
    check(&bgsim(&[
        "simulate",
        model.to_str().unwrap(),
        "--scene",
        "case1",
        "--engine",
        "runtime",
        "--method",
        "exact",
        "--csv",
        exact.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&exact);
    let last = rows.last().unwrap();
    assert_eq!(last[0], "10");
    let at = |name: &str| last[header.iter().position(|h| h == name).unwrap()].parse::<f64>();
    let (ux, uy) = (at("r4.ux").unwrap(), at("r4.uy").unwrap());
    assert!(
        rel(num(c1, "r4.uy"), uy) < 1e-3,
        "{} vs {uy}",
        num(c1, "r4.uy")
    );
    assert!(
        rel(num(c1, "r4.ux"), ux) < 1e-3,
        "{} vs {ux}",
        num(c1, "r4.ux")
    );
    // ... and it is visibly short of the static deflection.
    assert!(num(c1, "r4.uy") / num(c1, "static.r4.uy") < 0.99);

    // Linearity: case3_damped is case1 with a tenth of the force.
    let c3 = &s["case3_damped"];
    for col in ["r4.ux", "r4.uy", "static.r4.uy", "max_u"] {
        assert!(rel(10.0 * num(c3, col), num(c1, col)) < 1e-4, "{col}");
    }
    assert!(rel(100.0 * num(c3, "energy"), num(c1, "energy")) < 1e-4);

    // Without damping the pad overshoots its static deflection; with R = 10 N s/m it creeps.
    let und = &s["case3_undamped"];
    let static_r4 = num(und, "static.r4.ux").hypot(num(und, "static.r4.uy"));
    assert!(num(und, "max_u") > 1.5 * static_r4);
    assert!(num(c3, "max_u") < static_r4);
}
