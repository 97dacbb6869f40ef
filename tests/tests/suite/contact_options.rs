//! Options and outputs of the contact field (issue 10, docs/CONTACT.md): the contact widths
//! against a hand computation from the per-node pressures, on both engines; pruning
//! candidates out of the body's reach (`reach:`), exact where its constraint holds and a
//! named error where it does not; the penalty law (`law: penalty`) against its analytic
//! stand-off under the flat punch.

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options};
use bgdsl_codegen::emit::{EmitOptions, derivative_ops};
use bgdsl_codegen::sema::model::Law;
use bgdsl_tests::scenes::{
    agree, dense_jacobian, near, output_index, rest, rest_state, run_from_start, twin,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

bgdsl::model!(file = "../models/contact_cylinder.bg");
bgdsl::model!(file = "../models/contact_reach.bg");

const CYLINDER: &str = include_str!("../../../models/contact_cylinder.bg");
const REACH: &str = include_str!("../../../models/contact_reach.bg");
const PUNCH: &str = include_str!("../../../models/contact_punch.bg");

/// The outputs of `s` at `x`.
fn outputs(s: &dyn System<f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; s.n_outputs()];
    s.outputs(0.0, x, &[], &mut y);
    y
}

/// The contact widths computed by hand from the scene's per-candidate pressures and the
/// candidates' current x (undeformed x + the state `K[LABEL.x]`): (extent of the nodes with
/// p > 0, pressure-moment width about the centre of pressure).
fn widths_by_hand(s: &dyn System<f64>, x: &[f64], x0: &[(String, f64)]) -> (f64, f64) {
    let y = outputs(s, x);
    let mut touching = Vec::new();
    for (label, x0) in x0 {
        let p = y[output_index(s, &format!("touch.{label}.p"))];
        // The stiffness field's state of the node's x: `K[r4.x]`, `K[n14.x]`.
        let short = label.strip_prefix("pad.").unwrap_or(label);
        let ux = (0..s.n_states())
            .find(|&i| s.state_name(i) == format!("K[{short}.x]"))
            .map_or_else(
                || {
                    let names: Vec<&str> = (0..s.n_states()).map(|i| s.state_name(i)).collect();
                    panic!("state K[{label}.x] in {names:?}")
                },
                |i| x[i],
            );
        if p > 0.0 {
            touching.push((x0 + ux, p));
        }
    }
    let (lo, hi) = touching
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &(x, _)| {
            (l.min(x), h.max(x))
        });
    let extent = if touching.len() < 2 { 0.0 } else { hi - lo };
    let total: f64 = touching.iter().map(|t| t.1).sum();
    if total == 0.0 {
        return (extent, 0.0);
    }
    let xc = touching.iter().map(|&(x, p)| p * x).sum::<f64>() / total;
    let m2 = touching
        .iter()
        .map(|&(x, p)| p * (x - xc) * (x - xc))
        .sum::<f64>();
    (extent, 2.0 * (m2 / total).sqrt())
}

/// The top-row candidates of the 6 x 2 pad and their undeformed x, `named` (`r3`, `r4`,
/// `r5` from index 2) or not.
fn top_row(named: usize) -> Vec<(String, f64)> {
    (0..7)
        .map(|i| {
            let label = match i {
                2..=4 if named == 3 || i == 3 => format!("r{}", i + 1),
                _ => format!("pad.n{}", 14 + i),
            };
            (label, 0.005 * i as f64)
        })
        .collect()
}

#[test]
fn contact_widths_match_the_pressures() {
    let gen_s = contact_cylinder::paper::Scene;
    let t = twin(CYLINDER, "paper");
    let (width, moment) = (
        output_index(&t, "touch.width"),
        output_index(&t, "touch.moment_width"),
    );
    let energy = output_index(&t, "touch.energy");
    let top = top_row(3);
    // No contact: the roller 1 mm above its start, every gap beyond dhat: every width and
    // the contact's energy are 0, not NaN.
    let mut x = vec![0.0; t.n_states()];
    t.initial_state(&mut x);
    let roller_y = (0..t.n_states())
        .find(|&i| t.state_name(i) == "touch[roller.y]")
        .expect("the roller's displacement state");
    x[roller_y] = 1e-3;
    for s in [&gen_s as &dyn System<f64>, &t] {
        let y = outputs(s, &x);
        assert_eq!(
            (y[width], y[moment], y[energy]),
            (0.0, 0.0, 0.0),
            "no contact"
        );
    }
    // At rest under 0.01 N three nodes touch (r3, r4, r5); about it, random states.
    let base = rest(&t, output_index(&t, "touch.min_gap"));
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut seen = Vec::new();
    for k in 0..8 {
        let x = if k == 0 {
            base.clone()
        } else {
            near(&t, &base, 2e-6, 1e-6, &mut rng)
        };
        let (extent, m) = widths_by_hand(&t, &x, &top);
        for s in [&gen_s as &dyn System<f64>, &t] {
            let y = outputs(s, &x);
            assert!(
                (y[width] - extent).abs() <= 1e-12 * extent.max(1e-3),
                "width {:e} vs {extent:e}",
                y[width]
            );
            assert!(
                (y[moment] - m).abs() <= 1e-12 * m.max(1e-3),
                "moment width {:e} vs {m:e}",
                y[moment]
            );
        }
        seen.push((extent, m));
        if k > 0 {
            // (At rest the derivative is a residual near 0: compared off it.)
            agree(&gen_s, &t, 0.0, &x, 0.0);
        }
    }
    let (extent, m) = seen[0];
    eprintln!("cylinder at rest under 0.01 N: width {extent:.6e} m, moment width {m:.6e} m");
    // r3 to r5 are 10 mm apart undeformed; the moment width of the three loaded nodes is
    // positive and at most the extent (the spread of a distribution is at most half its
    // range).
    assert!(extent > 9e-3 && extent < 1.1e-2, "{extent:e}");
    assert!(m > 0.0 && m < extent, "{m:e}");
}

/// The pruned candidates of contact `touch` in the first scene of `text`: their labels.
fn pruned(text: &str) -> (Vec<String>, usize) {
    let c = bgdsl_codegen::compile_text(text).unwrap_or_else(|e| panic!("{e:?}"));
    let laws = &c.model.scenes[0].laws;
    let law = laws
        .iter()
        .find_map(|l| match l {
            Law::Contact(c) => Some(c),
            _ => None,
        })
        .expect("a contact law");
    let labels = law
        .nodes
        .iter()
        .filter(|n| n.pruned)
        .map(|n| n.label.clone())
        .collect();
    (labels, law.nodes.len())
}

/// `reach: 1e-3` on the 5 mm cylinder with its x fixed prunes the four candidates farther
/// than R + dhat + 1 mm from its line (r1, r2, r6, r7 = pad.n14, n15, n19, n20). The pruned
/// scene equals the unpruned one (derivative, dense Jacobian, energy, outputs, to 1e-12)
/// at random states about its rest where every constraint holds; generated
/// and twin agree on it; its derivative is shorter.
#[test]
fn pruned_candidates_change_nothing_where_the_margin_holds() {
    let unpruned_text = REACH.replace(", reach: 1e-3", "");
    assert_ne!(unpruned_text, REACH);
    let (labels, n) = pruned(REACH);
    assert_eq!(n, 7);
    assert_eq!(labels, ["pad.n14", "pad.n15", "pad.n19", "pad.n20"]);
    assert!(pruned(&unpruned_text).0.is_empty());
    let p = twin(REACH, "paper");
    let u = twin(&unpruned_text, "paper");
    assert_eq!(p.n_states(), u.n_states());
    let names: Vec<String> = (0..p.n_constraints())
        .map(|k| p.constraint_name(k).to_string())
        .collect();
    for l in &labels {
        assert!(names.contains(&format!("touch.{l}.reach")), "{names:?}");
        assert!(!names.contains(&format!("touch.{l}.gap")), "{names:?}");
    }
    assert!(names.contains(&"touch.r4.gap".to_string()), "{names:?}");
    let gap = output_index(&p, "touch.min_gap");
    let base = rest(&p, gap);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..8 {
        let x = near(&p, &base, 2e-6, 1e-6, &mut rng);
        let c = p.violated_constraint(0.0, &x, &[]);
        assert_eq!(
            c,
            None,
            "the margin holds: {:?} {:?}",
            c.map(|k| p.constraint_name(k)),
            p.constraint_values(0.0, &x, &[])
        );
        let (mut fp, mut fu) = (vec![0.0; p.n_states()], vec![0.0; u.n_states()]);
        p.derivative(0.0, &x, &[], &mut fp);
        u.derivative(0.0, &x, &[], &mut fu);
        assert!(bgdsl_tests::rel_err(&fp, &fu) <= 1e-12, "derivative");
        let (jp, ju) = (dense_jacobian(&p, 0.0, &x), dense_jacobian(&u, 0.0, &x));
        assert!((&jp - &ju).amax() <= 1e-12 * ju.amax(), "Jacobian");
        let (ep, eu) = (p.energy(0.0, &x, &[]), u.energy(0.0, &x, &[]));
        assert!(
            (ep - eu).abs() <= 1e-12 * eu.abs(),
            "energy {ep:e} vs {eu:e}"
        );
        let (yp, yu) = (outputs(&p, &x), outputs(&u, &x));
        assert!(bgdsl_tests::rel_err(&yp, &yu) <= 1e-12, "outputs");
        agree(&contact_reach::paper::Scene, &p, 0.0, &x, 0.0);
    }
    let y = outputs(&p, &base);
    eprintln!(
        "pruned cylinder at rest: r4.uy {:.6e} m, width {:.4e} m, moment width {:.4e} m",
        y[output_index(&p, "r4.uy")],
        y[output_index(&p, "touch.width")],
        y[output_index(&p, "touch.moment_width")]
    );
    // Less code: the compiled scenes' derivative operations and Jacobian nonzeros.
    let count = |text: &str| {
        let c = bgdsl_codegen::compile_text(text).unwrap_or_else(|e| panic!("{e:?}"));
        let s = &c.scenes[0];
        let ops = derivative_ops(s, &EmitOptions::default());
        (
            ops.add + ops.sub + ops.mul + ops.div + ops.neg + ops.calls,
            s.jacobian.len(),
        )
    };
    let ((op_p, nnz_p), (op_u, nnz_u)) = (count(REACH), count(&unpruned_text));
    eprintln!(
        "derivative operations: pruned {op_p}, unpruned {op_u}; Jacobian nonzeros: pruned {nnz_p}, unpruned {nnz_u}"
    );
    assert!(op_p < op_u && nnz_p < nnz_u);
}

/// A margin the pruned nodes outgrow: with `reach: 1e-5` the press moves them farther, and
/// the run stops with the named constraint (rodas4 on the twin), never with a wrong answer.
#[test]
fn a_pruned_node_past_its_margin_stops_the_run() {
    let text = REACH.replace("reach: 1e-3", "reach: 1e-5");
    assert_eq!(pruned(&text).0.len(), 4);
    let s = twin(&text, "paper");
    let opts = Options {
        rtol: 1e-8,
        atol: 1e-12,
        max_steps: 100_000,
        ..Options::DEFAULT
    };
    let grid = Grid::new(0.0, 0.1, 100);
    let r = run_from_start(&s, Method::Rodas4, &grid, &opts, |_, _| {});
    match r {
        Err(Error::Inadmissible { t, constraint }) => {
            let name = s.constraint_name(constraint);
            eprintln!("reach 1e-5: {name} at t = {t:.4e} s");
            assert!(
                name.starts_with("touch.pad.n") && name.ends_with(".reach"),
                "{name}"
            );
        }
        other => panic!("expected the named reach constraint, got {other:?}"),
    }
}

/// The penalty law under the flat punch over the whole pad: at rest the pressure is uniform,
/// p = F / (W t) = 100 Pa, and the penalty's force `kappa (dhat - d)` per unit area puts every
/// candidate at the stand-off d = dhat - p / kappa; with kappa = 1e6 that is 1e-4 m, with
/// kappa = 1e5 it is -8e-4 m: the penalty lets the pad into the punch. F = E W t u / h holds
/// as with the barrier, and no gap is a constraint.
#[test]
fn penalty_stand_off_under_the_flat_punch() {
    let (e, w, t, h, dhat, force) = (1000.0, 0.03, 0.005, 0.01, 2e-4, 0.015);
    for kappa in [1e6, 1e5] {
        let text = PUNCH.replace(
            "{ dhat: 2e-4, kappa: 1e5 }",
            &format!("{{ dhat: 2e-4, kappa: {kappa:e}, law: penalty }}"),
        );
        let text = text.replace("output touch.fy", "output touch.gap, pad.u, touch.fy");
        assert_ne!(text, PUNCH);
        let s = twin(&text, "press");
        assert_eq!(s.n_constraints(), 0, "the penalty has no gap constraint");
        let x = rest_state(&s);
        let y = outputs(&s, &x);
        let stand_off = dhat - force / (w * t) / kappa;
        let top = top_row(1);
        let mut u_sum = 0.0;
        for (label, _) in &top {
            let gap = y[output_index(&s, &format!("touch.{label}.gap"))];
            assert!(
                (gap - stand_off).abs() <= 1e-12 * dhat,
                "{label}: gap {gap:e} vs {stand_off:e}"
            );
            u_sum -= y[output_index(&s, &format!("{label}.uy"))];
        }
        let u = u_sum / top.len() as f64;
        let fy = y[output_index(&s, "touch.fy")];
        eprintln!(
            "penalty kappa {kappa:e}: stand-off {:.12e} m (dhat - p / kappa = {stand_off:.12e}), u = {u:.12e} m, F = {fy:.12e} N",
            y[output_index(&s, "touch.min_gap")]
        );
        assert!((fy - force).abs() <= 1e-12, "the contact carries the push");
        let rel = (fy - e * w * t * u / h).abs() / fy;
        assert!(rel <= 1e-9, "F = E W t u / h: {rel:e}");
    }
}
