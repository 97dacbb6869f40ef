//! `bgsim report --quick`: the work-precision report on a reduced configuration (case1, two
//! tolerances, three runs). Checks the files and what the numbers must show, never a timing.

use std::collections::HashMap;
use std::process::Command;

#[test]
fn quick_report_writes_the_files_and_the_errors_make_sense() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(["report", "--quick", "--out"])
        .arg(dir.path())
        .output()
        .expect("bgsim runs");
    assert!(
        out.status.success(),
        "bgsim report failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "work_precision.csv",
        "work_precision.md",
        "work_precision_case1.png",
        "work_precision_case1.svg",
    ] {
        let p = dir.path().join(f);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{f} missing or empty"
        );
    }

    let text = std::fs::read_to_string(dir.path().join("work_precision.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "model",
            "scene",
            "engine",
            "method",
            "parameter",
            "value",
            "error",
            "final_error",
            "median_s",
            "runs",
            "steps",
            "rejected",
            "f_evals",
            "jac_evals",
            "lu_decomps"
        ]
    );
    let rows: Vec<HashMap<&str, &str>> = lines
        .map(|l| header.iter().copied().zip(l.split(',')).collect())
        .collect();
    let num = |r: &HashMap<&str, &str>, c: &str| -> f64 { r[c].parse().unwrap() };

    for engine in ["generated", "runtime"] {
        // rodas4: the error falls as rtol tightens.
        let mut rodas4: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r["method"] == "rodas4" && r["engine"] == engine)
            .map(|r| (num(r, "value"), num(r, "error")))
            .collect();
        rodas4.sort_by(|a, b| b.0.total_cmp(&a.0));
        assert_eq!(rodas4.len(), 2, "{engine}: {rodas4:?}");
        assert!(rodas4[1].1 < 0.1 * rodas4[0].1, "{engine}: {rodas4:?}");

        // exact on a linear autonomous scene: the reference to round-off. The floor is
        // CONVENTIONS §6's relative error of two double-precision exponentials at ||A|| t ~ 1e4.
        let exact: Vec<f64> = rows
            .iter()
            .filter(|r| r["method"] == "exact" && r["engine"] == engine)
            .map(|r| num(r, "error"))
            .collect();
        assert_eq!(exact.len(), 1, "{engine}");
        assert!(exact[0] <= 1e-11, "{engine}: exact error {}", exact[0]);

        for r in rows.iter().filter(|r| r["engine"] == engine) {
            assert!(num(r, "median_s") > 0.0 && num(r, "f_evals") > 0.0 || r["method"] == "exact");
        }
    }
    // Both engines run the same integrator on the same equations: the same errors up to
    // round-off of the evaluation order.
    for g in rows.iter().filter(|r| r["engine"] == "generated") {
        let rt = rows
            .iter()
            .find(|r| {
                r["engine"] == "runtime" && r["method"] == g["method"] && r["value"] == g["value"]
            })
            .unwrap_or_else(|| panic!("no runtime row for {} {}", g["method"], g["value"]));
        let (a, b) = (num(g, "error"), num(rt, "error"));
        assert!(
            (a - b).abs() <= 0.05 * a.max(b) + 1e-12,
            "{}: {a} vs {b}",
            g["method"]
        );
    }

    let md = std::fs::read_to_string(dir.path().join("work_precision.md")).unwrap();
    assert!(md.contains("### fingertip / case1"), "{md}");
    assert!(
        md.contains("| rodas4 |") && md.contains("| exact | h 0.1 |"),
        "{md}"
    );
    assert!(
        md.contains("`verlet`: method `verlet` does not apply"),
        "{md}"
    );
}
