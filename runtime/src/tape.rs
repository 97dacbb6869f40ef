//! A flat instruction tape for the DAG nodes one function needs, evaluated in order.

use bgdsl_codegen::equations::dag::{self, Dag, Id, Node};
use bgdsl_codegen::ir::index::IndexVec;

#[derive(Clone, Copy, Debug)]
enum Op {
    Const(f64),
    Time,
    State(usize),
    Input(usize),
    Neg(usize),
    Add(usize, usize),
    Sub(usize, usize),
    Mul(usize, usize),
    Div(usize, usize),
    Powi(usize, i32),
    Pow(usize, usize),
    Func(dag::Func, usize),
    Max(usize, usize),
    Min(usize, usize),
}

#[derive(Clone, Debug)]
pub struct Tape {
    ops: Vec<Op>,
    roots: Vec<usize>,
}

impl Tape {
    /// The nodes reachable from `roots`, in id order (a topological order), renumbered to
    /// consecutive slots.
    pub fn new(dag: &Dag, roots: &[Id]) -> Self {
        let mut needed: IndexVec<Id, bool> = IndexVec::from_elem(false, dag.len());
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if !std::mem::replace(&mut needed[id], true) {
                stack.extend(dag.node(id).children());
            }
        }
        let mut slot: IndexVec<Id, usize> = IndexVec::from_elem(usize::MAX, dag.len());
        let mut ops = Vec::new();
        for (id, &node) in dag.nodes().iter_enumerated() {
            if !needed[id] {
                continue;
            }
            let s = |c: Id| slot[c];
            let op = match node {
                Node::Const(b) => Op::Const(f64::from_bits(b)),
                Node::Time => Op::Time,
                Node::State(i) => Op::State(i as usize),
                Node::Input(i) => Op::Input(i as usize),
                Node::Var(_) => Op::Const(f64::NAN),
                Node::Neg(a) => Op::Neg(s(a)),
                Node::Add(a, b) => Op::Add(s(a), s(b)),
                Node::Sub(a, b) => Op::Sub(s(a), s(b)),
                Node::Mul(a, b) => Op::Mul(s(a), s(b)),
                Node::Div(a, b) => Op::Div(s(a), s(b)),
                Node::Powi(a, n) => Op::Powi(s(a), n),
                Node::Pow(a, b) => Op::Pow(s(a), s(b)),
                Node::Func(f, a) => Op::Func(f, s(a)),
                Node::Max(a, b) => Op::Max(s(a), s(b)),
                Node::Min(a, b) => Op::Min(s(a), s(b)),
            };
            slot[id] = ops.len();
            ops.push(op);
        }
        Tape {
            ops,
            roots: roots.iter().map(|&r| slot[r]).collect(),
        }
    }

    pub fn eval(&self, t: f64, x: &[f64], u: &[f64], v: &mut Vec<f64>, out: &mut [f64]) {
        v.clear();
        v.reserve(self.ops.len());
        for op in &self.ops {
            let r = match *op {
                Op::Const(c) => c,
                Op::Time => t,
                Op::State(i) => x[i],
                Op::Input(i) => u[i],
                Op::Neg(a) => -v[a],
                Op::Add(a, b) => v[a] + v[b],
                Op::Sub(a, b) => v[a] - v[b],
                Op::Mul(a, b) => v[a] * v[b],
                Op::Div(a, b) => v[a] / v[b],
                Op::Powi(a, n) => dag::powi(v[a], n),
                Op::Pow(a, b) => v[a].powf(v[b]),
                Op::Func(f, a) => f.apply(v[a]),
                Op::Max(a, b) => v[a].max(v[b]),
                Op::Min(a, b) => v[a].min(v[b]),
            };
            v.push(r);
        }
        for (o, &r) in out.iter_mut().zip(&self.roots) {
            *o = v[r];
        }
    }
}
