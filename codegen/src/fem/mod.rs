//! Finite elements: materials, meshes, constant-strain triangles, assembly.
//!
//! A plain library with no dependency on the rest of the compiler: the semantic layer builds
//! a [`Material`] and a [`Mesh`] from the model text, maps every [`FemError`] to the span that
//! caused it, and takes the C-, I- and R-fields from a [`FreeSystem`].
//!
//! The pipeline, each step validated once:
//!
//! 1. [`Material::new`] checks E, nu, thickness, density; [`Material::d_matrix`] is then total.
//! 2. [`Mesh::grid`] / [`Mesh::explicit`] check indices, orientation, areas and unused nodes.
//! 3. [`Cst`] gives `k_e = t A B^T D B` per triangle (paper eq. 4); [`Body`] assembles K with
//!    DOF `2 node + {0: x, 1: y}`, dense or as merged triplets.
//! 4. [`Supports`] fixes node sets; [`FreeSystem::new`] reduces K to the free DOFs and rejects a
//!    singular Kf (remaining rigid-body modes), then offers lumped masses, dashpots and
//!    Rayleigh damping.
//!
//! Conventions: engineering shear strain `gamma_xy`; displacements in metres, forces in
//! newtons; see `docs/FEM.md` for the checks against the paper's figures.
//!
//! # Example
//!
//! ```
//! use bgdsl_codegen::fem::{dof, Axis, Body, Fix, FreeSystem, Material, Mesh, Plane, Split, Supports};
//!
//! // The paper's fingertip: 6 x 2 squares, bottom fixed, 0.01 N down at r4.
//! let mesh = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal)?;
//! let pad = Body::new(mesh, Material::new(1000.0, 0.5, 0.005, Plane::Stress, None)?);
//! let mut supports = Supports::new(pad.mesh());
//! supports.fix(&pad.mesh().bottom(), Fix::Both)?;
//! let free = FreeSystem::new(&pad, &supports)?;
//!
//! let r4 = pad.mesh().top_index(3)?;
//! let mut f = vec![0.0; free.len()];
//! f[free.free_index(dof(r4, Axis::Y)).unwrap()] = -0.01;
//! let u = free.solve(&f)?;
//! let uy = u[free.free_index(dof(r4, Axis::Y)).unwrap()];
//! assert!((uy - -2.19573e-3).abs() < 1e-8);
//! # Ok::<(), bgdsl_codegen::fem::FemError>(())
//! ```

mod assembly;
mod cst;
mod error;
mod free;
mod ldl;
mod material;
mod mesh;
mod plane;
mod supports;

pub use assembly::{Body, dof};
pub use cst::Cst;
pub use error::{Axis, FemError};
pub use free::FreeSystem;
pub use ldl::{EnvelopeLdl, ZERO_PIVOT};
pub use material::{Constitutive, Material};
pub use mesh::{Mesh, Split};
pub use plane::Plane;
pub use supports::{Fix, Supports};
