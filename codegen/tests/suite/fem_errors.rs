//! Every invalid input is a specific error whose message says what is wrong and how to fix it.

use bgdsl_codegen::fem::{
    Axis, Body, FemError, Fix, FreeSystem, Material, Mesh, Plane, Split, Supports,
};

fn err_text(e: &FemError) -> String {
    e.to_string()
}

#[test]
fn plane_stress_accepts_incompressible() {
    let m = Material::new(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap();
    assert_eq!(m.nu(), 0.5);
    assert_eq!(m.plane(), Plane::Stress);
}

#[test]
fn plane_strain_rejects_incompressible_with_a_material_message() {
    let e = Material::new(1000.0, 0.5, 0.005, Plane::Strain, None).unwrap_err();
    assert_eq!(e, FemError::IncompressiblePlaneStrain { nu: 0.5 });
    let msg = err_text(&e);
    assert!(msg.contains("material"), "{msg}");
    assert!(msg.contains("plane strain"), "{msg}");
    assert!(msg.contains("plane: stress"), "{msg}");
    assert!(msg.contains("nu < 0.5"), "{msg}");
    // Just below 0.5 is a valid (if nearly locking) plane-strain material.
    assert!(Material::new(1000.0, 0.49, 0.005, Plane::Strain, None).is_ok());
}

#[test]
fn neo_hookean_plane_strain_rejects_incompressible_naming_lambda() {
    let e = Material::neo_hookean(1000.0, 0.5, 0.005, Plane::Strain, None).unwrap_err();
    assert_eq!(e, FemError::InfiniteLameLambda { nu: 0.5 });
    let msg = err_text(&e);
    assert!(msg.contains("Neo-Hookean"), "{msg}");
    assert!(msg.contains("lambda"), "{msg}");
    assert!(msg.contains("plane: stress"), "{msg}");
    assert!(msg.contains("nu < 0.5"), "{msg}");
    // Plane stress at 0.5 is the closed-form incompressible law; plane strain below 0.5 is
    // compressible; the other checks are those of the linear material.
    assert!(Material::neo_hookean(1000.0, 0.5, 0.005, Plane::Stress, None).is_ok());
    assert!(Material::neo_hookean(1000.0, 0.49, 0.005, Plane::Strain, None).is_ok());
    assert!(matches!(
        Material::neo_hookean(-1.0, 0.3, 0.005, Plane::Stress, None),
        Err(FemError::NonPositiveModulus { .. })
    ));
    assert!(matches!(
        Material::neo_hookean(1000.0, 0.3, 0.0, Plane::Strain, None),
        Err(FemError::NonPositiveThickness { .. })
    ));
}

#[test]
fn material_values_out_of_range() {
    for e in [0.0, -1.0, f64::INFINITY] {
        assert!(matches!(
            Material::new(e, 0.3, 1.0, Plane::Stress, None),
            Err(FemError::NonPositiveModulus { .. })
        ));
    }
    for (nu, plane) in [
        (-1.0, Plane::Stress),
        (0.5000001, Plane::Stress),
        (-1.5, Plane::Strain),
        (0.7, Plane::Strain),
    ] {
        let e = Material::new(1.0, nu, 1.0, plane, None).unwrap_err();
        assert_eq!(e, FemError::PoissonOutOfRange { nu, plane });
        assert!(err_text(&e).contains("-1 < nu <= 0.5"));
    }
    for t in [0.0, -0.005] {
        let e = Material::new(1.0, 0.3, t, Plane::Stress, None).unwrap_err();
        assert_eq!(e, FemError::NonPositiveThickness { thickness: t });
        assert!(err_text(&e).contains("thickness"));
    }
    let e = Material::new(1.0, 0.3, 1.0, Plane::Stress, Some(0.0)).unwrap_err();
    assert_eq!(e, FemError::NonPositiveDensity { density: 0.0 });
    let e = Material::new(-5.0, 0.3, 1.0, Plane::Stress, None).unwrap_err();
    assert!(err_text(&e).contains("E = -5"), "{e}");
}

#[test]
fn grid_errors() {
    let d = Split::Diagonal;
    assert_eq!(
        Mesh::grid((0.0, 1.0), (0.0, 1.0), (0, 2), d).unwrap_err(),
        FemError::ZeroCells { axis: Axis::X }
    );
    assert_eq!(
        Mesh::grid((0.0, 1.0), (0.0, 1.0), (2, 0), d).unwrap_err(),
        FemError::ZeroCells { axis: Axis::Y }
    );
    assert_eq!(
        Mesh::grid((1.0, 1.0), (0.0, 1.0), (2, 2), d).unwrap_err(),
        FemError::EmptyExtent {
            axis: Axis::X,
            min: 1.0,
            max: 1.0
        }
    );
    assert!(matches!(
        Mesh::grid((0.0, 1.0), (0.0, -1.0), (2, 2), d).unwrap_err(),
        FemError::EmptyExtent { axis: Axis::Y, .. }
    ));
    assert!(matches!(
        Mesh::grid((0.0, 1.0), (0.0, 1.0), (usize::MAX, 2), d).unwrap_err(),
        FemError::TooManyCells { .. }
    ));
    let msg = err_text(&FemError::ZeroCells { axis: Axis::X });
    assert!(msg.contains("cells"), "{msg}");
}

#[test]
fn clockwise_triangle_names_it_and_suggests_reordering() {
    let nodes = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let e = Mesh::explicit(nodes, vec![[0, 1, 2], [0, 3, 2]]).unwrap_err();
    assert!(
        matches!(e, FemError::ClockwiseTriangle { triangle: 1, nodes: [0, 3, 2], area } if area < 0.0)
    );
    let msg = err_text(&e);
    assert!(msg.contains("triangle 1"), "{msg}");
    assert!(msg.contains("counter-clockwise"), "{msg}");
    assert!(msg.contains("[0, 2, 3]"), "{msg}");
}

#[test]
fn zero_area_triangle() {
    let nodes = vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 1.0]];
    let e = Mesh::explicit(nodes, vec![[0, 1, 3], [0, 1, 2]]).unwrap_err();
    assert!(matches!(
        e,
        FemError::DegenerateTriangle { triangle: 1, .. }
    ));
    assert!(err_text(&e).contains("zero area"));
    // A repeated node is degenerate too.
    let nodes = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let e = Mesh::explicit(nodes, vec![[0, 1, 2], [0, 0, 1]]).unwrap_err();
    assert!(matches!(
        e,
        FemError::DegenerateTriangle { triangle: 1, .. }
    ));
}

#[test]
fn node_index_out_of_range() {
    let nodes = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let e = Mesh::explicit(nodes, vec![[0, 1, 7]]).unwrap_err();
    assert_eq!(
        e,
        FemError::TriangleNodeOutOfRange {
            triangle: 0,
            node: 7,
            nodes: 3
        }
    );
    assert!(err_text(&e).contains("node 7"));
}

#[test]
fn other_explicit_mesh_errors() {
    assert_eq!(
        Mesh::explicit(vec![], vec![]).unwrap_err(),
        FemError::EmptyMesh
    );
    let nodes = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [5.0, 5.0]];
    assert_eq!(
        Mesh::explicit(nodes, vec![[0, 1, 2]]).unwrap_err(),
        FemError::UnusedNode { node: 3 }
    );
    let nodes = vec![[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]];
    assert_eq!(
        Mesh::explicit(nodes, vec![[0, 1, 2]]).unwrap_err(),
        FemError::NonFiniteNode { node: 1 }
    );
}

#[test]
fn unknown_nodes() {
    let m = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).unwrap();
    assert_eq!(
        m.top_index(7).unwrap_err(),
        FemError::TopIndexOutOfRange { k: 7, count: 7 }
    );
    assert!(err_text(&m.top_index(7).unwrap_err()).contains("top[6]"));
    assert_eq!(m.grid_node(7, 0), None);
    assert_eq!(
        m.try_grid_node(7, 0).unwrap_err(),
        FemError::GridNodeOutOfRange {
            i: 7,
            j: 0,
            nx: 6,
            ny: 2
        }
    );
    assert_eq!(
        m.check_node(21).unwrap_err(),
        FemError::NodeOutOfRange {
            node: 21,
            nodes: 21
        }
    );
    let mut s = Supports::new(&m);
    assert_eq!(
        s.fix(&[0, 99], Fix::Both).unwrap_err(),
        FemError::NodeOutOfRange {
            node: 99,
            nodes: 21
        }
    );
    // A failed fix changes nothing.
    assert_eq!(s.free_dofs().len(), 42);
}

#[test]
fn singular_reduced_stiffness_asks_for_a_support() {
    let m = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).unwrap();
    let body = Body::new(
        m,
        Material::new(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap(),
    );
    // Only vertical rollers on the bottom: the body can still slide in x (one zero mode).
    let mut s = Supports::new(body.mesh());
    s.fix(&body.mesh().bottom(), Fix::Y).unwrap();
    let e = FreeSystem::new(&body, &s).unwrap_err();
    assert_eq!(
        e,
        FemError::SingularStiffness {
            zero_modes: 1,
            free_dofs: 35
        }
    );
    let msg = err_text(&e);
    assert!(
        msg.contains("singular") && msg.contains("1 zero-energy") && msg.contains("fix"),
        "{msg}"
    );
    // One pinned node leaves the rotation about it.
    let mut s = Supports::new(body.mesh());
    s.fix(&[0], Fix::Both).unwrap();
    assert!(matches!(
        FreeSystem::new(&body, &s).unwrap_err(),
        FemError::SingularStiffness { zero_modes: 1, .. }
    ));
    // Everything fixed.
    let mut s = Supports::new(body.mesh());
    s.fix(&(0..21).collect::<Vec<_>>(), Fix::Both).unwrap();
    assert_eq!(
        FreeSystem::new(&body, &s).unwrap_err(),
        FemError::NoFreeDofs
    );
}

#[test]
fn mass_and_damping_values() {
    let m = Mesh::grid((0.0, 1.0), (0.0, 1.0), (2, 2), Split::Diagonal).unwrap();
    let body = Body::new(
        m,
        Material::new(1.0, 0.3, 1.0, Plane::Stress, None).unwrap(),
    );
    let mut s = Supports::new(body.mesh());
    s.fix(&body.mesh().left(), Fix::Both).unwrap();
    let free = FreeSystem::new(&body, &s).unwrap();
    assert_eq!(
        free.point_masses(0.0).unwrap_err(),
        FemError::NonPositiveMass { mass: 0.0 }
    );
    assert_eq!(
        free.density_masses(&body).unwrap_err(),
        FemError::MissingDensity
    );
    assert!(matches!(
        free.rayleigh(&vec![1.0; free.len()], -1.0, 0.0)
            .unwrap_err(),
        FemError::NegativeDamping { what: "alpha", .. }
    ));
    assert_eq!(
        free.solve(&[1.0]).unwrap_err(),
        FemError::LengthMismatch {
            expected: free.len(),
            found: 1
        }
    );
}

#[test]
fn density_masses_sum_to_the_body_mass() {
    let m = Mesh::grid((0.0, 2.0), (0.0, 1.0), (4, 2), Split::Alternating).unwrap();
    let mat = Material::new(1.0, 0.3, 0.1, Plane::Stress, Some(1000.0)).unwrap();
    let body = Body::new(m, mat);
    let per_node = body.nodal_masses_from_density().unwrap();
    let total: f64 = per_node.iter().sum();
    assert!((total - 1000.0 * 0.1 * 2.0).abs() < 1e-9);
    let s = Supports::new(body.mesh());
    // Unsupported: singular, but the masses do not need Kf; fix the left edge to build it.
    let mut s2 = s.clone();
    s2.fix(&body.mesh().left(), Fix::Both).unwrap();
    let free = FreeSystem::new(&body, &s2).unwrap();
    let m = free.density_masses(&body).unwrap();
    assert_eq!(m.len(), free.len());
    // A corner node touches one or two triangles; an interior node of this grid six or two.
    let interior = body.mesh().grid_node(1, 1).unwrap();
    let k = free.free_index(2 * interior).unwrap();
    assert!(m[k] > 0.0);
}
