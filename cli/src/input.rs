//! `bgsim simulate --input`: values for a scene's `input` sources, from a CSV table or from an
//! expression in the language's time functions, and [`Driven`], the scene with those inputs
//! plugged in.
//!
//! The integrators see [`Driven`] as a system without inputs: every call evaluates `u(t)` and
//! passes it to the scene. A table is linear between rows, or held (zero-order hold, the row's
//! value on `[t_k, t_{k+1})`) with `--input-hold`; before its first row and after its last the
//! end values hold. Its rows are breakpoints (jumps when held, kinks when linear), merged with
//! the scene's own, so methods that honour breakpoints end a step on each. Expressions are
//! parsed and lowered by the compiler's own front end (`bgdsl_codegen::syntax`, `sema::expr`),
//! so they accept exactly the language's functions and the model's parameters.

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::rc::Rc;

use bgdsl::{StateKind, System};
use bgdsl_codegen::diagnostic::{SourceFile, Span};
use bgdsl_codegen::equations::SceneEquations;
use bgdsl_codegen::equations::dag::{Dag, Id, Node};

use crate::Failure;

/// A table read from an input CSV: `t` and one column per named input.
#[derive(Clone, Debug)]
pub struct Table {
    pub names: Vec<String>,
    pub t: Vec<f64>,
    /// One column per name, each as long as `t`.
    pub cols: Vec<Vec<f64>>,
    pub hold: bool,
}

impl Table {
    /// Reads and checks a CSV file: a header `t,NAME,...`, then rows of numbers with strictly
    /// increasing `t`. Every error names the file and its 1-based line.
    pub fn read(file: &str, hold: bool) -> Result<Table, Failure> {
        let text = std::fs::read_to_string(file)
            .map_err(|e| Failure(format!("{file}: error: cannot read the input file: {e}")))?;
        Table::parse(file, &text, hold)
    }

    pub fn parse(file: &str, text: &str, hold: bool) -> Result<Table, Failure> {
        // A byte-order mark, as spreadsheet programs write, is not part of the header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let err = |line: usize, msg: String| Failure(format!("{file}:{line}: error: {msg}"));
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty());
        let Some((hl, header)) = lines.next() else {
            return Err(Failure(format!(
                "{file}: error: the input file is empty; it needs a header `t,NAME,...` and rows"
            )));
        };
        let fields: Vec<&str> = header.split(',').map(str::trim).collect();
        if fields[0] != "t" {
            return Err(err(
                hl,
                format!(
                    "the first column must be `t` (the time in seconds), found `{}`",
                    fields[0]
                ),
            ));
        }
        if fields.len() < 2 {
            return Err(err(
                hl,
                "the header names no input: write `t,NAME,...` with the scene's input sources"
                    .into(),
            ));
        }
        let names: Vec<String> = fields[1..].iter().map(|s| s.to_string()).collect();
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(err(hl, format!("column {} has no name", i + 2)));
            }
            if names[..i].contains(n) {
                return Err(err(hl, format!("column `{n}` appears twice")));
            }
        }
        let mut t = Vec::new();
        let mut cols = vec![Vec::new(); names.len()];
        for (ln, line) in lines {
            let row: Vec<&str> = line.split(',').map(str::trim).collect();
            if row.len() != fields.len() {
                return Err(err(
                    ln,
                    format!(
                        "{} field{} where the header has {} ({})",
                        row.len(),
                        if row.len() == 1 { "" } else { "s" },
                        fields.len(),
                        fields.join(",")
                    ),
                ));
            }
            let mut vals = Vec::with_capacity(row.len());
            for (v, name) in row.iter().zip(&fields) {
                let x: f64 = v
                    .parse()
                    .map_err(|_| err(ln, format!("column `{name}`: `{v}` is not a number")))?;
                if !x.is_finite() {
                    return Err(err(
                        ln,
                        format!("column `{name}`: {v} is not a finite number"),
                    ));
                }
                vals.push(x);
            }
            if let Some(&prev) = t.last()
                && vals[0] <= prev
            {
                return Err(err(
                    ln,
                    format!(
                        "t = {} does not come after the previous row's t = {prev}: rows must be in \
                         strictly increasing time",
                        row[0]
                    ),
                ));
            }
            t.push(vals[0]);
            for (c, v) in cols.iter_mut().zip(&vals[1..]) {
                c.push(*v);
            }
        }
        if t.is_empty() {
            return Err(err(hl, "the header is not followed by any row".into()));
        }
        if t[0] > 0.0 {
            return Err(Failure(format!(
                "{file}:{}: error: the first row is at t = {}, after the start t = 0: add a row \
                 at t = 0",
                text.lines()
                    .enumerate()
                    .filter(|(_, l)| !l.trim().is_empty())
                    .nth(1)
                    .map_or(hl + 1, |(i, _)| i + 1),
                t[0]
            )));
        }
        Ok(Table {
            names,
            t,
            cols,
            hold,
        })
    }

    /// The segment of `t`: the last row at or before it (0 before the first row).
    fn row(&self, t: f64) -> usize {
        self.t.partition_point(|&r| r <= t).saturating_sub(1)
    }

    fn value(&self, col: usize, t: f64) -> f64 {
        let c = &self.cols[col];
        let k = self.row(t);
        if self.hold || t <= self.t[0] || k + 1 >= self.t.len() {
            return c[k];
        }
        let (t0, t1) = (self.t[k], self.t[k + 1]);
        let s = (t - t0) / (t1 - t0);
        c[k] + s * (c[k + 1] - c[k])
    }

    /// The right-hand derivative in `t`.
    fn slope(&self, col: usize, t: f64) -> f64 {
        let k = self.row(t);
        if self.hold || t < self.t[0] || k + 1 >= self.t.len() {
            return 0.0;
        }
        let c = &self.cols[col];
        (c[k + 1] - c[k]) / (self.t[k + 1] - self.t[k])
    }
}

/// An expression of `t`, lowered into its own DAG with its time derivative.
#[derive(Clone, Debug)]
pub struct TimeExpr {
    dag: Dag,
    value: Id,
    slope: Id,
}

impl TimeExpr {
    /// Parses and lowers `text` for the input `name`; `params` are the scene's parameters.
    pub fn new(name: &str, text: &str, params: &HashMap<String, f64>) -> Result<Self, Failure> {
        let shown = format!("--input {name}={text}");
        let render = |span: Span, msg: &str| {
            let col = match span {
                Span::Text { lo, .. } => SourceFile::new("", text).line_col(lo).1,
                Span::Tokens(_) | Span::Synthetic => 1,
            };
            let msg = msg.replace("the end of the model", "the end of the expression");
            Failure(format!(
                "{shown}: error: at column {col} of the expression: {msg}"
            ))
        };
        if text.trim().is_empty() {
            return Err(Failure(format!(
                "{shown}: error: the expression is empty; write e.g. `--input {name}=2*step(0.5)`"
            )));
        }
        let expr = bgdsl_codegen::syntax::parse_expr_text(text).map_err(|d| {
            let first = &d.errors[0];
            render(first.span, &first.message)
        })?;
        let mut dag = Dag::new();
        let context = format!("the --input expression for `{name}`");
        let scope = bgdsl_codegen::sema::expr::Scope {
            params,
            locals: &[],
            time: true,
            context: &context,
        };
        let value = bgdsl_codegen::sema::expr::lower(&mut dag, &expr, &scope)
            .map_err(|d| render(d.span, &d.message))?;
        let time = dag.time();
        let slope = dag.diff(value, time);
        Ok(TimeExpr { dag, value, slope })
    }

    fn eval(&self, id: Id, t: f64) -> f64 {
        self.dag.eval(&[id], |n| match n {
            Node::Time => t,
            _ => f64::NAN,
        })[0]
    }

    fn is_constant(&self) -> bool {
        self.dag.as_const(self.value).is_some()
    }

    /// Times after 0 where the expression jumps or has a kink, found by the compiler's own
    /// breakpoint finder (the same rule as a scene's `BREAKPOINTS`, docs/LANGUAGE.md §1.11).
    pub fn breakpoints(&self) -> Vec<f64> {
        bgdsl_codegen::equations::time::breakpoints(&self.dag, &[self.value])
    }
}

/// Where one input's values come from.
#[derive(Clone, Debug)]
pub enum Signal {
    Table { table: Rc<Table>, col: usize },
    Expr(Rc<TimeExpr>),
}

impl Signal {
    fn value(&self, t: f64) -> f64 {
        match self {
            Signal::Table { table, col } => table.value(*col, t),
            Signal::Expr(e) => e.eval(e.value, t),
        }
    }

    fn slope(&self, t: f64) -> f64 {
        match self {
            Signal::Table { table, col } => table.slope(*col, t),
            Signal::Expr(e) => e.eval(e.slope, t),
        }
    }

    fn is_constant(&self) -> bool {
        match self {
            Signal::Table { table, col } => {
                let c = &table.cols[*col];
                c.iter().all(|v| *v == c[0])
            }
            Signal::Expr(e) => e.is_constant(),
        }
    }
}

/// The signals bound to a scene's inputs, in input order, and their breakpoints.
pub struct Bound {
    pub signals: Vec<Signal>,
    pub breakpoints: Vec<f64>,
    /// Notes for stderr (e.g. a table that ends before the run does).
    pub warnings: Vec<String>,
}

/// Binds the `--input` arguments to the scene's input sources `inputs` (in order). Each
/// argument is `NAME=EXPR` when the text before its first `=` is an input's name, else a CSV
/// file.
pub fn bind(
    file: &str,
    scene: &str,
    inputs: &[String],
    args: &[String],
    hold: bool,
    t_end: f64,
    params: &HashMap<String, f64>,
) -> Result<Bound, Failure> {
    if inputs.is_empty() {
        if let Some(a) = args.first() {
            return Err(Failure(format!(
                "--input {a}: error: scene `{scene}` of {file} has no input sources (a source \
                 declared `= input`), so there is nothing to drive; leave out --input"
            )));
        }
        return Ok(Bound {
            signals: Vec::new(),
            breakpoints: Vec::new(),
            warnings: Vec::new(),
        });
    }
    let list = inputs.join(", ");
    let mut given: Vec<Option<(Signal, String)>> = vec![None; inputs.len()];
    let mut breakpoints = Vec::new();
    let mut warnings = Vec::new();
    let mut tables: Vec<&str> = Vec::new();
    for a in args {
        let as_expr = a
            .split_once('=')
            .and_then(|(n, e)| inputs.iter().position(|i| i == n.trim()).map(|k| (k, e)));
        if let Some((k, e)) = as_expr {
            let name = &inputs[k];
            if let Some((_, from)) = &given[k] {
                return Err(Failure(format!(
                    "--input {a}: error: input `{name}` is already given by {from}"
                )));
            }
            let ex = TimeExpr::new(name, e, params)?;
            breakpoints.extend(ex.breakpoints());
            given[k] = Some((Signal::Expr(Rc::new(ex)), format!("--input {a}")));
            continue;
        }
        if !std::path::Path::new(a).is_file() {
            let hint = match a.split_once('=') {
                Some((n, _)) => format!(
                    "`{}` is not an input of scene `{scene}` (its inputs: {list})",
                    n.trim()
                ),
                None => format!(
                    "no such file; or give an expression as NAME=EXPR with NAME one of: {list}"
                ),
            };
            return Err(Failure(format!("--input {a}: error: {hint}")));
        }
        let table = Rc::new(Table::read(a, hold)?);
        tables.push(a.as_str());
        for (c, n) in table.names.iter().enumerate() {
            let Some(k) = inputs.iter().position(|i| i == n) else {
                return Err(Failure(format!(
                    "{a}:1: error: column `{n}` is not an input of scene `{scene}`; its inputs: \
                     {list}"
                )));
            };
            if let Some((_, from)) = &given[k] {
                return Err(Failure(format!(
                    "{a}:1: error: input `{n}` is already given by {from}"
                )));
            }
            given[k] = Some((
                Signal::Table {
                    table: table.clone(),
                    col: c,
                },
                a.clone(),
            ));
        }
        breakpoints.extend(table.t.iter().copied().filter(|t| *t > 0.0));
        // A held table's last row holds by definition; a linear one that stops early was
        // probably meant to go on.
        if let Some(&last) = table.t.last()
            && last < t_end
            && !hold
        {
            warnings.push(format!(
                "{a}: warning: the table ends at t = {last}, before the end of the run ({t_end}): \
                 its last row's values are held from there on"
            ));
        }
    }
    let missing: Vec<&str> = inputs
        .iter()
        .zip(&given)
        .filter(|(_, g)| g.is_none())
        .map(|(n, _)| n.as_str())
        .collect();
    if let (Some(first), Some(csv)) = (missing.first(), tables.first()) {
        let names = missing
            .iter()
            .map(|m| format!("`{m}`"))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(Failure(format!(
            "{csv}:1: error: the header has no column for {names} (scene `{scene}` has the \
             inputs {list}): add the column{}, or give it with --input {first}=EXPR",
            if missing.len() == 1 { "" } else { "s" }
        )));
    }
    if !missing.is_empty() {
        let (s, them) = if missing.len() == 1 {
            ("", "it")
        } else {
            ("s", "them")
        };
        return Err(Failure(format!(
            "{file}: error: scene `{scene}` has input source{s} {} and no value is given for \
             {them}: use --input NAME=EXPR (e.g. --input {}=2*step(0.5)) or --input FILE.csv \
             with a header `t,{}`",
            missing
                .iter()
                .map(|m| format!("`{m}`"))
                .collect::<Vec<_>>()
                .join(", "),
            missing[0],
            missing.join(",")
        )));
    }
    breakpoints.sort_by(f64::total_cmp);
    breakpoints.dedup();
    Ok(Bound {
        signals: given
            .into_iter()
            .map(|g| g.map(|g| g.0))
            .map(Option::unwrap)
            .collect(),
        breakpoints,
        warnings,
    })
}

/// `df/du` of a scene, from its equations: the structural nonzeros `(i, k)` and their
/// expressions, for `B du/dt` in [`Driven::time_derivative`].
pub struct InputJacobian<'a> {
    pub eq: &'a SceneEquations,
}

impl InputJacobian<'_> {
    fn add_product(&self, t: f64, x: &[f64], u: &[f64], du: &[f64], out: &mut [f64]) {
        let ids: Vec<Id> = self.eq.input_jacobian.iter().map(|e| e.value).collect();
        let vals = self.eq.dag.eval(&ids, |n| match *n {
            Node::Time => t,
            Node::State(i) => x[i as usize],
            Node::Input(k) => u[k as usize],
            _ => f64::NAN,
        });
        for (e, v) in self.eq.input_jacobian.iter().zip(vals) {
            out[e.row] += v * du[e.col];
        }
    }
}

/// Why a run was stopped from inside: set by the sample callback, read by [`Driven`], whose
/// derivative then returns NaN so that the integrator gives up at once.
#[derive(Default)]
pub struct Stop {
    pub requested: Cell<bool>,
}

impl Stop {
    pub fn is_set(&self) -> bool {
        self.requested.get() || crate::interrupt::requested()
    }
}

/// A scene with its inputs evaluated from [`Signal`]s: a [`System`] without inputs.
pub struct Driven<'a> {
    inner: &'a dyn System,
    signals: Vec<Signal>,
    breakpoints: Vec<f64>,
    jac_u: Option<InputJacobian<'a>>,
    stop: &'a Stop,
    u: RefCell<Vec<f64>>,
}

impl<'a> Driven<'a> {
    pub fn new(
        inner: &'a dyn System,
        bound: Bound,
        jac_u: Option<InputJacobian<'a>>,
        stop: &'a Stop,
    ) -> Self {
        assert_eq!(
            bound.signals.len(),
            inner.n_inputs(),
            "Driven: one signal per input"
        );
        let mut bp: Vec<f64> = inner.breakpoints().to_vec();
        bp.extend(bound.breakpoints);
        bp.sort_by(f64::total_cmp);
        bp.dedup();
        Driven {
            u: RefCell::new(vec![0.0; inner.n_inputs()]),
            inner,
            signals: bound.signals,
            breakpoints: bp,
            jac_u,
            stop,
        }
    }

    /// The inputs at `t`.
    pub fn inputs_at(&self, t: f64, u: &mut [f64]) {
        for (v, s) in u.iter_mut().zip(&self.signals) {
            *v = s.value(t);
        }
    }

    fn with_u<R>(&self, t: f64, f: impl FnOnce(&[f64]) -> R) -> R {
        let mut u = self.u.borrow_mut();
        self.inputs_at(t, &mut u);
        f(&u)
    }
}

impl System for Driven<'_> {
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }
    fn n_inputs(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        self.inner.n_outputs()
    }
    fn state_name(&self, i: usize) -> &str {
        self.inner.state_name(i)
    }
    fn state_kind(&self, i: usize) -> StateKind {
        self.inner.state_kind(i)
    }
    fn output_name(&self, i: usize) -> &str {
        self.inner.output_name(i)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.inner.initial_state(x0)
    }
    fn derivative(&self, t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        if self.stop.is_set() {
            // Stop the integrator at its next check instead of running to the end.
            dx.fill(f64::NAN);
            return;
        }
        self.with_u(t, |u| self.inner.derivative(t, x, u, dx))
    }
    fn outputs(&self, t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        self.with_u(t, |u| self.inner.outputs(t, x, u, y))
    }
    fn energy(&self, t: f64, x: &[f64], _u: &[f64]) -> f64 {
        self.with_u(t, |u| self.inner.energy(t, x, u))
    }
    fn jacobian_rows(&self) -> &[usize] {
        self.inner.jacobian_rows()
    }
    fn jacobian_cols(&self) -> &[usize] {
        self.inner.jacobian_cols()
    }
    fn jacobian(&self, t: f64, x: &[f64], _u: &[f64], values: &mut [f64]) {
        self.with_u(t, |u| self.inner.jacobian(t, x, u, values))
    }
    fn is_linear(&self) -> bool {
        self.inner.is_linear()
    }
    fn is_autonomous(&self) -> bool {
        self.inner.is_autonomous() && self.signals.iter().all(Signal::is_constant)
    }
    fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }
    fn time_derivative(&self, t: f64, x: &[f64], _u: &[f64], dfdt: &mut [f64]) -> bool {
        let u = {
            let mut u = self.u.borrow_mut();
            self.inputs_at(t, &mut u);
            u.clone()
        };
        if !self.inner.time_derivative(t, x, &u, dfdt) {
            return false;
        }
        if self.signals.iter().all(Signal::is_constant) {
            return true;
        }
        let Some(jac) = &self.jac_u else {
            return false;
        };
        let du: Vec<f64> = self.signals.iter().map(|s| s.slope(t)).collect();
        jac.add_product(t, x, &u, &du, dfdt);
        true
    }
    fn spectral_radius_bound(&self) -> Option<f64> {
        self.inner.spectral_radius_bound()
    }
    fn n_constraints(&self) -> usize {
        self.inner.n_constraints()
    }
    fn constraint_name(&self, k: usize) -> &str {
        self.inner.constraint_name(k)
    }
    fn violated_constraint(&self, t: f64, x: &[f64], _u: &[f64]) -> Option<usize> {
        // A gap may depend on a driven input (a prescribed indenter position).
        self.with_u(t, |u| self.inner.violated_constraint(t, x, u))
    }
    fn exact_map(&self) -> Option<bgdsl::ExactMap<'_, f64>> {
        // The map's input term needs the inputs, which this system does not pass on.
        if self.inner.n_inputs() == 0 {
            self.inner.exact_map()
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `dx/dt = -x + 2 u` with breakpoints of its own and an exact time derivative.
    struct Lag;
    impl System for Lag {
        fn n_states(&self) -> usize {
            1
        }
        fn n_inputs(&self) -> usize {
            1
        }
        fn n_outputs(&self) -> usize {
            1
        }
        fn state_name(&self, _i: usize) -> &str {
            "x"
        }
        fn state_kind(&self, _i: usize) -> StateKind {
            StateKind::Displacement
        }
        fn output_name(&self, _i: usize) -> &str {
            "x"
        }
        fn initial_state(&self, x0: &mut [f64]) {
            x0[0] = 0.0;
        }
        fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0] + 2.0 * u[0];
        }
        fn outputs(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
            y[0] = x[0];
        }
        fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 {
            0.0
        }
        fn jacobian_rows(&self) -> &[usize] {
            &[0]
        }
        fn jacobian_cols(&self) -> &[usize] {
            &[0]
        }
        fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], v: &mut [f64]) {
            v[0] = -1.0;
        }
        fn breakpoints(&self) -> &[f64] {
            &[0.25, 2.0]
        }
        fn time_derivative(&self, _t: f64, _x: &[f64], _u: &[f64], dfdt: &mut [f64]) -> bool {
            dfdt[0] = 0.0;
            true
        }
    }

    /// The same scene from the language, for its input Jacobian `df/du = 2`.
    fn lag_equations() -> SceneEquations {
        let c = bgdsl_codegen::compile_text(
            "model lag { Se src = input; 1 j; R r = 1.0; C c { stiffness: 1.0 }; \
             TF n = 0.5; bond src -> n; bond n -> j; bond j -> r; bond j -> c; output c.q; }",
        )
        .unwrap();
        c.scenes[0].clone()
    }

    fn table(text: &str, hold: bool) -> Rc<Table> {
        Rc::new(Table::parse("in.csv", text, hold).unwrap())
    }

    #[test]
    fn tables_interpolate_or_hold_and_their_rows_are_breakpoints() {
        let tab = table("t,src\n0,0\n1,2\n3,2\n", false);
        let held = table("t,src\n0,0\n1,2\n3,2\n", true);
        assert_eq!(tab.value(0, 0.5), 1.0);
        assert_eq!(held.value(0, 0.5), 0.0);
        assert_eq!(held.value(0, 1.0), 2.0, "right-continuous at a row");
        assert_eq!(tab.value(0, 10.0), 2.0, "held after the last row");
        assert_eq!(tab.slope(0, 0.5), 2.0);
        assert_eq!(tab.slope(0, 1.0), 0.0, "the right-hand slope at a kink");
        assert_eq!(held.slope(0, 0.5), 0.0);
        let stop = Stop::default();
        let bound = Bound {
            signals: vec![Signal::Table { table: tab, col: 0 }],
            breakpoints: vec![1.0, 3.0],
            warnings: Vec::new(),
        };
        let eq = lag_equations();
        let d = Driven::new(&Lag, bound, Some(InputJacobian { eq: &eq }), &stop);
        assert_eq!(d.breakpoints(), [0.25, 1.0, 2.0, 3.0]);
        assert_eq!(d.n_inputs(), 0);
        assert!(!d.is_autonomous());
        let mut dx = [0.0];
        d.derivative(0.5, &[0.0], &[], &mut dx);
        assert_eq!(dx, [2.0]);
        // dfdt = the inner's 0 plus B du/dt = 2 * 2.
        let mut dfdt = [f64::NAN];
        assert!(d.time_derivative(0.5, &[0.0], &[], &mut dfdt));
        assert!((dfdt[0] - 4.0).abs() < 1e-15, "{dfdt:?}");
        // Without the input Jacobian there is no B: no time derivative either.
        let bound = Bound {
            signals: vec![Signal::Table {
                table: table("t,src\n0,0\n1,2\n", false),
                col: 0,
            }],
            breakpoints: vec![],
            warnings: Vec::new(),
        };
        let d = Driven::new(&Lag, bound, None, &stop);
        assert!(!d.time_derivative(0.5, &[0.0], &[], &mut dfdt));
        // A stop request poisons the derivative so that the integrator gives up.
        stop.requested.set(true);
        d.derivative(0.5, &[0.0], &[], &mut dx);
        assert!(dx[0].is_nan());
    }

    #[test]
    fn tables_from_spreadsheets_parse() {
        let t = Table::parse("in.csv", "\u{feff}t, src\r\n0, 1\r\n\r\n2, 3\r\n", false).unwrap();
        assert_eq!(
            (t.names.as_slice(), t.t.as_slice()),
            (&["src".to_string()][..], &[0.0, 2.0][..])
        );
        assert_eq!(t.value(0, 1.0), 2.0);
    }

    #[test]
    fn expressions_give_values_slopes_and_breakpoints() {
        let params = HashMap::from([("a".to_string(), 3.0)]);
        let e = TimeExpr::new("src", "a * ramp(0.5) + pulse(1, 2)", &params).unwrap();
        let mut bp = e.breakpoints();
        bp.sort_by(f64::total_cmp);
        bp.dedup();
        assert_eq!(bp, [0.5, 1.0, 2.0]);
        let s = Signal::Expr(Rc::new(e));
        assert_eq!(s.value(1.5), 3.0 + 1.0);
        assert_eq!(s.slope(1.5), 3.0);
        assert_eq!(s.value(0.25), 0.0);
        let err = TimeExpr::new("src", "sin(x)", &params).unwrap_err().0;
        assert!(
            err.contains("at column 5") && err.contains("unknown name `x`"),
            "{err}"
        );
        let err = TimeExpr::new("src", "1 2", &params).unwrap_err().0;
        assert!(
            err.contains("at column 3") && err.contains("after the expression"),
            "{err}"
        );
    }
}
