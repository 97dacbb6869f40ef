//! End-to-end tests of `bgsim linearize` and of `bgsim fmu`'s argument checks (the FMU build
//! itself is checked by peers/fmpy/check.sh with FMPy).

use std::process::{Command, Output};

const MSD: &str = "../models/mass_spring_damper.bg";

fn bgsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bgsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("bgsim runs")
}

fn matrix(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

#[test]
fn linearize_writes_the_hand_derived_mass_spring_damper() {
    // x = [mass.p, spring.q], m = 2, k = 50, c = 3 (models/mass_spring_damper.bg):
    // dp/dt = F - k q - c p / m, dq/dt = p / m.
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("msd.json");
    let npz = dir.path().join("msd.npz");
    let o = bgsim(&[
        "linearize",
        MSD,
        "--scene",
        "driven",
        "--u",
        "force=2",
        "--json",
        json.to_str().unwrap(),
        "--npz",
        npz.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("static solve A x = -(B u + c)"), "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(matrix(&v["A"]), [[-1.5, -50.0], [0.5, 0.0]]);
    assert_eq!(matrix(&v["B"]), [[1.0], [0.0]]);
    assert_eq!(v["states"], serde_json::json!(["mass.p", "spring.q"]));
    assert_eq!(v["inputs"], serde_json::json!(["force"]));
    // The equilibrium under F = 2: q = F / k, p = 0.
    let x0: Vec<f64> = v["x0"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        x0[0].abs() < 1e-15 && (x0[1] - 0.04).abs() < 1e-15,
        "{x0:?}"
    );
    let an = &v["analysis"];
    assert_eq!(an["controllability_rank"], 2);
    assert_eq!(an["observability_rank"], 2);
    let bytes = std::fs::read(&npz).unwrap();
    assert_eq!(&bytes[..2], b"PK");
    for member in [
        "A.npy",
        "B.npy",
        "C.npy",
        "D.npy",
        "states.npy",
        "outputs.npy",
    ] {
        assert!(
            bytes.windows(member.len()).any(|w| w == member.as_bytes()),
            "{member} missing"
        );
    }
}

#[test]
fn linearize_errors_name_the_place_and_the_fix() {
    let o = bgsim(&["linearize", MSD, "--scene", "driven", "--u", "forse=1"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no input `forse`; its inputs: force"), "{err}");
    let o = bgsim(&["linearize", MSD, "--scene", "driven", "--at", "t=-1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--at t=2.5"));
    let o = bgsim(&["linearize", MSD, "--scene", "nope"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("has no scene `nope`"));
}

#[test]
fn fmu_refuses_what_fmi_cannot_hold_before_building() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.fmu");
    let out = out.to_str().unwrap();
    let o = bgsim(&[
        "fmu",
        MSD,
        "--scene",
        "driven",
        "-o",
        out,
        "--precision",
        "f32",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("fmi2Real is a double"));
    let o = bgsim(&[
        "fmu",
        "../models/duffing.bg",
        "--scene",
        "driven",
        "-o",
        out,
        "--method",
        "exact",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not linear and autonomous"));
    assert!(!dir.path().join("x.fmu").exists());
}
