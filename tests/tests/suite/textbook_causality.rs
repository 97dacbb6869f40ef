//! The causal strokes of every textbook model, as a reviewed snapshot of the compiler's causal
//! dump (`tests/tests/suite/snapshots/suite__textbook_causality__*.snap`), plus the facts a reviewer checks
//! by eye, asserted: which storage is in derivative causality, which resistors are in
//! conductance causality, and how many states remain.

use bgdsl_tests::textbook;

fn dump(model: &str) -> String {
    let text = std::fs::read_to_string(format!("../models/{model}.bg")).unwrap();
    bgdsl_codegen::compile_text(&text)
        .unwrap_or_else(|d| panic!("{model}: {d:?}"))
        .causal_dump()
}

#[test]
fn causal_dumps_are_as_reviewed() {
    for (model, _) in textbook::SCENES {
        insta::assert_snapshot!(*model, dump(model));
    }
}

/// `(model, derivative-causality storage, conductance-causality resistors)`.
const EXPECTED: &[(&str, &[&str], &[&str])] = &[
    ("mass_spring_damper", &[], &[]),
    ("series_rlc", &[], &[]),
    ("dc_motor", &[], &[]),
    ("quarter_car", &[], &[]),
    // The valve sits between two effort-setting parts (the supply and the chamber).
    ("hydraulic_piston", &[], &["valve"]),
    // Two capacitors on one 0-junction: only one can set its effort.
    ("parallel_capacitors", &["c2"], &["resistor"]),
    ("duffing", &[], &[]),
];

#[test]
fn derivative_and_conductance_causality_where_expected() {
    for &(model, derivative, conductance) in EXPECTED {
        let d = dump(model);
        let storage: Vec<&str> = d
            .lines()
            .filter(|l| l.starts_with("C ") || l.starts_with("I "))
            .collect();
        assert!(!storage.is_empty(), "{model}: no storage in the dump");
        for line in storage {
            let name = line[2..].split(':').next().unwrap();
            let want = if derivative.contains(&name) {
                "derivative causality (eliminated)"
            } else {
                "integral causality (state)"
            };
            assert!(line.ends_with(want), "{model}: {line}");
        }
        for line in d.lines().filter(|l| l.starts_with("R ")) {
            let name = line[2..].split(':').next().unwrap();
            let want = if conductance.contains(&name) {
                "conductance causality (f = e / R)"
            } else {
                "resistance causality (e = R f)"
            };
            assert!(line.ends_with(want), "{model}: {line}");
        }
    }
}

#[test]
fn eliminated_storage_leaves_one_state() {
    let text = std::fs::read_to_string("../models/parallel_capacitors.bg").unwrap();
    let compiled = bgdsl_codegen::compile_text(&text).unwrap();
    for scene in ["nominal", "discharge", "unequal", "driven"] {
        let rt = bgdsl_runtime::RuntimeModel::from_text(&text).unwrap();
        let sc = rt.scene(scene).unwrap();
        assert_eq!(bgdsl::System::n_states(&sc), 1, "{scene}");
        assert_eq!(bgdsl::System::state_name(&sc, 0), "c1.q", "{scene}");
        assert!(compiled.scene(scene).is_some());
    }
}
