//! End-to-end tests of `bgsim static`: load steps on the flat punch over the whole pad
//! (exact for CST: the top nodes' displacement `u = F h / (E W t)`), and its refusals.

use std::process::{Command, Output};

fn bgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("bgsim runs")
}

/// models/contact_punch.bg with its push made an input (scene `press`).
fn punch_with_input(dir: &std::path::Path) -> String {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/contact_punch.bg"),
    )
    .unwrap()
    .replace(
        "scene press { push.y = -press; }",
        "scene press { push.y = input; }",
    );
    let path = dir.join("punch.bg");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn load_steps_of_the_flat_punch_are_exact_for_cst() {
    let dir = tempfile::tempdir().unwrap();
    let model = punch_with_input(dir.path());
    let csv = dir.path().join("rest.csv");
    let o = bgsim(&[
        "static",
        &model,
        "--scene",
        "press",
        "--input",
        "push.y=-0.005,-0.01,-0.015",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("3 load steps solved"), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[..2], ["step", "push[punch.y]"]);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (fy, gap, r4) = (col("touch.fy"), col("touch.min_gap"), col("r4.uy"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    for (k, r) in rows.iter().enumerate() {
        let f = 0.005 * (k + 1) as f64;
        assert_eq!(r[0], (k + 1) as f64);
        assert_eq!(r[1], -f);
        // E = 1000, W = 0.03, t = 0.005, h = 0.01.
        let u = f * 0.01 / (1000.0 * 0.03 * 0.005);
        assert!(
            (-r[r4] - u).abs() <= 1e-9 * u,
            "step {k}: {} vs {u}",
            -r[r4]
        );
        assert!((r[fy] - f).abs() <= 1e-12, "step {k}: {}", r[fy]);
        assert!(
            r[gap] > 0.0 && r[gap] <= 2e-4,
            "step {k}: stand-off {}",
            r[gap]
        );
    }
}

#[test]
fn bad_inputs_are_refused_and_leave_the_csv_alone() {
    let dir = tempfile::tempdir().unwrap();
    let model = punch_with_input(dir.path());
    let csv = dir.path().join("rest.csv");
    std::fs::write(&csv, "earlier\n").unwrap();
    let c = csv.to_str().unwrap();
    for (args, expected) in [
        (
            vec!["--csv", c],
            "input `push[punch.y]` has no value; give --input push[punch.y]=V1,V2,...",
        ),
        (
            vec!["--input", "load=1", "--csv", c],
            "has no input `load`; its inputs: push[punch.y]",
        ),
        (
            vec!["--input", "push.y=1,x", "--csv", c],
            "`x` is not a number",
        ),
        (
            vec![
                "--input",
                "push.y=-0.01",
                "--input",
                "push.y=-0.02",
                "--csv",
                c,
            ],
            "given twice",
        ),
        // Pulling the punch away: the contact lets go, nothing holds the punch, and the
        // Jacobian is singular or the barrier has no equilibrium.
        (
            vec!["--input", "push.y=0.01", "--csv", c],
            "no static equilibrium at load step 1 of 1",
        ),
    ] {
        let mut all = vec!["static", model.as_str(), "--scene", "press"];
        all.extend(args);
        let o = bgsim(&all);
        assert_eq!(o.status.code(), Some(1), "{all:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(expected), "{all:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
        assert_eq!(std::fs::read_to_string(&csv).unwrap(), "earlier\n");
    }
}

/// Displacement control: the punch held 0.5 and 1 mm below the pad's top (it starts 0.1 mm
/// above), its push at zero; the reaction is the force that holds it there, and the top
/// nodes' common displacement u gives it exactly for CST: `-reaction = E W t u / h`.
#[test]
fn the_flat_punch_by_indentation_reports_its_reaction() {
    let dir = tempfile::tempdir().unwrap();
    let model = punch_with_input(dir.path());
    let csv = dir.path().join("held.csv");
    let o = bgsim(&[
        "static",
        &model,
        "--scene",
        "press",
        "--hold",
        "touch[punch.y]=-6e-4,-1.1e-3",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header[..3],
        ["step", "push[punch.y]", "reaction[touch[punch.y]]"]
    );
    let r4 = header.iter().position(|h| *h == "r4.uy").unwrap();
    let fy = header.iter().position(|h| *h == "touch.fy").unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2);
    for (r, d) in rows.iter().zip([5e-4, 1e-3]) {
        assert_eq!(r[1], 0.0, "the push is held at zero");
        let u = -r[r4];
        let exact = 1000.0 * 0.03 * 0.005 * u / 0.01;
        assert!(
            (-r[2] - exact).abs() <= 1e-9 * exact,
            "{} vs {exact}",
            -r[2]
        );
        assert!((r[fy] - exact).abs() <= 1e-9 * exact);
        assert!(u > d && u - d <= 2e-4, "u = {u} at d = {d}");
    }
}

#[test]
fn bad_holds_are_refused_with_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let model = punch_with_input(dir.path());
    let csv = dir.path().join("held.csv");
    let c = csv.to_str().unwrap();
    for (args, expected) in [
        (
            vec!["--hold", "touch[roller.y]=-1e-3"],
            "has no state `touch[roller.y]`; hold a displacement state by its name: touch[punch.y], K[r4.x]",
        ),
        (vec!["--hold", "touch[punch.y]"], "expected STATE=V1,V2,..."),
        (
            vec![
                "--hold",
                "touch[punch.y]=-1e-3,-2e-3",
                "--input",
                "push.y=0,0,0",
            ],
            "--input push[punch.y] has 3 values but --hold has 2",
        ),
    ] {
        let mut all = vec!["static", model.as_str(), "--scene", "press", "--csv", c];
        all.extend(args);
        let o = bgsim(&all);
        assert_eq!(o.status.code(), Some(1), "{all:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(expected), "{all:?}: {}", stderr(&o));
        assert!(!csv.exists());
    }
}
