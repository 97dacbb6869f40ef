//! Patch tests: a linear displacement field is reproduced exactly by CSTs, so K u has no
//! force at interior nodes (only boundary reactions remain).

use bgdsl_codegen::fem::{Body, Material, Mesh, Plane, Split};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// u(x, y) = a + G [x, y] with a non-symmetric gradient G (stretch, shear and rotation).
fn linear_field(mesh: &Mesh) -> DVector<f64> {
    let (a, g) = ([0.3, -0.7], [[0.011, -0.023], [0.017, 0.005]]);
    let mut u = DVector::zeros(mesh.dof_count());
    for (n, p) in mesh.nodes().iter().enumerate() {
        for d in 0..2 {
            u[2 * n + d] = a[d] + g[d][0] * p[0] + g[d][1] * p[1];
        }
    }
    u
}

/// Max-norm of the interior nodal forces divided by the max-norm of the boundary forces.
fn interior_residual(mesh: Mesh, material: Material) -> f64 {
    let mut boundary = vec![false; mesh.node_count()];
    for n in [mesh.bottom(), mesh.top(), mesh.left(), mesh.right()].concat() {
        boundary[n] = true;
    }
    let interior = boundary.iter().filter(|b| !**b).count();
    assert!(interior > 0, "the patch needs interior nodes");
    let u = linear_field(&mesh);
    let body = Body::new(mesh, material);
    let f = body.assemble_dense() * u;
    let (mut fi, mut fb) = (0.0f64, 0.0f64);
    for (n, on_boundary) in boundary.iter().enumerate() {
        let m = f[2 * n].abs().max(f[2 * n + 1].abs());
        if *on_boundary {
            fb = fb.max(m);
        } else {
            fi = fi.max(m);
        }
    }
    assert!(fb > 0.0, "a non-rigid field loads the boundary");
    fi / fb
}

/// The rigid part `a` of the field is large against the strain part `G h` (h a cell size), so
/// `K a`, zero in exact arithmetic, leaves round-off of about `eps |K| |a|`, up to 1e-12 of the
/// boundary forces on the thin cells below. A wrong element misses by order 1.
const TOL: f64 = 1e-10;

fn materials() -> [Material; 3] {
    [
        Material::new(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap(),
        Material::new(2.1e11, 0.3, 0.01, Plane::Stress, None).unwrap(),
        Material::new(5.0, 0.45, 1.0, Plane::Strain, None).unwrap(),
    ]
}

#[test]
fn grid_patches_for_every_split() {
    for split in [Split::Diagonal, Split::AntiDiagonal, Split::Alternating] {
        for mat in materials() {
            let mesh = Mesh::grid((0.0, 4.0), (0.0, 3.0), (4, 3), split).unwrap();
            let r = interior_residual(mesh, mat);
            assert!(r < TOL, "{split:?} residual {r}");
        }
    }
}

#[test]
fn rectangular_cells_off_origin() {
    let mesh = Mesh::grid((-1.0, 2.0), (0.5, 0.7), (5, 4), Split::Alternating).unwrap();
    let r = interior_residual(mesh, materials()[1]);
    assert!(r < TOL, "residual {r}");
}

/// A 5 x 4 grid whose interior nodes are moved by up to 30 % of a cell, as an explicit mesh:
/// irregular triangles of every shape, still counter-clockwise.
fn irregular_mesh(seed: u64) -> Mesh {
    let g = Mesh::grid((0.0, 5.0), (0.0, 4.0), (5, 4), Split::Alternating).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut nodes = g.nodes().to_vec();
    for j in 1..4 {
        for i in 1..5 {
            let n = g.grid_node(i, j).unwrap();
            nodes[n][0] += rng.random_range(-0.3..0.3);
            nodes[n][1] += rng.random_range(-0.3..0.3);
        }
    }
    Mesh::explicit(nodes, g.triangles().to_vec()).unwrap()
}

#[test]
fn irregular_explicit_mesh_patch() {
    for seed in 0..5 {
        let mesh = irregular_mesh(seed);
        // The explicit mesh finds its edges from the bounding box.
        assert_eq!(mesh.bottom().len(), 6);
        assert_eq!(mesh.left().len(), 5);
        for mat in materials() {
            let r = interior_residual(mesh.clone(), mat);
            assert!(r < TOL, "seed {seed} residual {r}");
        }
    }
}

#[test]
fn hand_made_star_patch() {
    // A unit square around one off-centre interior node: four triangles fanned around it.
    let nodes = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.37, 0.61]];
    let tris = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
    let mesh = Mesh::explicit(nodes, tris).unwrap();
    let r = interior_residual(mesh, materials()[0]);
    assert!(r < TOL, "residual {r}");
}
