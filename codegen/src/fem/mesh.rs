//! Triangle meshes: structured grids and explicit node/triangle lists.
//!
//! A [`Mesh`] is validated when it is built, so every later phase may assume that node
//! indices are in range, every triangle is counter-clockwise with positive area and every node
//! is used (an unused node would leave a zero row in the stiffness and a spurious singularity).
//! A grid remembers its cell counts, so node sets and `(i, j)` lookups follow grid indices
//! exactly instead of comparing floating-point coordinates.

use super::error::{Axis, FemError};

/// How each square of a [`Mesh::grid`] is cut into two triangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Split {
    /// Along the bottom-left -> top-right diagonal: triangles (bl, br, tr) and (bl, tr, tl).
    /// The paper's fingertip uses this split.
    Diagonal,
    /// Along the bottom-right -> top-left diagonal: triangles (bl, br, tl) and (br, tr, tl).
    AntiDiagonal,
    /// A checkerboard: square (i, j) is split as [`Split::Diagonal`] when `i + j` is even and
    /// as [`Split::AntiDiagonal`] when it is odd.
    Alternating,
}

/// Cell counts of a structured grid; nodes are `0..=nx` by `0..=ny`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Grid {
    nx: usize,
    ny: usize,
}

/// A validated mesh of constant-strain triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    nodes: Vec<[f64; 2]>,
    triangles: Vec<[usize; 3]>,
    grid: Option<Grid>,
}

/// Relative tolerance for a zero triangle area, against the square of its longest edge.
/// A sliver with smaller relative area has a B matrix dominated by round-off.
const AREA_TOL: f64 = 1e-12;

/// Relative tolerance (against the bounding box size) for a node of an explicit mesh to lie
/// on a bounding-box edge.
const EDGE_TOL: f64 = 1e-9;

impl Mesh {
    /// A structured grid on `[x.0, x.1] x [y.0, y.1]` with `cells.0 x cells.1` squares (or
    /// rectangles), each cut into two triangles as `split` says.
    ///
    /// Node `(i, j)`, `i = 0..=nx` along x and `j = 0..=ny` along y, sits at
    /// `(x.0 + i dx, y.0 + j dy)` and has index `j (nx + 1) + i`: row by row from the bottom,
    /// left to right. Triangles are listed square by square in the same order, two per square,
    /// counter-clockwise.
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_codegen::fem::{Mesh, Split};
    ///
    /// // The paper's fingertip pad: 6 x 2 squares of 5 mm, 21 nodes, 24 triangles.
    /// let pad = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).unwrap();
    /// assert_eq!((pad.node_count(), pad.triangles().len()), (21, 24));
    /// let r4 = pad.top_index(3).unwrap();
    /// assert_eq!(r4, 17);
    /// assert!((pad.nodes()[r4][0] - 0.015).abs() < 1e-15);
    /// ```
    pub fn grid(
        x: (f64, f64),
        y: (f64, f64),
        cells: (usize, usize),
        split: Split,
    ) -> Result<Mesh, FemError> {
        let (nx, ny) = cells;
        for (axis, n) in [(Axis::X, nx), (Axis::Y, ny)] {
            if n == 0 {
                return Err(FemError::ZeroCells { axis });
            }
        }
        for (axis, (min, max)) in [(Axis::X, x), (Axis::Y, y)] {
            if !(min.is_finite() && max.is_finite() && max > min && (max - min).is_finite()) {
                return Err(FemError::EmptyExtent { axis, min, max });
            }
        }
        let too_many = FemError::TooManyCells { nx, ny };
        // Two DOFs per node and two triangles per cell must still be indexable.
        let node_count = nx
            .checked_add(1)
            .zip(ny.checked_add(1))
            .and_then(|(a, b)| a.checked_mul(b))
            .filter(|n| n.checked_mul(2 * std::mem::size_of::<[f64; 2]>()).is_some())
            .ok_or_else(|| too_many.clone())?;
        let tri_count = nx
            .checked_mul(ny)
            .and_then(|c| c.checked_mul(2))
            .ok_or_else(|| too_many.clone())?;
        let mut nodes = Vec::new();
        let mut triangles = Vec::new();
        nodes
            .try_reserve_exact(node_count)
            .map_err(|_| too_many.clone())?;
        triangles
            .try_reserve_exact(tri_count)
            .map_err(|_| too_many.clone())?;

        for j in 0..=ny {
            // Interpolating by the fraction j / ny puts the last row exactly on y.1.
            let yj = y.0 + (y.1 - y.0) * (j as f64 / ny as f64);
            for i in 0..=nx {
                let xi = x.0 + (x.1 - x.0) * (i as f64 / nx as f64);
                nodes.push([xi, yj]);
            }
        }
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        for j in 0..ny {
            for i in 0..nx {
                let (bl, br, tr, tl) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                let diagonal = match split {
                    Split::Diagonal => true,
                    Split::AntiDiagonal => false,
                    Split::Alternating => (i + j) % 2 == 0,
                };
                if diagonal {
                    triangles.push([bl, br, tr]);
                    triangles.push([bl, tr, tl]);
                } else {
                    triangles.push([bl, br, tl]);
                    triangles.push([br, tr, tl]);
                }
            }
        }
        // A grid is counter-clockwise by construction, but extreme aspect ratios can still
        // round a cell's area to zero; the same check as for explicit meshes catches that.
        check_triangles(&nodes, &triangles)?;
        Ok(Mesh {
            nodes,
            triangles,
            grid: Some(Grid { nx, ny }),
        })
    }

    /// A mesh from explicit node coordinates and triangles (node indices, 0-based).
    ///
    /// Checks, in this order: at least one node and one triangle; finite coordinates; every
    /// index in range; every triangle counter-clockwise with non-zero area (relative to its
    /// longest edge); every node used by some triangle.
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_codegen::fem::{FemError, Mesh};
    ///
    /// let nodes = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    /// assert!(Mesh::explicit(nodes.clone(), vec![[0, 1, 2]]).is_ok());
    /// let err = Mesh::explicit(nodes, vec![[0, 2, 1]]).unwrap_err();
    /// assert!(matches!(err, FemError::ClockwiseTriangle { triangle: 0, .. }));
    /// ```
    pub fn explicit(nodes: Vec<[f64; 2]>, triangles: Vec<[usize; 3]>) -> Result<Mesh, FemError> {
        if nodes.is_empty() || triangles.is_empty() {
            return Err(FemError::EmptyMesh);
        }
        if let Some(node) = nodes
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(FemError::NonFiniteNode { node });
        }
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&node) = tri.iter().find(|&&n| n >= nodes.len()) {
                return Err(FemError::TriangleNodeOutOfRange {
                    triangle: t,
                    node,
                    nodes: nodes.len(),
                });
            }
        }
        check_triangles(&nodes, &triangles)?;
        let mut used = vec![false; nodes.len()];
        for tri in &triangles {
            for &n in tri {
                used[n] = true;
            }
        }
        if let Some(node) = used.iter().position(|u| !u) {
            return Err(FemError::UnusedNode { node });
        }
        Ok(Mesh {
            nodes,
            triangles,
            grid: None,
        })
    }

    /// Node coordinates, indexed by node.
    pub fn nodes(&self) -> &[[f64; 2]] {
        &self.nodes
    }

    /// Triangles as counter-clockwise node triples.
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of degrees of freedom, two per node.
    pub fn dof_count(&self) -> usize {
        2 * self.nodes.len()
    }

    /// The corner coordinates of triangle `t`, in its counter-clockwise order.
    ///
    /// Panics if `t` is not a triangle index (programmer error).
    pub fn corners(&self, t: usize) -> [[f64; 2]; 3] {
        self.triangles[t].map(|n| self.nodes[n])
    }

    /// The cell counts `(nx, ny)` when the mesh is a grid.
    pub fn grid_cells(&self) -> Option<(usize, usize)> {
        self.grid.map(|g| (g.nx, g.ny))
    }

    /// Checks that `node` is a node index of this mesh.
    pub fn check_node(&self, node: usize) -> Result<usize, FemError> {
        if node < self.nodes.len() {
            Ok(node)
        } else {
            Err(FemError::NodeOutOfRange {
                node,
                nodes: self.nodes.len(),
            })
        }
    }

    /// The index of grid node `(i, j)`, `None` outside the grid or for an explicit mesh.
    pub fn grid_node(&self, i: usize, j: usize) -> Option<usize> {
        let g = self.grid?;
        (i <= g.nx && j <= g.ny).then(|| j * (g.nx + 1) + i)
    }

    /// Like [`Mesh::grid_node`], with an error that names the grid's size.
    pub fn try_grid_node(&self, i: usize, j: usize) -> Result<usize, FemError> {
        let (nx, ny) = self.grid_cells().unwrap_or((0, 0));
        self.grid_node(i, j)
            .ok_or(FemError::GridNodeOutOfRange { i, j, nx, ny })
    }

    /// The nodes on the bottom edge (y minimal), left to right.
    pub fn bottom(&self) -> Vec<usize> {
        match self.grid {
            Some(g) => (0..=g.nx).collect(),
            None => self.on_edge(1, false, 0),
        }
    }

    /// The nodes on the top edge (y maximal), left to right.
    pub fn top(&self) -> Vec<usize> {
        match self.grid {
            Some(g) => (0..=g.nx).map(|i| g.ny * (g.nx + 1) + i).collect(),
            None => self.on_edge(1, true, 0),
        }
    }

    /// The nodes on the left edge (x minimal), bottom to top.
    pub fn left(&self) -> Vec<usize> {
        match self.grid {
            Some(g) => (0..=g.ny).map(|j| j * (g.nx + 1)).collect(),
            None => self.on_edge(0, false, 1),
        }
    }

    /// The nodes on the right edge (x maximal), bottom to top.
    pub fn right(&self) -> Vec<usize> {
        match self.grid {
            Some(g) => (0..=g.ny).map(|j| j * (g.nx + 1) + g.nx).collect(),
            None => self.on_edge(0, true, 1),
        }
    }

    /// The `k`-th top node from the left, 0-based: the paper's `r_(k+1)`.
    pub fn top_index(&self, k: usize) -> Result<usize, FemError> {
        let top = self.top();
        top.get(k).copied().ok_or(FemError::TopIndexOutOfRange {
            k,
            count: top.len(),
        })
    }

    /// The node nearest to `(x, y)` if it lies within Euclidean distance `tol`.
    pub fn node_at(&self, x: f64, y: f64, tol: f64) -> Option<usize> {
        let dist2 = |p: &[f64; 2]| (p[0] - x).powi(2) + (p[1] - y).powi(2);
        let (best, d2) = self
            .nodes
            .iter()
            .enumerate()
            .map(|(n, p)| (n, dist2(p)))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        (d2 <= tol * tol).then_some(best)
    }

    /// Nodes of an explicit mesh whose coordinate `axis` is at the bounding box's minimum
    /// (`max == false`) or maximum, sorted along the other coordinate `along`.
    fn on_edge(&self, axis: usize, max: bool, along: usize) -> Vec<usize> {
        let (lo, hi) = self
            .nodes
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |b, p| {
                (b.0.min(p[axis]), b.1.max(p[axis]))
            });
        let size = self.bounding_size();
        let target = if max { hi } else { lo };
        let tol = EDGE_TOL * size;
        let mut on: Vec<usize> = (0..self.nodes.len())
            .filter(|&n| (self.nodes[n][axis] - target).abs() <= tol)
            .collect();
        on.sort_by(|&a, &b| self.nodes[a][along].total_cmp(&self.nodes[b][along]));
        on
    }

    /// The larger side of the bounding box (positive for a valid mesh).
    fn bounding_size(&self) -> f64 {
        let mut size: f64 = 0.0;
        for axis in 0..2 {
            let (lo, hi) = self
                .nodes
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |b, p| {
                    (b.0.min(p[axis]), b.1.max(p[axis]))
                });
            size = size.max(hi - lo);
        }
        size
    }
}

/// Twice the signed area of the triangle `p1 p2 p3`; positive when counter-clockwise.
pub(crate) fn twice_signed_area(p: &[[f64; 2]; 3]) -> f64 {
    (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1])
}

/// Orientation and degeneracy check shared by grids and explicit meshes. Indices must
/// already be in range.
fn check_triangles(nodes: &[[f64; 2]], triangles: &[[usize; 3]]) -> Result<(), FemError> {
    for (t, tri) in triangles.iter().enumerate() {
        let p = tri.map(|n| nodes[n]);
        let area = 0.5 * twice_signed_area(&p);
        let longest2 = (0..3)
            .map(|k| {
                let (a, b) = (p[k], p[(k + 1) % 3]);
                (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
            })
            .fold(0.0, f64::max);
        // Relative test: scale-free, and it rejects repeated nodes (longest2 may be 0 too).
        if area.is_nan() || area.abs() <= AREA_TOL * longest2 {
            return Err(FemError::DegenerateTriangle {
                triangle: t,
                nodes: *tri,
                area,
            });
        }
        if area < 0.0 {
            return Err(FemError::ClockwiseTriangle {
                triangle: t,
                nodes: *tri,
                area,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_numbering_and_edges() {
        let m = Mesh::grid((0.0, 3.0), (0.0, 2.0), (3, 2), Split::Diagonal).unwrap();
        assert_eq!(m.grid_node(1, 2), Some(9));
        assert_eq!(m.nodes()[9], [1.0, 2.0]);
        assert_eq!(m.bottom(), vec![0, 1, 2, 3]);
        assert_eq!(m.top(), vec![8, 9, 10, 11]);
        assert_eq!(m.left(), vec![0, 4, 8]);
        assert_eq!(m.right(), vec![3, 7, 11]);
        assert_eq!(m.triangles()[0], [0, 1, 5]);
        assert_eq!(m.triangles()[1], [0, 5, 4]);
        assert_eq!(m.grid_node(4, 0), None);
    }

    #[test]
    fn explicit_edges_match_grid_edges() {
        let g = Mesh::grid((0.0, 3.0), (0.0, 2.0), (3, 2), Split::AntiDiagonal).unwrap();
        let e = Mesh::explicit(g.nodes().to_vec(), g.triangles().to_vec()).unwrap();
        assert_eq!(e.bottom(), g.bottom());
        assert_eq!(e.top(), g.top());
        assert_eq!(e.left(), g.left());
        assert_eq!(e.right(), g.right());
        assert_eq!(e.grid_node(0, 0), None);
    }

    #[test]
    fn node_at_finds_nearest_within_tolerance() {
        let m = Mesh::grid((0.0, 1.0), (0.0, 1.0), (2, 2), Split::Alternating).unwrap();
        assert_eq!(m.node_at(0.5, 0.5, 1e-9), Some(4));
        assert_eq!(m.node_at(0.51, 0.5, 1e-3), None);
    }
}
