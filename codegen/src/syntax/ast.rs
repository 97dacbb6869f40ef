//! The spanned syntax tree of one model. Nothing here is checked yet: names are unresolved and
//! element kinds are as written; `sema` turns this into an analysed model.

use crate::diagnostic::Span;

#[derive(Clone, Debug)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Model {
    pub name: Ident,
    pub items: Vec<Item>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ElementKind {
    Se,
    Sf,
    I,
    C,
    R,
    Tf,
    Gy,
    Zero,
    One,
}

impl ElementKind {
    pub fn keyword(self) -> &'static str {
        match self {
            ElementKind::Se => "Se",
            ElementKind::Sf => "Sf",
            ElementKind::I => "I",
            ElementKind::C => "C",
            ElementKind::R => "R",
            ElementKind::Tf => "TF",
            ElementKind::Gy => "GY",
            ElementKind::Zero => "0",
            ElementKind::One => "1",
        }
    }

    pub fn from_keyword(s: &str) -> Option<Self> {
        Some(match s {
            "Se" => ElementKind::Se,
            "Sf" => ElementKind::Sf,
            "I" => ElementKind::I,
            "C" => ElementKind::C,
            "R" => ElementKind::R,
            "TF" => ElementKind::Tf,
            "GY" => ElementKind::Gy,
            "0" => ElementKind::Zero,
            "1" => ElementKind::One,
            _ => return None,
        })
    }

    pub const ALL: [ElementKind; 9] = [
        ElementKind::Se,
        ElementKind::Sf,
        ElementKind::I,
        ElementKind::C,
        ElementKind::R,
        ElementKind::Tf,
        ElementKind::Gy,
        ElementKind::Zero,
        ElementKind::One,
    ];
}

/// A name with member accesses and indices: `r4`, `pad.top[3]`, `load.r4`, `mass.p`.
#[derive(Clone, Debug)]
pub struct Path {
    pub segments: Vec<Segment>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum Segment {
    Name(Ident),
    Index(Box<Expr>, Span),
}

impl Path {
    pub fn single(&self) -> Option<&Ident> {
        match self.segments.as_slice() {
            [Segment::Name(id)] => Some(id),
            _ => None,
        }
    }

    pub fn head(&self) -> &Ident {
        match &self.segments[0] {
            Segment::Name(id) => id,
            Segment::Index(..) => unreachable!("the parser starts every path with a name"),
        }
    }

    /// `a.b` as a pair of names, when the path is exactly that.
    pub fn pair(&self) -> Option<(&Ident, &Ident)> {
        match self.segments.as_slice() {
            [Segment::Name(a), Segment::Name(b)] => Some((a, b)),
            _ => None,
        }
    }

    pub fn text(&self) -> String {
        let mut s = String::new();
        for (i, seg) in self.segments.iter().enumerate() {
            match seg {
                Segment::Name(id) => {
                    if i > 0 {
                        s.push('.');
                    }
                    s.push_str(&id.name);
                }
                Segment::Index(e, _) => match &e.kind {
                    ExprKind::Number(v) => s.push_str(&format!("[{v}]")),
                    _ => s.push_str("[..]"),
                },
            }
        }
        s
    }
}

#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Clone, Debug)]
pub enum ExprKind {
    Number(f64),
    Path(Path),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    Call(Path, Vec<Expr>),
    Vector(Vec<Expr>),
    /// `a .. b`, used for mesh extents.
    Range(Box<Expr>, Box<Expr>),
    /// `6 x 2`, used for mesh cells.
    Cells(Box<Expr>, Box<Expr>),
}

impl Expr {
    /// Every single-segment name the expression uses (parameters, `t`, locals), in order of
    /// appearance, including those inside index segments and call arguments.
    pub fn names(&self, out: &mut Vec<String>) {
        match &self.kind {
            ExprKind::Number(_) => {}
            ExprKind::Path(p) => p.names(out),
            ExprKind::Call(p, args) => {
                p.names_in_indices(out);
                for a in args {
                    a.names(out);
                }
            }
            ExprKind::Neg(a) => a.names(out),
            ExprKind::Binary(_, a, b) | ExprKind::Range(a, b) | ExprKind::Cells(a, b) => {
                a.names(out);
                b.names(out);
            }
            ExprKind::Vector(v) => v.iter().for_each(|e| e.names(out)),
        }
    }
}

impl Path {
    /// The path's own name when it has one segment, and the names in its index segments.
    pub fn names(&self, out: &mut Vec<String>) {
        if let Some(id) = self.single() {
            out.push(id.name.clone());
        }
        self.names_in_indices(out);
    }

    /// The names used in the path's index segments (`pad.top[k]`).
    pub fn names_in_indices(&self, out: &mut Vec<String>) {
        for s in &self.segments {
            if let Segment::Index(e, _) = s {
                e.names(out);
            }
        }
    }
}

/// The value of an element or a scene override.
#[derive(Clone, Debug)]
pub enum Value {
    Expr(Expr),
    /// `= input`: the value is an input of the generated simulator.
    Input(Span),
}

impl Value {
    pub fn span(&self) -> Span {
        match self {
            Value::Expr(e) => e.span,
            Value::Input(s) => *s,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Field {
    pub name: Ident,
    pub value: Expr,
}

#[derive(Clone, Debug)]
pub struct ElementDecl {
    pub kind: ElementKind,
    pub kind_span: Span,
    pub name: Ident,
    pub value: Option<Value>,
    pub fields: Vec<Field>,
}

impl ElementDecl {
    /// The path of an element's value `= a.b` or `= a.b(args)`, its arguments (none for a
    /// bare path) and the value's span; `None` for any other value.
    pub fn value_path(&self) -> Option<(&Path, &[Expr], Span)> {
        match &self.value {
            Some(Value::Expr(Expr {
                kind: ExprKind::Path(p),
                span,
            })) => Some((p, &[][..], *span)),
            Some(Value::Expr(Expr {
                kind: ExprKind::Call(p, a),
                span,
            })) => Some((p, &a[..], *span)),
            _ => None,
        }
    }
}

#[derive(Clone, Debug)]
pub struct BondDecl {
    pub from: Path,
    pub to: Path,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum OutputItem {
    Path(Path),
}

#[derive(Clone, Debug)]
pub struct Assign {
    pub target: Path,
    pub value: Value,
}

#[derive(Clone, Debug)]
pub enum SceneItem {
    Set(Assign),
    Init(Assign),
    Horizon(Expr),
    Sample(Expr),
}

#[derive(Clone, Debug)]
pub struct SceneDecl {
    pub name: Ident,
    pub items: Vec<SceneItem>,
}

/// `material`, `mesh` and `node` declarations: a name bound to a constructor with fields,
/// `material silicone = elastic { E: 1000.0, nu: 0.5 };`.
#[derive(Clone, Debug)]
pub struct Construct {
    pub keyword: Ident,
    pub name: Ident,
    pub constructor: Ident,
    pub fields: Vec<Field>,
}

#[derive(Clone, Debug)]
pub enum Item {
    Param(Ident, Expr),
    Element(ElementDecl),
    Bond(BondDecl),
    Init(Assign),
    Output(Vec<OutputItem>),
    Scene(SceneDecl),
    Horizon(Expr),
    Sample(Expr),
    Material(Construct),
    Mesh(Construct),
    /// `body roller = circle { radius: 0.01, at: [0.015, 0.0201] };`: a rigid body.
    Body(Construct),
    /// `node r4 = pad.top[3];`, `node tip = pad.node(3, 1);`
    Node(Ident, Expr),
    /// `fix pad.bottom;` or `fix pad.left.x;`
    Fix(Path),
}
