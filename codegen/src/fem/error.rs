//! Errors of the FEM layer.
//!
//! Every variant carries the offending values and indices, so the semantic layer can map it
//! to the span of the declaration that produced it (the FEM layer knows no source text). The
//! `Display` text says what is wrong and how to fix it, in the words of the model language
//! (`fix`, `cells`, `nu`), because it is shown to the user verbatim after the span.

use std::fmt;

use super::plane::Plane;

/// Which coordinate axis a grid extent or a node-set refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The x axis (along the grid's `i` index).
    X,
    /// The y axis (along the grid's `j` index).
    Y,
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Axis::X => "x",
            Axis::Y => "y",
        })
    }
}

/// Something wrong with a material, a mesh, a node reference or a support set.
#[derive(Debug, Clone, PartialEq)]
pub enum FemError {
    /// Young's modulus is not a finite positive number.
    NonPositiveModulus {
        /// The given modulus.
        e: f64,
    },
    /// Poisson's ratio is outside the admissible interval for the plane assumption
    /// ((-1, 0.5] in plane stress, (-1, 0.5) in plane strain).
    PoissonOutOfRange {
        /// The given ratio.
        nu: f64,
        /// The plane assumption it was checked against.
        plane: Plane,
    },
    /// Plane strain with an incompressible material (nu = 0.5): the plane-strain D matrix
    /// has the factor 1 / (1 - 2 nu) and does not exist.
    IncompressiblePlaneStrain {
        /// The given ratio (0.5).
        nu: f64,
    },
    /// A Neo-Hookean material in plane strain with nu = 0.5: its bulk term
    /// `lambda = E nu / ((1 + nu)(1 - 2 nu))` is infinite.
    InfiniteLameLambda {
        /// The given ratio (0.5).
        nu: f64,
    },
    /// The out-of-plane thickness is not a finite positive number.
    NonPositiveThickness {
        /// The given thickness.
        thickness: f64,
    },
    /// A density was given but is not a finite positive number.
    NonPositiveDensity {
        /// The given density.
        density: f64,
    },
    /// A grid with no cells along an axis.
    ZeroCells {
        /// The axis with zero cells.
        axis: Axis,
    },
    /// A grid whose extent along an axis is empty, reversed or not finite.
    EmptyExtent {
        /// The axis.
        axis: Axis,
        /// Lower end as given.
        min: f64,
        /// Upper end as given.
        max: f64,
    },
    /// A grid so large that its node count does not fit in memory indices.
    TooManyCells {
        /// Cells along x.
        nx: usize,
        /// Cells along y.
        ny: usize,
    },
    /// A mesh without nodes or without triangles.
    EmptyMesh,
    /// A node coordinate is NaN or infinite.
    NonFiniteNode {
        /// The node index.
        node: usize,
    },
    /// A triangle refers to a node index that does not exist.
    TriangleNodeOutOfRange {
        /// The triangle index.
        triangle: usize,
        /// The offending node index.
        node: usize,
        /// The number of nodes in the mesh.
        nodes: usize,
    },
    /// A triangle has (numerically) zero area: collinear or repeated nodes.
    DegenerateTriangle {
        /// The triangle index.
        triangle: usize,
        /// Its nodes as given.
        nodes: [usize; 3],
        /// Its signed area.
        area: f64,
    },
    /// A triangle's nodes are listed clockwise (negative signed area).
    ClockwiseTriangle {
        /// The triangle index.
        triangle: usize,
        /// Its nodes as given.
        nodes: [usize; 3],
        /// Its signed area (negative).
        area: f64,
    },
    /// A node that no triangle uses: it would carry a zero row in the stiffness.
    UnusedNode {
        /// The node index.
        node: usize,
    },
    /// A node index (in a support, a load, a mass) that the mesh does not have.
    NodeOutOfRange {
        /// The offending index.
        node: usize,
        /// The number of nodes in the mesh.
        nodes: usize,
    },
    /// A grid node `(i, j)` outside the grid, or a grid lookup on a mesh that is no grid.
    GridNodeOutOfRange {
        /// Column index.
        i: usize,
        /// Row index.
        j: usize,
        /// Cells along x (nodes 0..=nx), 0 when the mesh is not a grid.
        nx: usize,
        /// Cells along y (nodes 0..=ny), 0 when the mesh is not a grid.
        ny: usize,
    },
    /// `top[k]` with k past the last top node.
    TopIndexOutOfRange {
        /// The requested index (0-based).
        k: usize,
        /// How many top nodes there are.
        count: usize,
    },
    /// Mass from density was requested but the material has no density.
    MissingDensity,
    /// A point mass that is not a finite positive number.
    NonPositiveMass {
        /// The given mass.
        mass: f64,
    },
    /// A damping coefficient (dashpot, Rayleigh alpha or beta) that is negative or not finite.
    NegativeDamping {
        /// Which coefficient (`"dashpot"`, `"alpha"`, `"beta"`).
        what: &'static str,
        /// The given value.
        value: f64,
    },
    /// Every degree of freedom is fixed: there is nothing left to simulate.
    NoFreeDofs,
    /// The reduced stiffness is singular: rigid-body (zero-energy) modes remain.
    SingularStiffness {
        /// How many zero modes the rank test found.
        zero_modes: usize,
        /// The number of free degrees of freedom.
        free_dofs: usize,
    },
    /// A nonzero load on a fixed DOF: the support would absorb it silently.
    LoadOnFixedDof {
        /// The loaded node.
        node: usize,
        /// The fixed direction.
        axis: Axis,
    },
    /// A vector passed to a solve or product has the wrong length.
    LengthMismatch {
        /// The expected length.
        expected: usize,
        /// The given length.
        found: usize,
    },
}

impl fmt::Display for FemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use FemError::*;
        match self {
            NonPositiveModulus { e } => write!(
                f,
                "Young's modulus E = {e} is not a positive number; give the material's \
                 stiffness in N/m^2, e.g. `E: 1000.0`"
            ),
            PoissonOutOfRange { nu, plane } => {
                let interval = match plane {
                    Plane::Stress => "(-1, 0.5]",
                    Plane::Strain => "(-1, 0.5)",
                };
                write!(
                    f,
                    "Poisson's ratio nu = {nu} is outside {interval}, the admissible range for \
                     plane {plane}; a stable isotropic material needs -1 < nu <= 0.5"
                )
            }
            IncompressiblePlaneStrain { nu } => write!(
                f,
                "material problem: plane strain with nu = {nu} (incompressible) has no D matrix \
                 (it grows like 1/(1 - 2 nu)); use `plane: stress`, or nu < 0.5 such as 0.49"
            ),
            InfiniteLameLambda { nu } => write!(
                f,
                "material problem: a Neo-Hookean material in plane strain with nu = {nu} (incompressible) has an infinite Lame constant lambda = E nu / ((1 + nu)(1 - 2 nu)); use `plane: stress` (incompressible in closed form), or nu < 0.5 such as 0.49"
            ),
            NonPositiveThickness { thickness } => write!(
                f,
                "thickness = {thickness} is not a positive number; give the out-of-plane \
                 thickness in metres, e.g. `thickness: 0.005`"
            ),
            NonPositiveDensity { density } => write!(
                f,
                "density = {density} is not a positive number; give it in kg/m^3 or leave it out"
            ),
            ZeroCells { axis } => write!(
                f,
                "the grid has zero cells along {axis}; give at least one, e.g. `cells: 6 x 2`"
            ),
            EmptyExtent { axis, min, max } => write!(
                f,
                "the grid's {axis} range {min}..{max} is empty or not finite; write it as \
                 lower..upper with lower < upper"
            ),
            TooManyCells { nx, ny } => write!(
                f,
                "a {nx} x {ny} grid has more nodes than can be indexed; use fewer cells"
            ),
            EmptyMesh => write!(f, "the mesh has no nodes or no triangles"),
            NonFiniteNode { node } => {
                write!(f, "node {node} has a coordinate that is NaN or infinite")
            }
            TriangleNodeOutOfRange {
                triangle,
                node,
                nodes,
            } => write!(
                f,
                "triangle {triangle} refers to node {node}, but the mesh has {nodes} nodes \
                 (indices 0..{nodes})"
            ),
            DegenerateTriangle {
                triangle,
                nodes,
                area,
            } => write!(
                f,
                "triangle {triangle} {nodes:?} has zero area ({area:e}): its nodes are \
                 collinear or repeated; remove it or move a node"
            ),
            ClockwiseTriangle {
                triangle,
                nodes,
                area,
            } => write!(
                f,
                "triangle {triangle} {nodes:?} is clockwise (signed area {area:e}); list its \
                 nodes counter-clockwise, e.g. [{}, {}, {}]",
                nodes[0], nodes[2], nodes[1]
            ),
            UnusedNode { node } => write!(
                f,
                "node {node} belongs to no triangle, so nothing holds it; use it in a triangle \
                 or remove it"
            ),
            NodeOutOfRange { node, nodes } => write!(
                f,
                "node {node} does not exist: the mesh has {nodes} nodes (indices 0..{nodes})"
            ),
            GridNodeOutOfRange { i, j, nx, ny } => {
                if *nx == 0 && *ny == 0 {
                    write!(
                        f,
                        "grid node ({i}, {j}) requested on a mesh that is not a grid; refer to \
                         nodes by index or position"
                    )
                } else {
                    write!(
                        f,
                        "grid node ({i}, {j}) is outside the grid: i must be in 0..={nx} and j \
                         in 0..={ny}"
                    )
                }
            }
            TopIndexOutOfRange { k, count } => write!(
                f,
                "top[{k}] does not exist: the top edge has {count} nodes (top[0] ..= top[{}])",
                count.saturating_sub(1)
            ),
            MissingDensity => write!(
                f,
                "mass from density requested, but the material has no density; add \
                 `density: ...` to the material or use point masses"
            ),
            NonPositiveMass { mass } => write!(
                f,
                "point mass {mass} is not a positive number; give it in kg, e.g. 0.01"
            ),
            NegativeDamping { what, value } => write!(
                f,
                "{what} = {value} is negative or not finite; damping must be >= 0 (0 removes it)"
            ),
            NoFreeDofs => write!(
                f,
                "every degree of freedom is fixed, nothing can move; fix fewer nodes"
            ),
            SingularStiffness {
                zero_modes,
                free_dofs,
            } => write!(
                f,
                "the stiffness of the {free_dofs} free degrees of freedom is singular: \
                 {zero_modes} zero-energy (rigid-body) mode{} remain; add a support, e.g. \
                 `fix pad.bottom;`",
                if *zero_modes == 1 { "" } else { "s" }
            ),
            LoadOnFixedDof { node, axis } => write!(
                f,
                "node {node} is loaded in {axis}, but that direction is fixed, so the load would \
                 go straight into the support; load a free node or remove the support"
            ),
            LengthMismatch { expected, found } => write!(
                f,
                "vector of length {found} where {expected} entries are expected"
            ),
        }
    }
}

impl std::error::Error for FemError {}
