//! Supports: which DOFs are held at zero displacement.
//!
//! Fixed DOFs are eliminated, not penalised: the simulator keeps only free DOFs as states, in
//! increasing global order, so free index `k` is the k-th free global DOF.

use super::error::FemError;
use super::mesh::Mesh;

/// Which directions of a node a support holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fix {
    /// Only x (a roller on a vertical wall).
    X,
    /// Only y (a roller on the floor).
    Y,
    /// Both directions (a pin, or a clamp along an edge).
    Both,
}

/// The set of fixed DOFs of one mesh.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Supports {
    fixed: Vec<bool>,
}

impl Supports {
    /// No DOF fixed yet.
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_codegen::fem::{Fix, Mesh, Split, Supports};
    ///
    /// let pad = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).unwrap();
    /// let mut s = Supports::new(&pad);
    /// s.fix(&pad.bottom(), Fix::Both).unwrap();
    /// assert_eq!(s.free_dofs().len(), 28);
    /// assert_eq!(s.free_dofs()[0], 14); // node 7 = (0, 1) in x
    /// assert!(s.fix(&[21], Fix::X).is_err());
    /// ```
    pub fn new(mesh: &Mesh) -> Supports {
        Supports {
            fixed: vec![false; mesh.dof_count()],
        }
    }

    /// Fixes `nodes` in the directions `which`. Fixing a DOF twice is harmless. On an
    /// unknown node nothing is changed and the error names it.
    pub fn fix(&mut self, nodes: &[usize], which: Fix) -> Result<&mut Supports, FemError> {
        let node_count = self.fixed.len() / 2;
        if let Some(&node) = nodes.iter().find(|&&n| n >= node_count) {
            return Err(FemError::NodeOutOfRange {
                node,
                nodes: node_count,
            });
        }
        for &n in nodes {
            if matches!(which, Fix::X | Fix::Both) {
                self.fixed[2 * n] = true;
            }
            if matches!(which, Fix::Y | Fix::Both) {
                self.fixed[2 * n + 1] = true;
            }
        }
        Ok(self)
    }

    /// Whether global DOF `dof` is fixed (out-of-range DOFs read as not fixed).
    pub fn is_fixed(&self, dof: usize) -> bool {
        self.fixed.get(dof).copied().unwrap_or(false)
    }

    /// Number of global DOFs this support set is for.
    pub fn dof_count(&self) -> usize {
        self.fixed.len()
    }

    /// The free global DOFs in increasing order.
    pub fn free_dofs(&self) -> Vec<usize> {
        (0..self.fixed.len()).filter(|&d| !self.fixed[d]).collect()
    }
}
