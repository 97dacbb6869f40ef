//! Global assembly: element stiffnesses scattered into K, lumped masses summed per node.
//!
//! DOF numbering is `2 node + {0: x, 1: y}` ([`dof`]). Assembly produces one merged, sorted
//! triplet list; the dense matrix is filled from that same list, so both forms hold the same
//! numbers bit for bit and the compiler's "structural nonzeros" are exactly the dense
//! matrix's nonzeros.
//!
//! A merged entry counts as zero when its sum is below the round-off of its contributions
//! (`|sum| <= 16 eps sum|k_e|`): symmetric meshes make some couplings cancel exactly in exact
//! arithmetic, and whether a 1e-17 residue survives in floating point must not depend on
//! the summation order.

use nalgebra::DMatrix;

use super::cst::Cst;
use super::error::{Axis, FemError};
use super::material::Material;
use super::mesh::Mesh;

/// The global DOF of `node` in direction `axis`: `2 node` for x, `2 node + 1` for y.
pub fn dof(node: usize, axis: Axis) -> usize {
    2 * node
        + match axis {
            Axis::X => 0,
            Axis::Y => 1,
        }
}

/// A meshed body of one material: the unit the C-field's stiffness comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    mesh: Mesh,
    material: Material,
}

impl Body {
    /// A body from a validated mesh and material (both already checked, so this cannot fail).
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_codegen::fem::{Body, Material, Mesh, Plane, Split};
    ///
    /// let mesh = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).unwrap();
    /// let silicone = Material::new(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap();
    /// let pad = Body::new(mesh, silicone);
    /// let k = pad.assemble_dense();
    /// assert_eq!(k.shape(), (42, 42));
    /// assert_eq!(pad.assemble_triplets().len(), k.iter().filter(|v| **v != 0.0).count());
    /// ```
    pub fn new(mesh: Mesh, material: Material) -> Body {
        Body { mesh, material }
    }

    /// The mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The material.
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// Number of global DOFs, `2 * nodes`.
    pub fn dof_count(&self) -> usize {
        self.mesh.dof_count()
    }

    /// The six global DOFs of triangle `t`, in the element order `[u1, v1, u2, v2, u3, v3]`.
    pub fn element_dofs(&self, t: usize) -> [usize; 6] {
        let [a, b, c] = self.mesh.triangles()[t];
        [2 * a, 2 * a + 1, 2 * b, 2 * b + 1, 2 * c, 2 * c + 1]
    }

    /// The CST of triangle `t`.
    pub fn element(&self, t: usize) -> Cst {
        // Mesh construction rejected non-positive areas with the same orientation formula.
        Cst::new(self.mesh.corners(t)).expect("a validated mesh has positive triangle areas")
    }

    /// The global stiffness as merged triplets `(row, col, value)`, sorted by row then
    /// column, both triangles of the symmetric matrix, zeros (exact or cancelled) left out.
    pub fn assemble_triplets(&self) -> Vec<(usize, usize, f64)> {
        let mut raw = Vec::with_capacity(36 * self.mesh.triangles().len());
        for t in 0..self.mesh.triangles().len() {
            let k = self.element(t).stiffness(&self.material);
            let dofs = self.element_dofs(t);
            for r in 0..6 {
                for c in 0..6 {
                    raw.push((dofs[r], dofs[c], k[r][c]));
                }
            }
        }
        // A stable sort keeps contributions to one entry in element order, so the sum is
        // deterministic.
        raw.sort_by_key(|&(r, c, _)| (r, c));
        let mut merged = Vec::new();
        let mut i = 0;
        while i < raw.len() {
            let (r, c, _) = raw[i];
            let (mut sum, mut mag) = (0.0, 0.0);
            while i < raw.len() && (raw[i].0, raw[i].1) == (r, c) {
                sum += raw[i].2;
                mag += raw[i].2.abs();
                i += 1;
            }
            if sum.abs() > 16.0 * f64::EPSILON * mag {
                merged.push((r, c, sum));
            }
        }
        merged
    }

    /// The global stiffness K as a dense symmetric matrix (`2 nodes` square).
    pub fn assemble_dense(&self) -> DMatrix<f64> {
        let n = self.dof_count();
        let mut k = DMatrix::zeros(n, n);
        for (r, c, v) in self.assemble_triplets() {
            k[(r, c)] = v;
        }
        k
    }

    /// The lumped mass of every node from the material density: each triangle gives
    /// `rho t A / 3` to each of its corners (the same in x and y).
    pub fn nodal_masses_from_density(&self) -> Result<Vec<f64>, FemError> {
        if self.material.density().is_none() {
            return Err(FemError::MissingDensity);
        }
        let mut m = vec![0.0; self.mesh.node_count()];
        for (t, tri) in self.mesh.triangles().iter().enumerate() {
            let share = self
                .element(t)
                .lumped_mass(&self.material)
                .expect("density checked above");
            for &n in tri {
                m[n] += share;
            }
        }
        Ok(m)
    }
}
