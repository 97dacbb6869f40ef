//! Property tests: assembled stiffnesses are symmetric PSD with three rigid modes, and no
//! input to the mesh constructors panics.

use bgdsl_codegen::fem::{Body, EnvelopeLdl, Material, Mesh, Plane, Split};
use nalgebra::SymmetricEigen;
use proptest::prelude::*;

fn split() -> impl Strategy<Value = Split> {
    prop_oneof![
        Just(Split::Diagonal),
        Just(Split::AntiDiagonal),
        Just(Split::Alternating)
    ]
}

/// Valid materials away from the near-singular ends (nu -> -1, plane strain nu -> 0.5), where
/// the condition of K grows without bound and "zero" stops being well defined.
fn material() -> impl Strategy<Value = Material> {
    (0.0f64..9.0, -0.9f64..=0.5, 0.001f64..1.0, any::<bool>()).prop_map(|(log_e, nu, t, strain)| {
        let (plane, nu) = if strain {
            (Plane::Strain, nu.min(0.45))
        } else {
            (Plane::Stress, nu)
        };
        Material::new(10f64.powf(log_e), nu, t, plane, None).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn grid_stiffness_is_symmetric_psd_with_three_rigid_modes(
        nx in 1usize..6, ny in 1usize..5,
        x0 in -10.0f64..10.0, lx in 0.2f64..2.0,
        y0 in -10.0f64..10.0, ly in 0.2f64..2.0,
        split in split(), mat in material(),
    ) {
        let mesh = Mesh::grid((x0, x0 + lx), (y0, y0 + ly), (nx, ny), split).unwrap();
        let k = Body::new(mesh, mat).assemble_dense();
        let scale = k.amax();
        prop_assert!((&k - k.transpose()).amax() <= 1e-14 * scale);
        let ev = SymmetricEigen::new(k.clone()).eigenvalues;
        let max = ev.max();
        prop_assert!(ev.min() >= -1e-10 * max, "not PSD: {}", ev.min());
        let zeros = ev.iter().filter(|l| l.abs() <= 1e-10 * max).count();
        prop_assert_eq!(zeros, 3);
        prop_assert_eq!(EnvelopeLdl::new(&k).zero_modes(), 3);
    }

    #[test]
    fn garbage_explicit_meshes_never_panic(
        nodes in prop::collection::vec(
            prop_oneof![
                8 => (-3.0f64..3.0, -3.0f64..3.0).prop_map(|(x, y)| [x, y]),
                1 => Just([f64::NAN, 0.0]),
                1 => Just([0.0, f64::INFINITY]),
                1 => (0i32..3, 0i32..3).prop_map(|(x, y)| [x as f64, y as f64]),
            ],
            0..8,
        ),
        triangles in prop::collection::vec(prop::array::uniform3(0usize..10), 0..8),
    ) {
        if let Ok(mesh) = Mesh::explicit(nodes, triangles) {
            // A valid mesh supports every later step without panicking.
            let _ = (mesh.bottom(), mesh.top(), mesh.left(), mesh.right());
            let _ = mesh.top_index(0);
            let _ = mesh.node_at(0.0, 0.0, 0.1);
            let mat = Material::new(1.0, 0.3, 1.0, Plane::Stress, None).unwrap();
            let k = Body::new(mesh, mat).assemble_dense();
            // Each triangle is a connected piece with 3 rigid modes at most.
            let zero = EnvelopeLdl::new(&k).zero_modes();
            prop_assert!(zero >= 3);
        }
    }

    #[test]
    fn garbage_grids_never_panic(
        x0 in prop_oneof![Just(f64::NAN), -1e300f64..1e300], x1 in -1e300f64..1e300,
        y0 in -1.0f64..1.0, y1 in -1.0f64..1.0,
        nx in 0usize..50, ny in prop_oneof![Just(usize::MAX), 0usize..50],
        split in split(),
    ) {
        let _ = Mesh::grid((x0, x1), (y0, y1), (nx, ny), split);
    }
}
