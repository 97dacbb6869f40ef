//! A recursive-descent parser over the token list. On an error it records a diagnostic and
//! skips to the next `;` or `}` so later items still get checked.
//!
//! Hostile input must not overflow the stack, here or in the phases after it, which walk
//! expressions recursively. So nesting (parentheses, function arguments, brackets, power
//! exponents) is limited to [`MAX_NESTING`] levels with a located error; a run of unary signs
//! is read in a loop and folded to at most one negation; and a long chain of `+ -` or `* /`
//! (machine-generated models have them) is built as a balanced tree of depth about
//! log2(terms) instead of a left-deep one, which is also pairwise summation.

use super::ast::*;
use super::token::{Punct, Tok, TokKind};
use crate::diagnostic::{Diagnostic, Diagnostics, Span};

/// The deepest nesting of parentheses, function arguments, brackets and power exponents in
/// one expression (docs/LANGUAGE.md, "Limits").
pub const MAX_NESTING: usize = 100;

/// Chains of more operands than this are built as a balanced tree; shorter ones stay
/// left-associative, so hand-written expressions evaluate exactly in the written order.
pub const BALANCE_OVER: usize = 16;

const KEYWORDS: &str = "param, bond, init, output, scene, horizon, sample, material, mesh, body, node, fix, or an element kind (Se, Sf, I, C, R, TF, GY, 0, 1)";

pub struct Parser {
    toks: Vec<Tok>,
    pos: usize,
    diags: Diagnostics,
    /// Current expression nesting, against [`MAX_NESTING`].
    depth: usize,
}

type PResult<T> = Result<T, Diagnostic>;

impl Parser {
    pub fn new(toks: Vec<Tok>) -> Self {
        Parser {
            toks,
            pos: 0,
            diags: Diagnostics::default(),
            depth: 0,
        }
    }

    fn peek(&self) -> &Tok {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn peek_at(&self, k: usize) -> &Tok {
        &self.toks[(self.pos + k).min(self.toks.len() - 1)]
    }

    fn bump(&mut self) -> Tok {
        let t = self.peek().clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }

    fn is_punct(&self, p: Punct) -> bool {
        self.peek().kind == TokKind::Punct(p)
    }

    fn eat(&mut self, p: Punct) -> bool {
        if self.is_punct(p) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn is_word(&self, w: &str) -> bool {
        matches!(&self.peek().kind, TokKind::Ident(s) if s == w)
    }

    fn expected(&self, what: &str) -> Diagnostic {
        let t = self.peek();
        Diagnostic::new(t.span, format!("expected {what}, found {}", t.describe()))
    }

    fn expect(&mut self, p: Punct) -> PResult<Span> {
        if self.is_punct(p) {
            Ok(self.bump().span)
        } else {
            Err(self.expected(&format!("`{}`", p.text())))
        }
    }

    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match &self.peek().kind {
            TokKind::Ident(s) => {
                let name = s.clone();
                let span = self.bump().span;
                Ok(Ident { name, span })
            }
            _ => Err(self.expected(what)),
        }
    }

    /// Skips past the next `;` at this nesting level, or stops before a `}` that closes it.
    fn recover(&mut self) {
        let mut depth = 0usize;
        loop {
            match &self.peek().kind {
                TokKind::Eof => return,
                TokKind::Punct(Punct::Semi) if depth == 0 => {
                    self.bump();
                    return;
                }
                TokKind::Punct(Punct::LBrace | Punct::LParen | Punct::LBracket) => depth += 1,
                TokKind::Punct(Punct::RBrace) if depth == 0 => return,
                TokKind::Punct(Punct::RBrace | Punct::RParen | Punct::RBracket) => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 && self.peek().kind == TokKind::Punct(Punct::RBrace) {
                        self.bump();
                        if self.is_punct(Punct::Semi) {
                            self.bump();
                        }
                        return;
                    }
                }
                _ => {}
            }
            self.bump();
        }
    }

    /// `model NAME { items }`, then the end of input.
    pub fn parse_model(mut self) -> Result<Model, Diagnostics> {
        let model = match self.model_header() {
            Ok(name) => {
                let items = self.items_until_brace();
                if let Err(d) = self.expect(Punct::RBrace) {
                    self.diags.push(d);
                } else if self.peek().kind != TokKind::Eof {
                    let t = self.peek().clone();
                    self.diags.error(
                        t.span,
                        format!(
                            "unexpected {} after the model: a file holds one model",
                            t.describe()
                        ),
                    );
                }
                Some(Model { name, items })
            }
            Err(d) => {
                self.diags.push(d);
                None
            }
        };
        match model {
            Some(m) => self.diags.finish(m),
            None => Err(self.diags),
        }
    }

    fn model_header(&mut self) -> PResult<Ident> {
        if !self.is_word("model") {
            return Err(self.expected("`model NAME { ... }`"));
        }
        self.bump();
        let name = self.ident("the model's name")?;
        self.expect(Punct::LBrace)?;
        Ok(name)
    }

    fn items_until_brace(&mut self) -> Vec<Item> {
        let mut items = Vec::new();
        while !self.is_punct(Punct::RBrace) && self.peek().kind != TokKind::Eof {
            let before = self.pos;
            match self.item() {
                Ok(item) => items.push(item),
                Err(d) => {
                    self.diags.push(d);
                    self.recover();
                }
            }
            if self.pos == before {
                self.bump();
            }
        }
        items
    }

    fn item(&mut self) -> PResult<Item> {
        let t = self.peek().clone();
        match &t.kind {
            TokKind::Number(v) => {
                let kind = if *v == 0.0 {
                    ElementKind::Zero
                } else if *v == 1.0 {
                    ElementKind::One
                } else {
                    return Err(Diagnostic::new(
                        t.span,
                        format!(
                            "unknown junction kind `{v}`: a junction is `0` (common effort) or `1` (common flow)"
                        ),
                    ));
                };
                self.bump();
                self.element(kind, t.span)
            }
            TokKind::Ident(word) => {
                if let Some(kind) = ElementKind::from_keyword(word) {
                    self.bump();
                    return self.element(kind, t.span);
                }
                match word.as_str() {
                    "param" => {
                        self.bump();
                        let name = self.ident("the parameter's name")?;
                        self.expect(Punct::Eq)?;
                        let value = self.expr()?;
                        self.expect(Punct::Semi)?;
                        Ok(Item::Param(name, value))
                    }
                    "bond" => {
                        self.bump();
                        let from = self.path()?;
                        self.expect(Punct::Arrow).map_err(|d| d.with_related(from.span, "a bond is written `bond FROM -> TO;`, in the direction of positive power"))?;
                        let to = self.path()?;
                        let span = from.span.to(to.span);
                        self.expect(Punct::Semi)?;
                        Ok(Item::Bond(BondDecl { from, to, span }))
                    }
                    "init" => {
                        self.bump();
                        Ok(Item::Init(self.assign()?))
                    }
                    "output" => {
                        self.bump();
                        let mut outs = vec![OutputItem::Path(self.path()?)];
                        while self.eat(Punct::Comma) {
                            outs.push(OutputItem::Path(self.path()?));
                        }
                        self.expect(Punct::Semi)?;
                        Ok(Item::Output(outs))
                    }
                    "horizon" | "sample" => {
                        self.bump();
                        let e = self.expr()?;
                        self.expect(Punct::Semi)?;
                        Ok(if word == "horizon" {
                            Item::Horizon(e)
                        } else {
                            Item::Sample(e)
                        })
                    }
                    "scene" => {
                        self.bump();
                        self.scene()
                    }
                    "material" | "mesh" | "body" => {
                        let keyword = self.ident("a keyword")?;
                        let c = self.construct(keyword)?;
                        Ok(match word.as_str() {
                            "material" => Item::Material(c),
                            "body" => Item::Body(c),
                            _ => Item::Mesh(c),
                        })
                    }
                    "node" => {
                        self.bump();
                        let name = self.ident("the node's name")?;
                        self.expect(Punct::Eq)?;
                        let path = self.expr()?;
                        self.expect(Punct::Semi)?;
                        Ok(Item::Node(name, path))
                    }
                    "fix" => {
                        self.bump();
                        let path = self.path()?;
                        self.expect(Punct::Semi)?;
                        Ok(Item::Fix(path))
                    }
                    _ => {
                        let next = self.peek_at(1).kind.clone();
                        if matches!(next, TokKind::Ident(_)) {
                            let kinds: Vec<&str> =
                                ElementKind::ALL.iter().map(|k| k.keyword()).collect();
                            Err(Diagnostic::new(
                                t.span,
                                format!(
                                    "unknown element kind `{word}`: expected one of {}",
                                    kinds.join(", ")
                                ),
                            ))
                        } else {
                            Err(Diagnostic::new(
                                t.span,
                                format!("expected an item ({KEYWORDS}), found `{word}`"),
                            ))
                        }
                    }
                }
            }
            _ => Err(self.expected(&format!("an item ({KEYWORDS})"))),
        }
    }

    fn element(&mut self, kind: ElementKind, kind_span: Span) -> PResult<Item> {
        let name = self.ident(&format!("a name for the {} element", kind.keyword()))?;
        let value = if self.eat(Punct::Eq) {
            Some(self.value()?)
        } else {
            None
        };
        let fields = if self.is_punct(Punct::LBrace) {
            self.fields()?
        } else {
            Vec::new()
        };
        self.expect(Punct::Semi)?;
        Ok(Item::Element(ElementDecl {
            kind,
            kind_span,
            name,
            value,
            fields,
        }))
    }

    fn construct(&mut self, keyword: Ident) -> PResult<Construct> {
        let name = self.ident(&format!("a name for the {}", keyword.name))?;
        self.expect(Punct::Eq)?;
        let constructor = self.ident(&format!(
            "the kind of {} (e.g. `{}`)",
            keyword.name,
            match keyword.name.as_str() {
                "mesh" => "grid",
                "body" => "circle",
                _ => "elastic",
            }
        ))?;
        let fields = self.fields()?;
        self.expect(Punct::Semi)?;
        Ok(Construct {
            keyword,
            name,
            constructor,
            fields,
        })
    }

    /// `{ name: expr, ... }`
    fn fields(&mut self) -> PResult<Vec<Field>> {
        self.expect(Punct::LBrace)?;
        let mut fields = Vec::new();
        while !self.is_punct(Punct::RBrace) {
            let name = self.ident("a field name")?;
            self.expect(Punct::Colon)?;
            let value = self.expr()?;
            fields.push(Field { name, value });
            if !self.eat(Punct::Comma) {
                break;
            }
        }
        self.expect(Punct::RBrace)?;
        Ok(fields)
    }

    fn value(&mut self) -> PResult<Value> {
        if self.is_word("input")
            && matches!(
                self.peek_at(1).kind,
                TokKind::Punct(Punct::Semi | Punct::LBrace)
            )
        {
            return Ok(Value::Input(self.bump().span));
        }
        Ok(Value::Expr(self.expr()?))
    }

    fn assign(&mut self) -> PResult<Assign> {
        let target = self.path()?;
        self.expect(Punct::Eq)?;
        let value = self.value()?;
        self.expect(Punct::Semi)?;
        Ok(Assign { target, value })
    }

    fn scene(&mut self) -> PResult<Item> {
        let name = self.ident("the scene's name")?;
        self.expect(Punct::LBrace)?;
        let mut items = Vec::new();
        while !self.is_punct(Punct::RBrace) && self.peek().kind != TokKind::Eof {
            let before = self.pos;
            let r = if self.is_word("init") {
                self.bump();
                self.assign().map(SceneItem::Init)
            } else if self.is_word("horizon") || self.is_word("sample") {
                let horizon = self.is_word("horizon");
                self.bump();
                self.expr().and_then(|e| {
                    self.expect(Punct::Semi)?;
                    Ok(if horizon {
                        SceneItem::Horizon(e)
                    } else {
                        SceneItem::Sample(e)
                    })
                })
            } else {
                self.assign().map(SceneItem::Set)
            };
            match r {
                Ok(i) => items.push(i),
                Err(d) => {
                    self.diags.push(d);
                    self.recover();
                }
            }
            if self.pos == before {
                self.bump();
            }
        }
        self.expect(Punct::RBrace)?;
        self.eat(Punct::Semi);
        Ok(Item::Scene(SceneDecl { name, items }))
    }

    fn path(&mut self) -> PResult<Path> {
        let first = match &self.peek().kind {
            // Junction kinds are no names, but `0`/`1` never start a path.
            TokKind::Ident(_) => self.ident("a name")?,
            _ => return Err(self.expected("a name")),
        };
        let mut span = first.span;
        let mut segments = vec![Segment::Name(first)];
        loop {
            if self.is_punct(Punct::Dot) {
                self.bump();
                let id = self.ident("a member name after `.`")?;
                span = span.to(id.span);
                segments.push(Segment::Name(id));
            } else if self.is_punct(Punct::LBracket) {
                let open = self.bump().span;
                let e = self.expr()?;
                let close = self.expect(Punct::RBracket)?;
                span = span.to(close);
                segments.push(Segment::Index(Box::new(e), open.to(close)));
            } else {
                break;
            }
        }
        Ok(Path { segments, span })
    }

    /// One expression, then the end of input (an expression given outside a model, such as
    /// a time function on the command line).
    pub fn parse_expr_only(mut self) -> Result<Expr, Diagnostics> {
        let e = self.expr().map_err(|d| {
            self.diags.push(d);
            std::mem::take(&mut self.diags)
        })?;
        if self.peek().kind != TokKind::Eof {
            let t = self.peek().clone();
            self.diags.error(
                t.span,
                format!("unexpected {} after the expression", t.describe()),
            );
        }
        std::mem::take(&mut self.diags).finish(e)
    }

    pub fn expr(&mut self) -> PResult<Expr> {
        let lhs = self.additive()?;
        if self.is_punct(Punct::DotDot) {
            self.bump();
            let rhs = self.additive()?;
            let span = lhs.span.to(rhs.span);
            return Ok(Expr {
                kind: ExprKind::Range(Box::new(lhs), Box::new(rhs)),
                span,
            });
        }
        if self.is_word("x")
            && matches!(lhs.kind, ExprKind::Number(_))
            && matches!(self.peek_at(1).kind, TokKind::Number(_))
        {
            self.bump();
            let rhs = self.additive()?;
            let span = lhs.span.to(rhs.span);
            return Ok(Expr {
                kind: ExprKind::Cells(Box::new(lhs), Box::new(rhs)),
                span,
            });
        }
        Ok(lhs)
    }

    fn additive(&mut self) -> PResult<Expr> {
        let first = self.multiplicative()?;
        let mut rest = Vec::new();
        loop {
            let op = if self.is_punct(Punct::Plus) {
                BinOp::Add
            } else if self.is_punct(Punct::Minus) {
                BinOp::Sub
            } else {
                return Ok(chain(first, rest));
            };
            self.bump();
            rest.push((op, self.multiplicative()?));
        }
    }

    fn multiplicative(&mut self) -> PResult<Expr> {
        let first = self.unary()?;
        let mut rest = Vec::new();
        loop {
            let op = if self.is_punct(Punct::Star) {
                BinOp::Mul
            } else if self.is_punct(Punct::Slash) {
                BinOp::Div
            } else {
                return Ok(chain(first, rest));
            };
            self.bump();
            rest.push((op, self.unary()?));
        }
    }

    /// Unary signs, read in a loop (`- - x` is `x`), then a power. Every recursive path of
    /// the expression grammar passes here, so this is where nesting is counted.
    fn unary(&mut self) -> PResult<Expr> {
        let mut negate = None::<Span>;
        loop {
            if self.is_punct(Punct::Minus) {
                let s = self.bump().span;
                negate = match negate {
                    None => Some(s),
                    Some(_) => None,
                };
            } else if self.is_punct(Punct::Plus) {
                self.bump();
            } else {
                break;
            }
        }
        if self.depth >= MAX_NESTING {
            let t = self.peek();
            return Err(Diagnostic::new(
                t.span,
                format!(
                    "expression nested too deeply: more than {MAX_NESTING} levels of parentheses, \
                     function arguments, brackets or powers; split it into `param`s"
                ),
            ));
        }
        self.depth += 1;
        let inner = self.power();
        self.depth -= 1;
        let inner = inner?;
        Ok(match negate {
            Some(start) => {
                let span = start.to(inner.span);
                Expr {
                    kind: ExprKind::Neg(Box::new(inner)),
                    span,
                }
            }
            None => inner,
        })
    }

    /// `a ^ b`, right-associative and binding tighter than unary minus on its left
    /// (`-x^2 = -(x^2)`), as in mathematics.
    fn power(&mut self) -> PResult<Expr> {
        let base = self.primary()?;
        if self.is_punct(Punct::Caret) {
            self.bump();
            let exp = self.unary()?;
            let span = base.span.to(exp.span);
            return Ok(Expr {
                kind: ExprKind::Binary(BinOp::Pow, Box::new(base), Box::new(exp)),
                span,
            });
        }
        Ok(base)
    }

    fn primary(&mut self) -> PResult<Expr> {
        let t = self.peek().clone();
        match t.kind {
            TokKind::Number(v) => {
                self.bump();
                Ok(Expr {
                    kind: ExprKind::Number(v),
                    span: t.span,
                })
            }
            TokKind::Ident(_) => {
                let path = self.path()?;
                if self.is_punct(Punct::LParen) {
                    self.bump();
                    let mut args = Vec::new();
                    while !self.is_punct(Punct::RParen) {
                        args.push(self.expr()?);
                        if !self.eat(Punct::Comma) {
                            break;
                        }
                    }
                    let close = self.expect(Punct::RParen)?;
                    let span = path.span.to(close);
                    return Ok(Expr {
                        kind: ExprKind::Call(path, args),
                        span,
                    });
                }
                let span = path.span;
                Ok(Expr {
                    kind: ExprKind::Path(path),
                    span,
                })
            }
            TokKind::Punct(Punct::LParen) => {
                self.bump();
                let e = self.expr()?;
                self.expect(Punct::RParen)?;
                Ok(e)
            }
            TokKind::Punct(Punct::LBracket) => {
                self.bump();
                let mut elems = Vec::new();
                while !self.is_punct(Punct::RBracket) {
                    elems.push(self.expr()?);
                    if !self.eat(Punct::Comma) {
                        break;
                    }
                }
                let close = self.expect(Punct::RBracket)?;
                Ok(Expr {
                    kind: ExprKind::Vector(elems),
                    span: t.span.to(close),
                })
            }
            _ => Err(self.expected("an expression")),
        }
    }
}

/// `first op1 t1 op2 t2 ...` for one precedence level (`+ -` or `* /`): left-associative up to
/// [`BALANCE_OVER`] operands, else a balanced tree with the same value in exact arithmetic.
fn chain(first: Expr, rest: Vec<(BinOp, Expr)>) -> Expr {
    fn node(op: BinOp, a: Expr, b: Expr) -> Expr {
        let span = a.span.to(b.span);
        Expr {
            kind: ExprKind::Binary(op, Box::new(a), Box::new(b)),
            span,
        }
    }
    if rest.len() < BALANCE_OVER {
        return rest.into_iter().fold(first, |a, (op, b)| node(op, a, b));
    }
    // Operands with their signs (`+`/`*` is `true`). Adjacent pairs are combined level by
    // level; a combined run is relative to its first operand's sign, so the run `- b + c`
    // becomes `b - c`, to be subtracted.
    let positive = |op: BinOp| matches!(op, BinOp::Add | BinOp::Mul);
    let (plus, minus) = match rest[0].0 {
        BinOp::Add | BinOp::Sub => (BinOp::Add, BinOp::Sub),
        _ => (BinOp::Mul, BinOp::Div),
    };
    let mut level: Vec<(bool, Expr)> = Vec::with_capacity(rest.len() + 1);
    level.push((true, first));
    level.extend(rest.into_iter().map(|(op, e)| (positive(op), e)));
    while level.len() > 1 {
        let mut next = Vec::with_capacity(level.len().div_ceil(2));
        let mut it = level.into_iter();
        while let Some((sa, a)) = it.next() {
            next.push(match it.next() {
                Some((sb, b)) => (sa, node(if sa == sb { plus } else { minus }, a, b)),
                None => (sa, a),
            });
        }
        level = next;
    }
    // The first operand is positive, so the whole chain is the one remaining run.
    let mut level = level.into_iter();
    match level.next() {
        Some((_, e)) => e,
        None => unreachable!("a chain has at least one operand"),
    }
}
