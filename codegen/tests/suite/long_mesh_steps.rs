//! Compile work on a long mesh must grow linearly with its length (issue 15, item 10): the
//! derivative-causality checks once ran one dependency traversal per fixed-DOF storage, each
//! marking every node of the DAG, so `bgsim check` on a 100000 x 2 pad (200 004 fixed DOFs)
//! did not finish in ten minutes. This counts those traversals' marks and visits
//! (`dag::dependency_steps`) rather than timing them: doubling the mesh's length must about
//! double the count, where the quadratic version quadrupled it.

use bgdsl_codegen::equations::dag::dependency_steps;

/// The long-mesh model of `models/long/make.sh`, `nx` x 2 squares of 5 mm.
fn long_mesh(nx: usize) -> String {
    let x1 = 0.005 * nx as f64;
    format!(
        "model long {{
    param force = 0.01;
    material silicone = elastic {{ E: 1000.0, nu: 0.5, plane: stress, thickness: 0.005 }};
    mesh pad = grid {{ x: 0.0..{x1}, y: 0.0..0.01, cells: {nx} x 2, split: diagonal, material: silicone }};
    fix pad.bottom;
    node r4 = pad.at(0.015, 0.01);
    1 v = pad.dofs;
    C K = pad.stiffness;
    I M = pad.point_mass(0.01);
    R D = pad.dashpot(10.0);
    Se load = pad.top;
    bond load -> v;
    bond v -> K;
    bond v -> M;
    bond v -> D;
    horizon 10.0;
    output r4.ux, r4.uy, energy;
    scene case1 {{ load.r4 = [0.0, -force]; }}
}}"
    )
}

/// The dependency-query work of compiling the `nx` x 2 mesh on this thread, and the size of its
/// scene's DAG.
fn steps(nx: usize) -> (u64, usize) {
    let text = long_mesh(nx);
    let before = dependency_steps();
    let c = bgdsl_codegen::compile_text(&text).expect("the long mesh compiles");
    let after = dependency_steps();
    (after - before, c.scenes[0].dag.len())
}

#[test]
fn dependency_queries_on_a_long_mesh_are_linear() {
    let (s1, n1) = steps(100);
    let (s2, n2) = steps(200);
    let (s4, n4) = steps(400);
    assert!(s1 > 0, "the fixed DOFs' derivative causality is checked");
    // A query clears a mark per node and visits each node at most once, and there are a fixed
    // number of queries per scene: a few DAG sizes, not one per fixed DOF.
    for (s, n) in [(s1, n1), (s2, n2), (s4, n4)] {
        assert!(s <= 16 * n as u64, "{s} steps on a DAG of {n} nodes");
    }
    // Doubling the length about doubles the work (quadratic: four times).
    assert!(s2 * 10 <= s1 * 25, "100 -> 200 squares: {s1} -> {s2} steps");
    assert!(s4 * 10 <= s2 * 25, "200 -> 400 squares: {s2} -> {s4} steps");
}
