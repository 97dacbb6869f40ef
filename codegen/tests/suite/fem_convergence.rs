//! Convergence of a CST cantilever to the Timoshenko beam.
//!
//! Setup (also in docs/FEM.md): length L = 5, height h = 1 (L/h = 5), thickness t = 1,
//! E = 1000, nu = 0.3, plane stress; the whole left edge clamped (x and y of every node at
//! x = 0); a tip shear P = 1 downwards on the right edge as the consistent nodal loads of a
//! uniform shear traction P/(h t): P/ny at interior edge nodes and P/(2 ny) at the two corners.
//! The deflection is uy at the right edge's mid-height node.
//!
//! Reference: Timoshenko beam theory, delta = P L^3/(3 E I) + P L/(kappa G A) with
//! I = t h^3/12, A = t h, G = E/(2(1 + nu)), kappa = 5/6 (rectangle). The full clamp and the
//! exact 2D stress field differ from the beam's assumptions by O(h/L), so the ratio tends to a
//! value near (not exactly) 1; CST is stiff in bending (shear locking), so it starts low.

use bgdsl_codegen::fem::{
    Axis, Body, Fix, FreeSystem, Material, Mesh, Plane, Split, Supports, dof,
};

const L: f64 = 5.0;
const H: f64 = 1.0;
const E: f64 = 1000.0;
const NU: f64 = 0.3;
const P: f64 = 1.0;

fn beam_deflection() -> f64 {
    let i = H.powi(3) / 12.0;
    let g = E / (2.0 * (1.0 + NU));
    P * L.powi(3) / (3.0 * E * i) + P * L / (5.0 / 6.0 * g * H)
}

fn fem_deflection(nx: usize, ny: usize) -> f64 {
    let mesh = Mesh::grid((0.0, L), (0.0, H), (nx, ny), Split::Diagonal).unwrap();
    let body = Body::new(
        mesh,
        Material::new(E, NU, 1.0, Plane::Stress, None).unwrap(),
    );
    let mut s = Supports::new(body.mesh());
    s.fix(&body.mesh().left(), Fix::Both).unwrap();
    let free = FreeSystem::new(&body, &s).unwrap();
    let mut f = vec![0.0; free.len()];
    let right = body.mesh().right();
    for (j, &n) in right.iter().enumerate() {
        let share = if j == 0 || j == ny { 0.5 } else { 1.0 };
        f[free.free_index(dof(n, Axis::Y)).unwrap()] -= share * P / ny as f64;
    }
    let u = free.solve(&f).unwrap();
    let mid = body.mesh().grid_node(nx, ny / 2).unwrap();
    -u[free.free_index(dof(mid, Axis::Y)).unwrap()]
}

#[test]
fn cantilever_tip_deflection_converges_to_the_beam() {
    let beam = beam_deflection();
    let meshes = [(8, 2), (16, 4), (32, 8), (64, 16)];
    let mut ratios = Vec::new();
    println!("| mesh | DOFs free | FEM tip deflection | beam | FEM/beam |");
    println!("| --- | --- | --- | --- | --- |");
    for (nx, ny) in meshes {
        let d = fem_deflection(nx, ny);
        let r = d / beam;
        println!(
            "| {nx} x {ny} | {} | {d:.6} | {beam:.6} | {r:.4} |",
            2 * nx * (ny + 1)
        );
        ratios.push(r);
    }
    for w in ratios.windows(2) {
        assert!(
            w[1] > w[0],
            "the ratio must rise with refinement: {ratios:?}"
        );
    }
    assert!(ratios[0] < 0.9, "CST locks on the coarse mesh: {ratios:?}");
    let finest = *ratios.last().unwrap();
    assert!((0.95..=1.02).contains(&finest), "finest ratio {finest}");
}
