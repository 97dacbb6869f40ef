//! The analysed model: resolved names, one bond graph, and per scene the numeric values of
//! every element law. Everything here has passed the checks of `sema`.

use crate::diagnostic::Span;
pub use crate::ir::index::IndexVec;
use crate::syntax::ast::{ElementKind, Expr};
use std::collections::HashMap;

crate::newtype_index!(
    /// An element of a [`Model`]: indexes [`Model::elements`], [`Scene::laws`] and
    /// [`Scene::init`].
    ElemId
);
crate::newtype_index!(
    /// A bond of a [`Model`]: indexes [`Model::bonds`].
    BondId
);

#[derive(Clone, Debug)]
pub struct Element {
    pub name: String,
    pub span: Span,
    pub kind: ElementKind,
    /// The bonds at this element, in declaration order (a field's ports).
    pub bonds: Vec<BondId>,
    /// A field's port labels (`r4.y`), one per bond; empty for scalar elements.
    pub ports: Vec<String>,
}

impl Element {
    /// `K[r4.y]` for a field port, the element's name otherwise.
    pub fn port_name(&self, port: usize) -> String {
        match self.ports.get(port) {
            Some(p) => format!("{}[{p}]", self.name),
            None => self.name.clone(),
        }
    }

    /// Whether this is a multiport field (C-field, R-field).
    pub fn is_field(&self) -> bool {
        !self.ports.is_empty()
    }
}

#[derive(Clone, Debug)]
pub struct Bond {
    /// Power flows from `from` to `to` when `e * f > 0`.
    pub from: ElemId,
    pub to: ElemId,
    pub span: Span,
}

impl Bond {
    /// +1 when the bond points into `elem`, -1 when it leaves it.
    pub fn sign_at(&self, elem: ElemId) -> f64 {
        if self.to == elem { 1.0 } else { -1.0 }
    }

    pub fn other(&self, elem: ElemId) -> ElemId {
        if self.to == elem { self.from } else { self.to }
    }
}

/// What an output reports.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputKind {
    /// Total stored energy (kinetic and potential).
    Energy,
    /// Total power delivered by the sources.
    Power,
    /// Total power dissipated in resistors.
    Dissipation,
    /// The effort on an element's bond (a 0-junction's common effort).
    Effort(ElemId),
    /// The flow on an element's bond (a 1-junction's common flow).
    Flow(ElemId),
    /// The energy variable of a storage element: `q` of a C, `p` of an I.
    State(ElemId),
    /// The power flowing into an element (out of it, for a source).
    ElementPower(ElemId),
    /// The displacement of one port of a C-field.
    PortState(Port),
    /// The flow into one port of a field.
    PortFlow(Port),
    /// A quantity of a contact field (docs/CONTACT.md).
    Contact(ElemId, ContactOutput),
}

/// What a contact field reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ContactOutput {
    /// The contact force on the body, x (0) or y (1).
    Force(usize),
    /// The smallest gap over the candidate nodes.
    MinGap,
    /// The contact pressure at candidate node k (force / tributary area).
    Pressure(usize),
    /// The gap at candidate node k.
    Gap(usize),
    /// A friction field's force on the body: x (0), y (1), its torque (2).
    FrictionForce(usize),
    /// A friction field's slip velocity at candidate node k.
    Slip(usize),
    /// A friction field's tangential force on candidate node k, along the contact tangent.
    Traction(usize),
    /// The normal force at candidate node k that a friction field uses (its contact's
    /// pressure times the tributary area).
    Normal(usize),
    /// The power a friction field dissipates.
    FrictionPower,
    /// The extent of the candidates in contact (pressure > 0): max x - min x of their
    /// current positions, 0 when fewer than two touch.
    Width,
    /// The pressure-moment width `2 sqrt(sum p (x - x_c)^2 / sum p)` about the centre of
    /// pressure `x_c` (Hertz's half-width `a` for a semi-elliptic pressure), 0 when no
    /// candidate touches.
    MomentWidth,
    /// The contact field's stored energy (its part of `energy`).
    Energy,
}

/// One port of a multiport field: the element and the port's position in its bonds (and
/// ports).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Port {
    pub elem: ElemId,
    pub index: usize,
}

/// One entry of a field's port matrix (`K` of a C-field, `R` of an R-field): `row` and `col`
/// are port indices of the element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triplet {
    pub row: usize,
    pub col: usize,
    pub value: f64,
}

#[derive(Clone, Debug)]
pub struct Output {
    pub name: String,
    pub kind: OutputKind,
    pub span: Span,
}

/// A source's value in one scene.
#[derive(Clone, Debug)]
pub enum Source {
    /// A constant or a function of time `t` (parameters folded in).
    Expr(Expr),
    /// An input of the generated simulator.
    Input,
}

/// The constitutive law of a C or I in one scene.
#[derive(Clone, Debug)]
pub enum Storage {
    /// `e = modulus * q` (C: the stiffness 1/C) or `f = modulus * p` (I: 1/m).
    Linear { modulus: f64 },
    /// Stored energy as an expression of the state (`q` or `p`); the port variable is its
    /// derivative.
    Energy(Expr),
}

/// The law of an R in one scene.
#[derive(Clone, Debug)]
pub enum Resistor {
    /// `e = r * f`.
    Linear(f64),
    /// `e = phi(f)`: needs the flow as input (resistance causality).
    Effort(Expr),
    /// `f = phi(e)`: needs the effort as input (conductance causality).
    Flow(Expr),
}

#[derive(Clone, Debug)]
pub enum Law {
    Junction,
    Effort(Source),
    Flow(Source),
    Storage(Storage),
    R(Resistor),
    /// `e1 = n e2`, `f2 = n f1` (port 1 is the bond into the TF).
    Tf(f64),
    /// `e1 = r f2`, `e2 = r f1`.
    Gy(f64),
    /// A multiport C with stored energy `1/2 q^T K q`; `K` as triplets on its ports.
    CField(Vec<Triplet>),
    /// A multiport linear R, `e = R f_in`, in resistance causality on every port.
    RField(Vec<Triplet>),
    /// A multiport nonlinear C over a Neo-Hookean mesh: stored energy `sum_e t A0 W(F_e)`,
    /// efforts its gradient in the port displacements (docs/FEM.md).
    HyperField(HyperField),
    /// A barrier contact C-field between a rigid body and mesh nodes (docs/CONTACT.md).
    Contact(Contact),
    /// Regularized Coulomb friction on a contact's slip velocities (docs/CONTACT.md).
    Friction(Friction),
}

/// The law of a friction R-field over a contact field's candidates: per candidate, the
/// tangential force `-mu N_i s / sqrt(s^2 + eps_v^2)` on the node's slip velocity `s`, with
/// `N_i` its barrier normal force.
#[derive(Clone, Debug)]
pub struct Friction {
    /// The contact field whose candidates, gaps and normal forces it uses.
    pub contact: ElemId,
    pub mu: f64,
    pub eps_v: f64,
    /// Per candidate of the contact (in its order), the friction field's ports of the
    /// node's x and y velocity.
    pub node_ports: Vec<[usize; 2]>,
    /// The friction field's ports of the body's x, y and theta velocity.
    pub body_ports: [usize; 3],
}

/// The Neo-Hookean stiffness of a mesh, per scene: the material constants and one entry per
/// triangle, in the mesh's triangle order.
#[derive(Clone, Debug)]
pub struct HyperField {
    /// The shear modulus `mu = E / (2 (1 + nu))`.
    pub mu: f64,
    /// The Lame constant `lambda = E nu / ((1 + nu)(1 - 2 nu))`; `None` at nu = 0.5
    /// (incompressible, plane stress only).
    pub lambda: Option<f64>,
    pub plane: crate::fem::Plane,
    pub elements: Vec<HyperElement>,
}

/// One constant-strain triangle of a [`HyperField`].
#[derive(Clone, Debug)]
pub struct HyperElement {
    /// `MESH.eK`, K the triangle's index in the mesh; its constraint is `MESH.eK.J`.
    pub name: String,
    /// The field's port of each element DOF `[u0, v0, u1, v1, u2, v2]` (`None`: no bond,
    /// held at zero displacement).
    pub ports: [Option<usize>; 6],
    /// The reference edges `X1 - X0` and `X2 - X0`, as the columns of a 2 x 2 matrix
    /// (`edges[row][col]`).
    pub edges: [[f64; 2]; 2],
    /// The inverse of `edges`: `F = [x1 - x0, x2 - x0] inverse`.
    pub inverse: [[f64; 2]; 2],
    /// Thickness times reference area, `t A0`.
    pub volume: f64,
}

/// The profile of a rigid body.
#[derive(Clone, Debug, PartialEq)]
pub enum Profile {
    /// A circle of this radius about the body's position.
    Circle { radius: f64 },
    /// A flat face of this width, its lower edge at the body's position, centred on it.
    Flat { width: f64 },
    /// A simple closed polygon, its vertices about the body's position, counter-clockwise.
    Polyline { points: Vec<[f64; 2]> },
}

/// One candidate node of a contact field.
#[derive(Clone, Debug)]
pub struct ContactNode {
    /// The node's output label (`r4`, `pad.n17`), as in its constraint `touch.r4.gap`.
    pub label: String,
    /// Its undeformed position.
    pub position: [f64; 2],
    /// Its tributary area: half the length of its boundary edges within the set, times
    /// the thickness.
    pub area: f64,
    /// The contact field's ports of its x and y displacement.
    pub ports: [usize; 2],
    /// Whether the node is pruned (`reach:`): it can come within `dhat` of the body only by
    /// moving farther than the margin, so it has no gap or barrier code, only the
    /// constraint `NAME.NODE.reach` that its displacement stays below the margin.
    pub pruned: bool,
}

/// The energy of a contact field in each candidate's gap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactLaw {
    /// The IPC barrier `b(d) = -(d - dhat)^2 ln(d / dhat)` for `d < dhat` (the default): the
    /// gap stays > 0.
    Barrier,
    /// The penalty `1/2 (dhat - d)^2` for `d < dhat`: allows penetration (no gap
    /// constraint).
    Penalty,
}

/// The law of a contact field: energy `sum_i kappa A_i b(d_i)` with the IPC barrier
/// `b(d) = -(d - dhat)^2 ln(d / dhat)` for `d < dhat`, 0 beyond (or the penalty
/// `b(d) = 1/2 (dhat - d)^2`, [`ContactLaw::Penalty`]).
#[derive(Clone, Debug)]
pub struct Contact {
    pub profile: Profile,
    /// The body's undeformed position.
    pub at: [f64; 2],
    pub dhat: f64,
    pub kappa: f64,
    pub law: ContactLaw,
    /// The pruning margin (`reach:`), m, where given.
    pub reach: Option<f64>,
    pub nodes: Vec<ContactNode>,
    /// The contact field's ports of the body's x and y displacement.
    pub body_ports: [usize; 2],
}

impl Contact {
    /// The gap of a node at `p` to the body at `c`: `|p - c| - R` for a circle, `c_y - p_y`
    /// for a flat face.
    pub fn gap(&self, p: [f64; 2], c: [f64; 2]) -> f64 {
        match &self.profile {
            Profile::Circle { radius } => (p[0] - c[0]).hypot(p[1] - c[1]) - radius,
            Profile::Flat { .. } => c[1] - p[1],
            Profile::Polyline { points } => {
                let w = [p[0] - c[0], p[1] - c[1]];
                let n = points.len();
                let mut dist = f64::INFINITY;
                let mut inside = false;
                for k in 0..n {
                    let (a, b) = (points[k], points[(k + 1) % n]);
                    let e = [b[0] - a[0], b[1] - a[1]];
                    let r = [w[0] - a[0], w[1] - a[1]];
                    let u =
                        ((r[0] * e[0] + r[1] * e[1]) / (e[0] * e[0] + e[1] * e[1])).clamp(0.0, 1.0);
                    dist = dist.min((r[0] - u * e[0]).hypot(r[1] - u * e[1]));
                    // Even-odd crossing of the ray from w along +x.
                    if (a[1] > w[1]) != (b[1] > w[1])
                        && w[0] < a[0] + (w[1] - a[1]) / (b[1] - a[1]) * e[0]
                    {
                        inside = !inside;
                    }
                }
                if inside { -dist } else { dist }
            }
        }
    }
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub span: Span,
    /// The parameters' values in this scene.
    pub params: HashMap<String, f64>,
    /// One law per element.
    pub laws: IndexVec<ElemId, Law>,
    /// Initial value of each storage element's state, where given.
    pub init: IndexVec<ElemId, Option<f64>>,
    pub horizon: Option<f64>,
    pub sample: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub span: Span,
    pub elements: IndexVec<ElemId, Element>,
    pub bonds: IndexVec<BondId, Bond>,
    pub outputs: Vec<Output>,
    pub scenes: Vec<Scene>,
    /// The model's meshes, for plots and reports.
    pub meshes: Vec<MeshInfo>,
}

/// A mesh of the model: its geometry and the names given to its nodes.
#[derive(Clone, Debug)]
pub struct MeshInfo {
    pub name: String,
    pub mesh: crate::fem::Mesh,
    /// Per node, the name a `node` declaration gave it.
    pub labels: Vec<Option<String>>,
}

impl MeshInfo {
    /// The output prefix of node `k`: its name, or `MESH.nK` (as in the `MESH.u` outputs).
    pub fn node_label(&self, k: usize) -> String {
        self.labels
            .get(k)
            .cloned()
            .flatten()
            .unwrap_or_else(|| format!("{}.n{k}", self.name))
    }
}

impl Model {
    pub fn element(&self, name: &str) -> Option<ElemId> {
        self.elements.position(|e| e.name == name)
    }
}
