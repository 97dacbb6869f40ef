//! The free-DOF system: reduced stiffness Kf, lumped masses and damping of the free DOFs.
//!
//! This is what the bond graph's multibond fields are built from: the C-field is Kf, the
//! I-field the lumped masses, the R-field nodal dashpots and/or Rayleigh damping
//! `C = alpha M + beta Kf`. Building a [`FreeSystem`] checks that Kf is nonsingular, because a
//! remaining rigid-body mode makes the static solution undefined and the dynamics drift.

use nalgebra::DMatrix;

use super::assembly::{Body, dof};
use super::error::{Axis, FemError};
use super::ldl::EnvelopeLdl;
use super::supports::Supports;

/// Kf and its factorisation for one body under one support set.
#[derive(Debug, Clone)]
pub struct FreeSystem {
    free: Vec<usize>,
    /// `index[dof]` = position of a free global DOF in `free`.
    index: Vec<Option<usize>>,
    /// Kf as sorted triplets over free indices: what the compiler needs, `O(nnz)`.
    kf: Vec<(usize, usize, f64)>,
    /// Kf dense, built on first use only (`n^2`: 330 MB for a 1600 x 2 pad).
    dense: std::cell::OnceCell<DMatrix<f64>>,
    ldl: EnvelopeLdl,
    nodes: usize,
}

/// Equal when the free DOFs, Kf and the factor are (whether the dense Kf was built or not).
impl PartialEq for FreeSystem {
    fn eq(&self, other: &Self) -> bool {
        (&self.free, &self.index, &self.kf, &self.ldl, self.nodes)
            == (
                &other.free,
                &other.index,
                &other.kf,
                &other.ldl,
                other.nodes,
            )
    }
}

impl FreeSystem {
    /// Reduces the body's stiffness to the DOFs that `supports` leaves free and checks that
    /// the result is nonsingular (see [`crate::fem::EnvelopeLdl`] for the rank test).
    ///
    /// Panics if `supports` was made for a mesh of a different size (programmer error).
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_codegen::fem::{Body, FemError, Fix, FreeSystem, Material, Mesh, Plane, Split, Supports};
    ///
    /// let mesh = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).unwrap();
    /// let silicone = Material::new(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap();
    /// let pad = Body::new(mesh, silicone);
    ///
    /// let unsupported = Supports::new(pad.mesh());
    /// let err = FreeSystem::new(&pad, &unsupported).unwrap_err();
    /// assert!(matches!(err, FemError::SingularStiffness { zero_modes: 3, .. }));
    ///
    /// let mut s = Supports::new(pad.mesh());
    /// s.fix(&pad.mesh().bottom(), Fix::Both).unwrap();
    /// let free = FreeSystem::new(&pad, &s).unwrap();
    /// assert!((free.stiffness().trace() - 300.0).abs() < 1e-9);
    /// ```
    pub fn new(body: &Body, supports: &Supports) -> Result<FreeSystem, FemError> {
        let n = body.dof_count();
        assert_eq!(
            supports.dof_count(),
            n,
            "supports belong to a mesh with another number of DOFs"
        );
        let free = supports.free_dofs();
        if free.is_empty() {
            return Err(FemError::NoFreeDofs);
        }
        let mut index = vec![None; n];
        for (k, &d) in free.iter().enumerate() {
            index[d] = Some(k);
        }
        // Free indices increase with the global DOF, so the triplets stay sorted.
        let kf: Vec<(usize, usize, f64)> = body
            .assemble_triplets()
            .into_iter()
            .filter_map(|(r, c, v)| Some((index[r]?, index[c]?, v)))
            .collect();
        let ldl = EnvelopeLdl::from_triplets(free.len(), &kf);
        if ldl.zero_modes() > 0 {
            return Err(FemError::SingularStiffness {
                zero_modes: ldl.zero_modes(),
                free_dofs: free.len(),
            });
        }
        Ok(FreeSystem {
            free,
            index,
            kf,
            dense: std::cell::OnceCell::new(),
            ldl,
            nodes: body.mesh().node_count(),
        })
    }

    /// The free global DOFs, increasing; free index `k` is global DOF `free_dofs()[k]`.
    pub fn free_dofs(&self) -> &[usize] {
        &self.free
    }

    /// Number of free DOFs (the C-field's size).
    pub fn len(&self) -> usize {
        self.free.len()
    }

    /// Always false: a `FreeSystem` has at least one free DOF.
    pub fn is_empty(&self) -> bool {
        self.free.is_empty()
    }

    /// The free index of global DOF `dof`, `None` when it is fixed or out of range.
    pub fn free_index(&self, dof: usize) -> Option<usize> {
        self.index.get(dof).copied().flatten()
    }

    /// The reduced stiffness Kf (free DOFs only), symmetric positive definite, dense (built
    /// on the first call).
    pub fn stiffness(&self) -> &DMatrix<f64> {
        self.dense.get_or_init(|| {
            let n = self.free.len();
            let mut k = DMatrix::zeros(n, n);
            for &(r, c, v) in &self.kf {
                k[(r, c)] = v;
            }
            k
        })
    }

    /// Kf as sorted triplets over free indices, zeros left out: the structural nonzeros the
    /// compiler emits.
    pub fn stiffness_triplets(&self) -> Vec<(usize, usize, f64)> {
        self.kf.clone()
    }

    /// The static displacement `u = Kf^-1 f` of the free DOFs under the free-DOF load `f`.
    pub fn solve(&self, f: &[f64]) -> Result<Vec<f64>, FemError> {
        self.check_len(f.len())?;
        let mut u = f.to_vec();
        self.ldl.solve_mut(&mut u);
        Ok(u)
    }

    /// The free-DOF load vector of nodal forces `(node, [fx, fy])`; forces on one node add up.
    ///
    /// A nonzero component on a fixed DOF is an error ([`FemError::LoadOnFixedDof`]) rather
    /// than silently dropped; a zero component there is fine (e.g. a vertical load on a node
    /// held only in x).
    pub fn load_vector(&self, loads: &[(usize, [f64; 2])]) -> Result<Vec<f64>, FemError> {
        let mut f = vec![0.0; self.free.len()];
        for &(node, force) in loads {
            if node >= self.nodes {
                return Err(FemError::NodeOutOfRange {
                    node,
                    nodes: self.nodes,
                });
            }
            for (axis, value) in [(Axis::X, force[0]), (Axis::Y, force[1])] {
                match self.free_index(dof(node, axis)) {
                    Some(k) => f[k] += value,
                    None if value != 0.0 => return Err(FemError::LoadOnFixedDof { node, axis }),
                    None => {}
                }
            }
        }
        Ok(f)
    }

    /// The lumped mass diagonal with a point mass `m` at every node, in each free direction.
    pub fn point_masses(&self, m: f64) -> Result<Vec<f64>, FemError> {
        if !(m.is_finite() && m > 0.0) {
            return Err(FemError::NonPositiveMass { mass: m });
        }
        Ok(vec![m; self.free.len()])
    }

    /// The lumped mass diagonal from the body's density (`rho t A / 3` per element corner).
    pub fn density_masses(&self, body: &Body) -> Result<Vec<f64>, FemError> {
        assert_eq!(
            body.mesh().node_count(),
            self.nodes,
            "another body's system"
        );
        let per_node = body.nodal_masses_from_density()?;
        Ok(self.free.iter().map(|&d| per_node[d / 2]).collect())
    }

    /// The damping diagonal of a dashpot `r` (N s/m) to ground on every free DOF; `r = 0` is
    /// allowed and means no damping.
    pub fn dashpots(&self, r: f64) -> Result<Vec<f64>, FemError> {
        check_damping("dashpot", r)?;
        Ok(vec![r; self.free.len()])
    }

    /// Rayleigh damping `C = alpha M + beta Kf` for the lumped mass diagonal `mass`.
    pub fn rayleigh(&self, mass: &[f64], alpha: f64, beta: f64) -> Result<DMatrix<f64>, FemError> {
        self.check_len(mass.len())?;
        check_damping("alpha", alpha)?;
        check_damping("beta", beta)?;
        let mut c = self.stiffness() * beta;
        for (k, m) in mass.iter().enumerate() {
            c[(k, k)] += alpha * m;
        }
        Ok(c)
    }

    fn check_len(&self, found: usize) -> Result<(), FemError> {
        if found == self.free.len() {
            Ok(())
        } else {
            Err(FemError::LengthMismatch {
                expected: self.free.len(),
                found,
            })
        }
    }
}

fn check_damping(what: &'static str, value: f64) -> Result<(), FemError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(FemError::NegativeDamping { what, value })
    }
}
