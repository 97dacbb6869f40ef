//! The CST element against a hand computation, and the D matrices against their closed forms.

use bgdsl_codegen::fem::{Cst, Material, Plane};

/// Right triangle (0,0), (1,0), (0,1); E = 1, nu = 0.25, t = 1, plane stress.
///
/// Derivation (element DOFs [u1, v1, u2, v2, u3, v3]):
///
/// - A = 1/2, so 2A = 1.
/// - b1 = y2 - y3 = -1, b2 = y3 - y1 = 1, b3 = y1 - y2 = 0;
///   c1 = x3 - x2 = -1, c2 = x1 - x3 = 0, c3 = x2 - x1 = 1.
/// - B = [[-1, 0, 1, 0, 0, 0], [0, -1, 0, 0, 0, 1], [-1, -1, 0, 1, 1, 0]], i.e. the strain
///   columns are u1: (-1, 0, -1), v1: (0, -1, -1), u2: (1, 0, 0), v2: (0, 0, 1),
///   u3: (0, 0, 1), v3: (0, 1, 0).
/// - D = E/(1 - nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu)/2]]
///   = (16/15) [[1, 1/4, 0], [1/4, 1, 0], [0, 0, 3/8]],
///   so t A D = (1/15) D' with D' = [[8, 2, 0], [2, 8, 0], [0, 0, 3]].
/// - D' times the strain columns: u1: (-8, -2, -3), v1: (-2, -8, -3), u2: (8, 2, 0),
///   v2: (0, 0, 3), u3: (0, 0, 3), v3: (2, 8, 0).
/// - k_ab = (1/15) eps_a . (D' eps_b), e.g. k_u1u1 = (-1)(-8) + (-1)(-3) = 11,
///   k_u1v1 = (-1)(-2) + (-1)(-3) = 5, k_u1v3 = (-1)(2) = -2, k_v2u3 = 1 * 3 = 3.
///
/// Every row sums to zero over x DOFs and over y DOFs (rigid translations), which checks the
/// table below independently.
const HAND: [[f64; 6]; 6] = [
    [11.0, 5.0, -8.0, -3.0, -3.0, -2.0],
    [5.0, 11.0, -2.0, -3.0, -3.0, -8.0],
    [-8.0, -2.0, 8.0, 0.0, 0.0, 2.0],
    [-3.0, -3.0, 0.0, 3.0, 3.0, 0.0],
    [-3.0, -3.0, 0.0, 3.0, 3.0, 0.0],
    [-2.0, -8.0, 2.0, 0.0, 0.0, 8.0],
];

#[test]
fn right_triangle_stiffness_entry_by_entry() {
    let cst = Cst::new([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).unwrap();
    assert_eq!(cst.area(), 0.5);
    let b = cst.b_matrix();
    assert_eq!(b[0], [-1.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    assert_eq!(b[1], [0.0, -1.0, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(b[2], [-1.0, -1.0, 0.0, 1.0, 1.0, 0.0]);
    let m = Material::new(1.0, 0.25, 1.0, Plane::Stress, None).unwrap();
    let k = cst.stiffness(&m);
    for r in 0..6 {
        for c in 0..6 {
            let want = HAND[r][c] / 15.0;
            assert!(
                (k[r][c] - want).abs() < 1e-15,
                "k[{r}][{c}] = {} want {want}",
                k[r][c]
            );
        }
    }
}

#[test]
fn stiffness_scales_with_thickness_and_modulus_not_size() {
    // k_e = t A B^T D B with B ~ 1/length and A ~ length^2: in 2D the element stiffness does
    // not depend on the element size, only on its shape.
    let m = Material::new(3.0, 0.25, 2.0, Plane::Stress, None).unwrap();
    let small = Cst::new([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
        .unwrap()
        .stiffness(&m);
    let big = Cst::new([[5.0, 5.0], [12.0, 5.0], [5.0, 12.0]])
        .unwrap()
        .stiffness(&m);
    for r in 0..6 {
        for c in 0..6 {
            let want = 6.0 * HAND[r][c] / 15.0;
            assert!((small[r][c] - want).abs() < 1e-14);
            assert!((big[r][c] - want).abs() < 1e-13);
        }
    }
}

#[test]
fn clockwise_or_degenerate_corners_have_no_cst() {
    assert!(Cst::new([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]).is_none());
    assert!(Cst::new([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_none());
}

#[test]
fn lumped_mass_is_a_third_of_the_element_mass() {
    let cst = Cst::new([[0.0, 0.0], [2.0, 0.0], [0.0, 3.0]]).unwrap();
    let with = Material::new(1.0, 0.3, 0.1, Plane::Stress, Some(1200.0)).unwrap();
    let without = Material::new(1.0, 0.3, 0.1, Plane::Stress, None).unwrap();
    let m = cst.lumped_mass(&with).unwrap();
    assert!((m - 1200.0 * 0.1 * 3.0 / 3.0).abs() < 1e-12);
    assert_eq!(cst.lumped_mass(&without), None);
}

#[test]
fn plane_stress_d_at_nu_half_uses_engineering_shear() {
    let m = Material::new(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap();
    let d = m.d_matrix();
    let want = [[4.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]];
    for r in 0..3 {
        for c in 0..3 {
            assert!((d[r][c] - 1000.0 / 3.0 * want[r][c]).abs() < 1e-10);
        }
    }
}

#[test]
fn plane_strain_d_closed_form() {
    // nu = 0.25: E/((1 + nu)(1 - 2 nu)) = 1.6 E, so D = 1.6 E [[0.75, 0.25, 0], [0.25, 0.75, 0],
    // [0, 0, 0.25]] = E [[1.2, 0.4, 0], [0.4, 1.2, 0], [0, 0, 0.4]]; the shear entry is G = E/2.5.
    let m = Material::new(10.0, 0.25, 1.0, Plane::Strain, None).unwrap();
    let d = m.d_matrix();
    let want = [[12.0, 4.0, 0.0], [4.0, 12.0, 0.0], [0.0, 0.0, 4.0]];
    for r in 0..3 {
        for c in 0..3 {
            assert!((d[r][c] - want[r][c]).abs() < 1e-12);
        }
    }
}
