//! The table form (linear scenes over the table threshold: stencil-run loops and a CSR
//! fallback) against the run-time twin, on a mesh that defeats the stencil runs:
//! `tests/models/shuffled_24x8.bg` (nodes numbered at random, interior nodes off the grid), so
//! nearly every row goes through the compressed-sparse-row fallback. The regular meshes' runs
//! are checked by `generated/tests/suite/tables.rs` and the scaling benchmark.

use bgdsl::System;
use bgdsl_tests::compare_systems;

bgdsl::model!(file = "models/shuffled_24x8.bg");

#[test]
fn csr_fallback_matches_the_twin() {
    let generated = &shuffled::case1::Scene;
    // Emitted in table form (5880 nonzeros > 4096), with the fallback tables present.
    assert_eq!(shuffled::case1::JAC_NNZ, 5880);
    assert!(shuffled::case1::REST_VALUES.len() > 5000);
    let model = bgdsl_runtime::RuntimeModel::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/shuffled_24x8.bg"
    )))
    .unwrap();
    let twin = model.scene("case1").unwrap();
    let n = generated.n_states();
    let scale: Vec<f64> = (0..n)
        .map(|i| match generated.state_kind(i) {
            bgdsl::StateKind::Displacement => 1e-3,
            bgdsl::StateKind::Momentum => 1e-5,
        })
        .collect();
    let a = compare_systems(generated, &twin, &scale, &[], 10.0, 20, 11);
    println!("shuffled 24x8, table form vs twin: {a:?}");
    assert!(a.worst() < 1e-12, "{a:?}");
}
