//! The explicit time dependence of a scene: its breakpoints and its symbolic `∂f/∂t`.
//!
//! Both walk the derivative's DAG bottom-up in id order (children have smaller ids than
//! their parents), never recursively, so deep source expressions cost no stack.
//!
//! **Breakpoints** are the times in `(0, ∞)` at which a piecewise node that depends on `t`
//! alone switches: `H(a)` (`step`, `pulse`), `sign(a)` and `abs(a)` where `a` crosses 0, and
//! `max(a, b)`, `min(a, b)` (`ramp`) where `a - b` does. They are found when the switching
//! argument is affine in `t` (every `step`, `pulse` and `ramp` of the language, and `abs`,
//! `sign`, `min`, `max` of affine expressions of `t`, such as `min(t, 2)`), exactly, or
//! affine between switches of its own parts (a held ramp `min(ramp(0.5), 1)`, a step of a
//! sum of pulses), from its line on each piece. Each time is then moved to the first `f64`
//! at which the argument, evaluated as the generated code evaluates it, is on its new side.
//! A piecewise node whose argument depends on a state or an input switches at a time no
//! compiler can know, and one whose argument is a nonlinear function of `t`
//! (`sign(sin(t))`) has switching times this analysis does not solve for: neither is
//! listed, and integrators meet them with their ordinary step control.
//!
//! **`∂f/∂t`** is the forward derivative in `t` with states and inputs held, with
//! right-hand derivatives for the piecewise nodes, so that at a breakpoint it is the
//! derivative of the piece that holds from there on: `d/dt H(a) = d/dt sign(a) = 0`,
//! `d/dt |a| = s a'` and `d/dt max(a, b) = a'` or `b'`, chosen by the side that is active
//! just after `t` (the sign of `a - b`, or on a tie the sign of `a' - b'`).

use crate::ir::dag::{Dag, Func, Id, Node};
use crate::ir::index::IndexVec;

/// The nodes reachable from `roots`, as a mask over ids `0..=max(roots)`.
fn reachable(dag: &Dag, roots: &[Id]) -> IndexVec<Id, bool> {
    let n = roots.iter().copied().max().map_or(0, |m| m.index() + 1);
    let mut reach = IndexVec::from_elem(false, n);
    let mut stack: Vec<Id> = roots.to_vec();
    while let Some(id) = stack.pop() {
        if !std::mem::replace(&mut reach[id], true) {
            stack.extend(dag.node(id).children());
        }
    }
    reach
}

/// `slope * t + intercept`, when a node is affine in `t` with constant coefficients.
type Affine = Option<(f64, f64)>;

fn affine(node: Node, aff: &IndexVec<Id, Affine>) -> Affine {
    let of = |c: Id| aff[c];
    match node {
        Node::Const(b) => Some((0.0, f64::from_bits(b))),
        Node::Time => Some((1.0, 0.0)),
        Node::Neg(a) => of(a).map(|(s, c)| (-s, -c)),
        Node::Add(a, b) => {
            let ((sa, ca), (sb, cb)) = (of(a)?, of(b)?);
            Some((sa + sb, ca + cb))
        }
        Node::Sub(a, b) => {
            let ((sa, ca), (sb, cb)) = (of(a)?, of(b)?);
            Some((sa - sb, ca - cb))
        }
        Node::Mul(a, b) => {
            let ((sa, ca), (sb, cb)) = (of(a)?, of(b)?);
            if sa == 0.0 {
                Some((ca * sb, ca * cb))
            } else if sb == 0.0 {
                Some((sa * cb, ca * cb))
            } else {
                None
            }
        }
        Node::Div(a, b) => {
            let ((sa, ca), (sb, cb)) = (of(a)?, of(b)?);
            (sb == 0.0 && cb != 0.0).then_some((sa / cb, ca / cb))
        }
        // Anything else of a non-constant argument is not affine (a constant one would have
        // been folded by the DAG's constructors).
        _ => None,
    }
}

/// A function of `t` alone that is affine (`degree` 1) or constant (`degree` 0) between
/// its `kinks` (sorted times, before the start included, where it or a part of it switches):
/// a ramp held by `min`, a sum of pulses.
#[derive(Clone, Debug)]
struct Piecewise {
    degree: u8,
    kinks: Vec<f64>,
}

fn merge(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut k: Vec<f64> = a.iter().chain(b).copied().collect();
    k.sort_by(f64::total_cmp);
    k.dedup();
    k
}

/// The piecewise form of `node` from its children's, before its own switches are added.
fn piecewise(node: Node, pw: &IndexVec<Id, Option<Piecewise>>) -> Option<Piecewise> {
    let of = |c: Id| pw[c].as_ref();
    let both = |a: Id, b: Id, degree: u8| {
        let (pa, pb) = (of(a)?, of(b)?);
        Some(Piecewise {
            degree,
            kinks: merge(&pa.kinks, &pb.kinks),
        })
    };
    let deg = |c: Id| of(c).map_or(u8::MAX, |p| p.degree);
    match node {
        Node::Const(_) => Some(Piecewise {
            degree: 0,
            kinks: Vec::new(),
        }),
        Node::Time => Some(Piecewise {
            degree: 1,
            kinks: Vec::new(),
        }),
        Node::State(_) | Node::Input(_) | Node::Var(_) => None,
        Node::Neg(a) => of(a).cloned(),
        Node::Add(a, b) | Node::Sub(a, b) | Node::Max(a, b) | Node::Min(a, b) => {
            both(a, b, deg(a).max(deg(b)))
        }
        Node::Mul(a, b) if deg(a).saturating_add(deg(b)) <= 1 => both(a, b, deg(a) + deg(b)),
        Node::Div(a, b) if deg(b) == 0 => both(a, b, deg(a)),
        Node::Pow(a, b) if deg(a) == 0 && deg(b) == 0 => both(a, b, 0),
        Node::Powi(a, _) if deg(a) == 0 => of(a).cloned(),
        Node::Func(Func::Step | Func::Sign, a) => of(a).map(|p| Piecewise {
            degree: 0,
            kinks: p.kinks.clone(),
        }),
        Node::Func(Func::Abs, a) => of(a).cloned(),
        // A smooth function of a piecewise-constant argument is piecewise constant.
        Node::Func(_, a) if deg(a) == 0 => of(a).cloned(),
        _ => None,
    }
}

/// The value at `t` of `root`, a node of `t` alone, computed as the emitted code and the twin
/// compute it (the one definition of each operation, [`crate::ir::dag::apply`]). `t_ids` lists the
/// nodes of `t` alone in increasing id order, so only those up to `root` are evaluated (in a
/// large scene, the loads' few nodes), into `vals`, a scratch indexed by id.
fn eval_at(dag: &Dag, t_ids: &[Id], root: Id, t: f64, vals: &mut IndexVec<Id, f64>) -> f64 {
    for &id in t_ids.iter().take_while(|&&id| id <= root) {
        let node = dag.node(id);
        vals[id] = match node {
            Node::Time => t,
            _ => crate::ir::dag::apply(&node, |c| vals[c]),
        };
    }
    vals[root]
}

/// A switching argument `a - b` (`b` absent for `H(a)`, `sign(a)`, `|a|`: `max` and `min`
/// compare `a` with `b`, which for finite values is the sign of `a - b`).
struct Switch<'d> {
    dag: &'d Dag,
    t_ids: &'d [Id],
    vals: &'d mut IndexVec<Id, f64>,
    a: Id,
    b: Option<Id>,
    /// A jump of `H` (else a kink or a jump of `sign`).
    heaviside: bool,
}

impl Switch<'_> {
    fn value(&mut self, t: f64) -> f64 {
        let va = eval_at(self.dag, self.t_ids, self.a, t, self.vals);
        let vb = match self.b {
            Some(b) => eval_at(self.dag, self.t_ids, b, t, self.vals),
            None => 0.0,
        };
        va - vb
    }

    /// Whether the argument is on its side after a crossing at `t` with sign `slope`. A
    /// rising argument is there from `g = 0` on. A falling one is too for a kink (`|g|`,
    /// `max`, `min` are continuous: the tie belongs to both pieces) and for `sign` (0 at the
    /// tie, no longer the old value), but `H(0) = 1` still holds the old value of a falling
    /// `H`, whose new side is `g < 0`.
    fn after(&mut self, t: f64, slope: f64) -> bool {
        let v = self.value(t);
        if slope > 0.0 {
            v >= 0.0
        } else if self.heaviside {
            v < 0.0
        } else {
            v <= 0.0
        }
    }

    /// The zero of `slope * t + intercept`, moved (by a few units in the last place, as a
    /// rule) to the first `f64` time at which the evaluated argument is on its side after the
    /// crossing, so that an integrator that restarts there sees the new piece at once: a
    /// bracket around the line's zero widened by doublings, then bisection down to adjacent
    /// floats. `None` when the evaluated argument does not switch near the line's zero.
    fn crossing(&mut self, slope: f64, intercept: f64) -> Option<f64> {
        if slope == 0.0 || !slope.is_finite() {
            return None;
        }
        let r = -intercept / slope;
        if !r.is_finite() {
            return None;
        }
        let reach = 1e-6 * r.abs().max(1.0);
        // At most about 130 doublings from here to `reach`, even for a zero near 0.
        let mut step = f64::EPSILON * r.abs().max(1e-30);
        let (mut lo, mut hi) = if self.after(r, slope) {
            // Down until before the switch.
            loop {
                let lo = r - step;
                if !self.after(lo, slope) {
                    break (lo, r);
                }
                step *= 2.0;
                if step > reach {
                    return None;
                }
            }
        } else {
            loop {
                let hi = r + step;
                if self.after(hi, slope) {
                    break (r, hi);
                }
                step *= 2.0;
                if step > reach {
                    return None;
                }
            }
        };
        // `lo` is before the switch, `hi` after it.
        while lo.next_up() < hi {
            let mid = lo + (hi - lo) / 2.0;
            if mid <= lo || mid >= hi {
                break;
            }
            if self.after(mid, slope) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(hi)
    }

    /// The crossings of an argument that is affine between `kinks`: on each interval its
    /// line through two interior points, and that line's zero when it lies inside (a zero
    /// on a kink is that kink, listed already).
    fn crossings(&mut self, kinks: &[f64]) -> Vec<f64> {
        let mut ends = vec![f64::NEG_INFINITY];
        ends.extend_from_slice(kinks);
        ends.push(f64::INFINITY);
        let mut out = Vec::new();
        for w in ends.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let (p, q) = match (lo.is_finite(), hi.is_finite()) {
                (true, true) => (lo + (hi - lo) / 3.0, lo + 2.0 * (hi - lo) / 3.0),
                (false, true) => (hi - 2.0 * hi.abs().max(1.0), hi - hi.abs().max(1.0)),
                (true, false) => (lo + lo.abs().max(1.0), lo + 2.0 * lo.abs().max(1.0)),
                (false, false) => (0.0, 1.0),
            };
            let (gp, gq) = (self.value(p), self.value(q));
            // A difference at the level of rounding is a constant piece (`t - (t - 1)`),
            // not a line with a far-away zero.
            if (gq - gp).abs() <= 16.0 * f64::EPSILON * gp.abs().max(gq.abs()) {
                continue;
            }
            let slope = (gq - gp) / (q - p);
            if let Some(r) = self.crossing(slope, gp - slope * p)
                && r > lo
                && r < hi
            {
                out.push(r);
            }
        }
        out
    }
}

/// The kinks of a switching argument `a - b` that is piecewise affine, `None` otherwise.
fn argument_kinks(pw: &IndexVec<Id, Option<Piecewise>>, a: Id, b: Option<Id>) -> Option<Vec<f64>> {
    let pa = pw[a].as_ref()?;
    let (degree, kinks) = match b {
        None => (pa.degree, pa.kinks.clone()),
        Some(b) => {
            let pb = pw[b].as_ref()?;
            (pa.degree.max(pb.degree), merge(&pa.kinks, &pb.kinks))
        }
    };
    (degree <= 1).then_some(kinks)
}

/// The sorted, distinct times in `(0, ∞)` at which a piecewise function of `t` alone, used
/// by `roots`, switches (see the module note for which are found).
pub fn breakpoints(dag: &Dag, roots: &[Id]) -> Vec<f64> {
    let reach = reachable(dag, roots);
    let n = reach.len();
    let mut aff: IndexVec<Id, Affine> = IndexVec::from_elem(None, n);
    let mut pw: IndexVec<Id, Option<Piecewise>> = IndexVec::from_elem(None, n);
    // `t_only[id]`: the node depends on time and constants only; `t_ids` lists those nodes.
    let mut t_only: IndexVec<Id, bool> = IndexVec::from_elem(false, n);
    let mut t_ids: Vec<Id> = Vec::new();
    let mut vals = IndexVec::from_elem(f64::NAN, n);
    let mut out = Vec::new();
    for id in reach.indices() {
        if !reach[id] {
            continue;
        }
        let node = dag.node(id);
        t_only[id] = match node {
            Node::Const(_) | Node::Time => true,
            Node::State(_) | Node::Input(_) | Node::Var(_) => false,
            _ => node.children().all(|c| t_only[c]),
        };
        if !t_only[id] {
            continue;
        }
        t_ids.push(id);
        aff[id] = affine(node, &aff);
        pw[id] = piecewise(node, &pw);
        let (a, b) = match node {
            Node::Func(Func::Step | Func::Sign | Func::Abs, a) => (a, None),
            Node::Max(a, b) | Node::Min(a, b) => (a, Some(b)),
            _ => continue,
        };
        let mut switch = Switch {
            dag,
            t_ids: &t_ids,
            vals: &mut vals,
            a,
            b,
            heaviside: matches!(node, Node::Func(Func::Step, _)),
        };
        let exact = match b {
            None => aff[a],
            Some(b) => match (aff[a], aff[b]) {
                (Some((sa, ca)), Some((sb, cb))) => Some((sa - sb, ca - cb)),
                _ => None,
            },
        };
        let own = if let Some((slope, intercept)) = exact {
            switch.crossing(slope, intercept).into_iter().collect()
        } else if let Some(kinks) = argument_kinks(&pw, a, b) {
            switch.crossings(&kinks)
        } else {
            Vec::new()
        };
        if let Some(p) = pw[id].as_mut() {
            p.kinks = merge(&p.kinks, &own);
        }
        out.extend(own);
    }
    out.retain(|&r| r > 0.0);
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// `∂root/∂t` for each of `roots`, states and inputs held, with right-hand derivatives at
/// the switches of piecewise nodes (see the module note).
pub fn time_derivative(dag: &mut Dag, roots: &[Id]) -> Vec<Id> {
    let reach = reachable(dag, roots);
    let zero = dag.constant(0.0);
    let mut dt: IndexVec<Id, Id> = IndexVec::from_elem(zero, reach.len());
    for id in reach.indices() {
        if !reach[id] {
            continue;
        }
        let node = dag.node(id);
        let d = |c: Id| dt[c];
        dt[id] = match node {
            Node::Const(_) | Node::State(_) | Node::Input(_) | Node::Var(_) => zero,
            Node::Time => dag.constant(1.0),
            Node::Neg(a) => dag.neg(d(a)),
            Node::Add(a, b) => dag.add(d(a), d(b)),
            Node::Sub(a, b) => dag.sub(d(a), d(b)),
            Node::Mul(a, b) => {
                let l = dag.mul(d(a), b);
                let r = dag.mul(a, d(b));
                dag.add(l, r)
            }
            Node::Div(a, b) => {
                // (a/b)' = a'/b - a b' / b^2
                let l = dag.div(d(a), b);
                let ab = dag.mul(a, d(b));
                let bb = dag.powi(b, 2);
                let r = dag.div(ab, bb);
                dag.sub(l, r)
            }
            Node::Powi(a, e) => {
                let p = dag.powi(a, e - 1);
                let c = dag.constant(e as f64);
                let cp = dag.mul(c, p);
                dag.mul(cp, d(a))
            }
            Node::Pow(a, b) => {
                // (a^b)' = a^b (b' ln a + b a'/a)
                let ln_a = dag.func(Func::Ln, a);
                let t1 = dag.mul(d(b), ln_a);
                let ba = dag.mul(b, d(a));
                let t2 = dag.div(ba, a);
                let s = dag.add(t1, t2);
                dag.mul(id, s)
            }
            Node::Func(f, a) => {
                let da = d(a);
                if dag.as_const(da) == Some(0.0) {
                    zero
                } else {
                    match f {
                        // Piecewise constant: 0 on every piece.
                        Func::Step | Func::Sign => zero,
                        Func::Abs => {
                            let s = right_sign(dag, a, da);
                            dag.mul(s, da)
                        }
                        _ => {
                            let fd = dag.func_derivative(f, a, id);
                            dag.mul(fd, da)
                        }
                    }
                }
            }
            Node::Max(a, b) | Node::Min(a, b) => {
                let (da, db) = (d(a), d(b));
                if da == db {
                    da
                } else {
                    // `a` is the active side just after `t` when `a - b` (max) or `b - a`
                    // (min) is positive, or is zero and growing.
                    let (g, dg) = if matches!(node, Node::Max(..)) {
                        (dag.sub(a, b), dag.sub(da, db))
                    } else {
                        (dag.sub(b, a), dag.sub(db, da))
                    };
                    let h = right_heaviside(dag, g, dg);
                    let one = dag.constant(1.0);
                    let hc = dag.sub(one, h);
                    let l = dag.mul(h, da);
                    let r = dag.mul(hc, db);
                    dag.add(l, r)
                }
            }
        };
    }
    roots.iter().map(|&r| dt[r]).collect()
}

/// The sign of `g` just after `t`, given `g' = dg`: `sign(g)`, or on `g = 0` the sign of `g'`.
/// Written as `sign(2 sign(g) + sign(g'))`: `|2 sign(g)| = 2` outweighs `|sign(g')| <= 1`.
fn right_sign(dag: &mut Dag, g: Id, dg: Id) -> Id {
    if let Some(c) = dag.as_const(dg) {
        // A constant rate: the tie goes to its side, or to `sign(g)` itself when it is 0.
        if c == 0.0 {
            return dag.func(Func::Sign, g);
        }
        let h = right_heaviside(dag, g, dg);
        let two = dag.constant(2.0);
        let hh = dag.mul(two, h);
        let one = dag.constant(1.0);
        return dag.sub(hh, one);
    }
    let s = dag.func(Func::Sign, g);
    let two = dag.constant(2.0);
    let s2 = dag.mul(two, s);
    let ds = dag.func(Func::Sign, dg);
    let sum = dag.add(s2, ds);
    dag.func(Func::Sign, sum)
}

/// 1 when `g >= 0` holds just after `t` (`g > 0`, or `g = 0` and `g' >= 0`), else 0.
fn right_heaviside(dag: &mut Dag, g: Id, dg: Id) -> Id {
    match dag.as_const(dg) {
        // Rising or flat: `H(g)` with `H(0) = 1` already takes the new side at the tie.
        Some(c) if c >= 0.0 => dag.func(Func::Step, g),
        // Falling: `g >= 0` just after `t` only if `g > 0` now, `1 - H(-g)`.
        Some(_) => {
            let ng = dag.neg(g);
            let h = dag.func(Func::Step, ng);
            let one = dag.constant(1.0);
            dag.sub(one, h)
        }
        None => {
            let s = dag.func(Func::Sign, g);
            let two = dag.constant(2.0);
            let s2 = dag.mul(two, s);
            let ds = dag.func(Func::Sign, dg);
            let sum = dag.add(s2, ds);
            dag.func(Func::Step, sum)
        }
    }
}

#[cfg(test)]
mod tests;
