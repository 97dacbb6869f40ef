//! The paper's fingertip pad against the independent figures of CONVENTIONS §1.
//!
//! 6 x 2 squares of 5 mm split along bottom-left -> top-right, E = 1000 N/m^2, nu = 0.5,
//! plane stress, t = 5 mm, bottom row fixed: Kf is 28 x 28.

use bgdsl_codegen::fem::{
    Axis, Body, EnvelopeLdl, Fix, FreeSystem, Material, Mesh, Plane, Split, Supports, dof,
};
use nalgebra::{DMatrix, SymmetricEigen};

fn pad() -> Body {
    let mesh = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).unwrap();
    let silicone = Material::new(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap();
    Body::new(mesh, silicone)
}

fn free_pad() -> (Body, FreeSystem) {
    let body = pad();
    let mut s = Supports::new(body.mesh());
    s.fix(&body.mesh().bottom(), Fix::Both).unwrap();
    let free = FreeSystem::new(&body, &s).unwrap();
    (body, free)
}

fn sorted_eigenvalues(k: &DMatrix<f64>) -> Vec<f64> {
    let mut ev: Vec<f64> = SymmetricEigen::new(k.clone())
        .eigenvalues
        .iter()
        .copied()
        .collect();
    ev.sort_by(f64::total_cmp);
    ev
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn mesh_matches_the_papers_scene() {
    let body = pad();
    let m = body.mesh();
    assert_eq!(m.node_count(), 21);
    assert_eq!(m.triangles().len(), 24);
    // r_k = node(k-1, 2); r4 = node(3, 2) = (0.015, 0.01), index 2 * 7 + 3.
    let r4 = m.top_index(3).unwrap();
    assert_eq!(Some(r4), m.grid_node(3, 2));
    assert_eq!(r4, 17);
    assert!((m.nodes()[r4][0] - 0.015).abs() < 1e-15 && (m.nodes()[r4][1] - 0.01).abs() < 1e-15);
    assert_eq!(m.node_at(0.015, 0.01, 1e-9), Some(r4));
}

#[test]
fn unconstrained_k_has_exactly_three_zero_modes() {
    let k = pad().assemble_dense();
    assert_eq!(k.shape(), (42, 42));
    let ev = sorted_eigenvalues(&k);
    let max = ev[41];
    let zeros = ev.iter().filter(|l| l.abs() <= 1e-10 * max).count();
    assert_eq!(zeros, 3, "eigenvalues {ev:?}");
    // The fourth eigenvalue is a genuine deformation mode, far from round-off.
    assert!(ev[3] > 1e-4 * max);
    // The library's LDL^T rank test agrees with the eigenvalue count.
    assert_eq!(EnvelopeLdl::new(&k).zero_modes(), 3);
}

#[test]
fn free_stiffness_figures() {
    let (_, free) = free_pad();
    let kf = free.stiffness();
    assert_eq!(kf.shape(), (28, 28));
    assert!(rel(kf.trace(), 300.0) < 1e-12, "trace {}", kf.trace());
    assert!(rel(kf.norm(), 76.6667) < 1e-4, "Frobenius {}", kf.norm());
    let nnz = kf.iter().filter(|v| **v != 0.0).count();
    assert_eq!(nnz, 230);
    assert_eq!(free.stiffness_triplets().len(), 230);
    let ev = sorted_eigenvalues(kf);
    assert!(rel(ev[0], 0.43261) < 1e-5, "lowest {}", ev[0]);
    assert!(rel(ev[27], 37.9821) < 1e-5, "highest {}", ev[27]);
    // Undamped frequencies with the paper's point mass 0.01 kg.
    let m = free.point_masses(0.01).unwrap();
    assert!(m.iter().all(|&mi| mi == 0.01));
    let (w_lo, w_hi) = ((ev[0] / 0.01).sqrt(), (ev[27] / 0.01).sqrt());
    assert!((w_lo - 6.577).abs() < 5e-4, "{w_lo}");
    assert!((w_hi - 61.630).abs() < 5e-4, "{w_hi}");
}

#[test]
fn case1_static_deflection_of_r4() {
    let (body, free) = free_pad();
    let r4 = body.mesh().top_index(3).unwrap();
    let (ix, iy) = (
        free.free_index(dof(r4, Axis::X)).unwrap(),
        free.free_index(dof(r4, Axis::Y)).unwrap(),
    );
    let mut f = vec![0.0; free.len()];
    f[iy] = -0.01;
    let u = free.solve(&f).unwrap();
    assert!(rel(u[ix], -3.25201e-4) < 1e-5, "ux {}", u[ix]);
    assert!(rel(u[iy], -2.19573e-3) < 1e-5, "uy {}", u[iy]);
    // Two paths: the envelope LDL^T solve and nalgebra's dense Cholesky.
    let chol = free.stiffness().clone().cholesky().expect("Kf is SPD");
    let u2 = chol.solve(&nalgebra::DVector::from_vec(f));
    let scale = u2.amax();
    for k in 0..u.len() {
        assert!((u[k] - u2[k]).abs() <= 1e-12 * scale);
    }
}

#[test]
fn dense_and_triplets_agree() {
    let body = pad();
    let k = body.assemble_dense();
    let t = body.assemble_triplets();
    assert_eq!(t.len(), k.iter().filter(|v| **v != 0.0).count());
    for w in t.windows(2) {
        assert!((w[0].0, w[0].1) < (w[1].0, w[1].1), "sorted and merged");
    }
    for &(r, c, v) in &t {
        assert_eq!(k[(r, c)], v);
    }
}

#[test]
fn damping_fields() {
    let (_, free) = free_pad();
    assert_eq!(free.dashpots(10.0).unwrap(), vec![10.0; 28]);
    assert_eq!(free.dashpots(0.0).unwrap(), vec![0.0; 28]);
    assert!(free.dashpots(-1.0).is_err());
    let m = free.point_masses(0.01).unwrap();
    let c = free.rayleigh(&m, 2.0, 0.5).unwrap();
    let expected = free.stiffness() * 0.5 + DMatrix::from_diagonal_element(28, 28, 0.02);
    assert!((c - expected).amax() < 1e-12);
    assert!(free.rayleigh(&m[..3], 2.0, 0.5).is_err());
}

#[test]
fn load_vectors_of_the_scenes() {
    let (body, free) = free_pad();
    let m = body.mesh();
    let r = |k: usize| m.top_index(k - 1).unwrap();
    // case1 through load_vector equals the hand-placed vector above.
    let f = free.load_vector(&[(r(4), [0.0, -0.01])]).unwrap();
    assert_eq!(f.iter().filter(|v| **v != 0.0).count(), 1);
    assert_eq!(f[free.free_index(dof(r(4), Axis::Y)).unwrap()], -0.01);
    // case5: three nodes; the deflection is symmetric about r4 only up to the mesh's skew.
    let f = free
        .load_vector(&[
            (r(3), [0.0, -0.001]),
            (r(4), [0.0, -0.001]),
            (r(5), [0.0, -0.001]),
        ])
        .unwrap();
    assert!((f.iter().sum::<f64>() + 0.003).abs() < 1e-15);
    let u = free.solve(&f).unwrap();
    assert!(u[free.free_index(dof(r(4), Axis::Y)).unwrap()] < 0.0);
    // A load on the fixed bottom row is refused; a zero one is harmless.
    assert_eq!(
        free.load_vector(&[(0, [0.0, -1.0])]).unwrap_err(),
        bgdsl_codegen::fem::FemError::LoadOnFixedDof {
            node: 0,
            axis: Axis::Y
        }
    );
    assert!(free.load_vector(&[(0, [0.0, 0.0])]).is_ok());
    assert!(free.load_vector(&[(21, [0.0, 1.0])]).is_err());
}
