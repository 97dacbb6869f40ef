//! Soft contact (issue 10, docs/CONTACT.md): a rigid body against the pad through the barrier
//! contact C-field, checked against independent references.
//!
//! - The flat punch over the whole top of the pad, at rest (a Newton solve of f(x) = 0 on the
//!   scene's own Jacobian), is uniform uniaxial compression, exact for CST: F = E W t u / h,
//!   with every top node at the same u, on the 6 x 2, 12 x 4 and 24 x 8 meshes; the damped
//!   dynamics come to the same rest state.
//! - Generated code (the `bgdsl::model!` macro) and the twin agree to 1e-12 at random states
//!   with contact active: derivative, Jacobian, energy, outputs; the Jacobian equals central
//!   differences of the derivative.
//! - A frictionless, undamped press: stored + kinetic energy equals the work of the drive.
//! - A driven cylinder never penetrates; every gap is a named constraint of the scene.

use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options, Workspace, integrate};
use bgdsl_tests::rel_err as rel_diff;
use bgdsl_tests::scenes::{agree, near, output_index, rest, twin};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

bgdsl::model!(file = "../models/contact_punch.bg");
bgdsl::model!(file = "../models/contact_roller.bg");

const PUNCH: &str = include_str!("../../../models/contact_punch.bg");
const ROLLER: &str = include_str!("../../../models/contact_roller.bg");

/// The punch at rest on a pad of `nx x ny` cells: (contact force, the top nodes' common
/// vertical displacement u, the spread of their displacements, the smallest gap).
fn punch_at_rest(nx: usize, ny: usize) -> (f64, f64, f64, f64) {
    let text = PUNCH
        .replace("cells: 6 x 2", &format!("cells: {nx} x {ny}"))
        .replace("output touch.fy", "output pad.u, touch.fy");
    let s = twin(&text, "press");
    // The contact shares the stiffness field's displacement states: the state is the pad's
    // free displacements and momenta and the punch's y displacement and momentum, no copy.
    let free = 2 * (nx + 1) * (ny + 1) - (nx + 1) - 1;
    assert_eq!(
        s.n_states(),
        2 * free + 2,
        "no duplicated displacement states"
    );
    let fy = output_index(&s, "touch.fy");
    let gap = output_index(&s, "touch.min_gap");
    let x = rest(&s, gap);
    let mut y = vec![0.0; s.n_outputs()];
    s.outputs(0.0, &x, &[], &mut y);
    let top: Vec<f64> = (0..=nx)
        .map(|i| {
            let node = ny * (nx + 1) + i;
            let label = if i == 3 {
                "r4.uy".to_string()
            } else {
                format!("pad.n{node}.uy")
            };
            -y[output_index(&s, &label)]
        })
        .collect();
    let u = top.iter().sum::<f64>() / top.len() as f64;
    let spread = top.iter().fold(0.0f64, |m, v| m.max((v - u).abs()));
    (y[fy], u, spread, y[gap])
}

#[test]
fn flat_punch_is_exact_for_cst() {
    let (e, w, t, h, dhat) = (1000.0, 0.03, 0.005, 0.01, 2e-4);
    for (nx, ny) in [(6, 2), (12, 4), (24, 8)] {
        let (force, u, spread, gap) = punch_at_rest(nx, ny);
        let expected = e * w * t * u / h;
        let rel = (force - expected).abs() / expected;
        eprintln!(
            "flat punch {nx}x{ny}: F = {force:.12e} N, u = {u:.12e} m, E W t u / h = {expected:.12e} N, rel {rel:.2e}, top-node spread {spread:.2e} m, stand-off {gap:.6e} m (dhat {dhat:e})"
        );
        assert!(
            (force - 0.015).abs() <= 1e-12,
            "the contact carries the push"
        );
        assert!(rel <= 1e-6, "F = E W t u / h within 1e-6: {rel:e}");
        assert!(
            spread <= 1e-9 * u,
            "the top nodes move together: {spread:e}"
        );
        assert!(
            gap > 0.0 && gap <= dhat,
            "stand-off {gap:e} within (0, dhat]"
        );
        assert!(
            (u - 1e-3).abs() <= 1e-6 * 1e-3,
            "u = F h / (E W t) = 1 mm: {u:e}"
        );
    }
}

#[test]
fn generated_and_twin_agree_with_contact_active() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    // The punch about its rest state: every gap inside the barrier's reach.
    let t = twin(PUNCH, "press");
    let gap = output_index(&t, "touch.min_gap");
    let base = rest(&t, gap);
    let mut worst = 0.0f64;
    for _ in 0..8 {
        let x = near(&t, &base, 1e-5, 1e-6, &mut rng);
        let mut y = vec![0.0; t.n_outputs()];
        t.outputs(0.0, &x, &[], &mut y);
        assert!(
            y[gap] > 0.0 && y[gap] < 2e-4,
            "contact active: gap {:e}",
            y[gap]
        );
        let err = agree(&contact_punch::press::Scene, &t, 0.0, &x, 0.0);
        assert!(err <= 1e-6, "Jacobian vs central differences {err:e}");
        worst = worst.max(err);
    }
    // The roller 0.3 mm past the undeformed surface, the pad 0.35 mm down: some nodes in reach, some not.
    let t = twin(ROLLER, "press");
    let gap = output_index(&t, "touch.min_gap");
    let n = t.n_states();
    let mut x0 = vec![0.0; n];
    t.initial_state(&mut x0);
    let roller_y = (0..n)
        .find(|&i| t.state_name(i) == "touch[roller.y]")
        .expect("the roller's own displacement state");
    for _ in 0..8 {
        let mut x = near(&t, &x0, 1e-5, 1e-6, &mut rng);
        x[roller_y] = -4e-4;
        // Every pad node moved down 0.35 mm: r4 5e-5 under the roller, its neighbours far.
        for i in 0..n {
            let name = t.state_name(i).to_string();
            if name.starts_with("K[") && name.ends_with(".y]") {
                x[i] -= 3.5e-4;
            }
        }
        let mut y = vec![0.0; t.n_outputs()];
        t.outputs(0.6, &x, &[], &mut y);
        assert!(
            y[gap] > 0.0 && y[gap] < 2e-4,
            "contact active: gap {:e}",
            y[gap]
        );
        let err = agree(&contact_roller::press::Scene, &t, 0.6, &x, 0.0);
        assert!(err <= 1e-6, "Jacobian vs central differences {err:e}");
        worst = worst.max(err);
    }
    eprintln!("contact Jacobian vs central differences: worst {worst:.2e}");
}

/// A force-driven punch on the undamped pad: stored + kinetic energy H equals the work of
/// the constant push, F u_y (u_y the punch's displacement), at every sample.
#[test]
fn undamped_press_conserves_energy() {
    let s = twin(PUNCH, "undamped");
    let n = s.n_states();
    let uy = (0..n)
        .find(|&i| s.state_name(i) == "touch[punch.y]")
        .expect("the punch's displacement state");
    let gap = output_index(&s, "touch.min_gap");
    let method = Method::Radau5;
    let grid = Grid::new(0.0, 0.005, 100);
    let opts = Options {
        rtol: 1e-11,
        atol: 1e-15,
        max_steps: 1_000_000,
        ..Options::DEFAULT
    };
    let mut x = vec![0.0; n];
    s.initial_state(&mut x);
    let h0 = s.energy(0.0, &x, &[]);
    let (mut real, mut index) = (
        vec![0.0; method.workspace_len(n, s.jacobian_nnz(), 0)],
        vec![0; method.index_workspace_len(n)],
    );
    let mut worst = 0.0f64;
    let mut peak_work = 0.0f64;
    let mut min_gap = f64::INFINITY;
    integrate(
        &s,
        method,
        &grid,
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut real, &mut index),
        |t, x| {
            let work = -0.015 * x[uy];
            let h = s.energy(t, x, &[]);
            worst = worst.max((h - h0 - work).abs());
            peak_work = peak_work.max(work.abs());
            let mut y = vec![0.0; s.n_outputs()];
            s.outputs(t, x, &[], &mut y);
            min_gap = min_gap.min(y[gap]);
        },
    )
    .expect("the undamped press integrates");
    eprintln!(
        "undamped press: max |H - H0 - W| = {worst:.3e} J, peak work {peak_work:.3e} J, smallest gap {min_gap:.3e} m"
    );
    assert!(peak_work > 1e-6, "the push does work: {peak_work:e}");
    assert!(min_gap > 0.0, "no penetration at any sample");
    assert!(
        worst <= 1e-6 * peak_work,
        "energy balance {worst:e} vs work {peak_work:e}"
    );
}

/// The cylinder driven 1 mm into the damped pad at 1 mm/s and held (the generated scene,
/// rodas4): the gap stays positive at every sample, the contact pushes the roller up, and
/// the pad under it, pressed hardest at r4, carries it.
#[test]
fn driven_cylinder_never_penetrates() {
    let s = contact_roller::press::Scene;
    let n = s.n_states();
    let method = Method::Rodas4;
    let grid = Grid::new(0.0, 0.02, 100);
    let opts = Options {
        rtol: 1e-8,
        atol: 1e-12,
        max_steps: 1_000_000,
        ..Options::DEFAULT
    };
    let mut x = vec![0.0; n];
    s.initial_state(&mut x);
    let (mut real, mut index) = (
        vec![0.0; method.workspace_len(n, s.jacobian_nnz(), 0)],
        vec![0; method.index_workspace_len(n)],
    );
    let (gap, fy) = (
        output_index(&s, "touch.min_gap"),
        output_index(&s, "touch.fy"),
    );
    let (p3, p4) = (
        output_index(&s, "touch.r3.p"),
        output_index(&s, "touch.r4.p"),
    );
    let mut min_gap = f64::INFINITY;
    let mut last = Vec::new();
    integrate(
        &s,
        method,
        &grid,
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut real, &mut index),
        |t, x| {
            let mut y = vec![0.0; s.n_outputs()];
            s.outputs(t, x, &[], &mut y);
            min_gap = min_gap.min(y[gap]);
            last = y;
        },
    )
    .expect("the driven press integrates");
    let r4 = output_index(&s, "r4.uy");
    eprintln!(
        "driven cylinder at t = 2 s: fy = {:.6e} N, r4.uy = {:.6e} m, min gap {:.3e} m (smallest sampled {min_gap:.3e}), p(r3) = {:.3e} Pa, p(r4) = {:.3e} Pa",
        last[fy], last[r4], last[gap], last[p3], last[p4]
    );
    assert!(min_gap > 0.0, "no penetration at any sample: {min_gap:e}");
    assert!(last[fy] > 0.0, "the pad pushes the roller up");
    assert!(
        last[p4] > last[p3],
        "pressed hardest under the roller's lowest point"
    );
    // The roller went 1 mm down from 0.1 mm above r4, so r4 sits at uy = -0.9 mm - gap, up
    // to the circle's curvature over r4's sideways motion (dx^2 / 2R, a few micrometres).
    let closure = last[r4] + 9e-4 + last[gap];
    assert!(
        closure.abs() <= 1e-5,
        "r4 sits its gap under the roller: {closure:e}"
    );
}

/// The damped dynamics come to the static solve's rest state: the force-driven punch run to
/// t = 5000 s by rodas4 on the generated scene. The slowest mode, the pad on its rollers,
/// decays like e^{-t / 100 s} (at t = 400 s the state is still 2e-2 away), so 5000 s leaves
/// e^{-50}.
#[test]
fn damped_press_comes_to_the_static_rest() {
    let s = contact_punch::press::Scene;
    let n = s.n_states();
    let gap = output_index(&s, "touch.min_gap");
    let at_rest = rest(&s, gap);
    let method = Method::Rodas4;
    let grid = Grid::new(0.0, 50.0, 100);
    let opts = Options {
        rtol: 1e-10,
        atol: 1e-14,
        max_steps: 1_000_000,
        ..Options::DEFAULT
    };
    let mut x = vec![0.0; n];
    s.initial_state(&mut x);
    let (mut real, mut index) = (
        vec![0.0; method.workspace_len(n, s.jacobian_nnz(), 0)],
        vec![0; method.index_workspace_len(n)],
    );
    let mut min_gap = f64::INFINITY;
    integrate(
        &s,
        method,
        &grid,
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut real, &mut index),
        |t, x| {
            let mut y = vec![0.0; s.n_outputs()];
            s.outputs(t, x, &[], &mut y);
            min_gap = min_gap.min(y[gap]);
        },
    )
    .expect("the damped press integrates");
    let (mut yd, mut ys) = (vec![0.0; s.n_outputs()], vec![0.0; s.n_outputs()]);
    s.outputs(5000.0, &x, &[], &mut yd);
    s.outputs(0.0, &at_rest, &[], &mut ys);
    let r4 = output_index(&s, "r4.uy");
    let displacement: Vec<usize> = (0..n)
        .filter(|&i| s.state_kind(i) == bgdsl::StateKind::Displacement)
        .collect();
    let dyn_u: Vec<f64> = displacement.iter().map(|&i| x[i]).collect();
    let static_u: Vec<f64> = displacement.iter().map(|&i| at_rest[i]).collect();
    let err = rel_diff(&dyn_u, &static_u);
    eprintln!(
        "damped press at t = 5000 s vs static: displacements {err:.2e} relative, r4.uy {:.9e} vs {:.9e} m, smallest sampled gap {min_gap:.3e} m",
        yd[r4], ys[r4]
    );
    assert!(min_gap > 0.0, "no penetration at any sample");
    assert!(err <= 1e-6, "dynamics at rest = static solve: {err:e}");
}

/// Every candidate's gap is an admissibility constraint of the scene, `touch.NODE.gap`, equal
/// to the node's gap output: the candidates of the flat punch are the seven top nodes (r4
/// by its name), those of the cylinder every top node.
#[test]
fn every_candidate_gap_is_a_constraint() {
    for (text, scene, label) in [(PUNCH, "press", "pad.n16"), (ROLLER, "press", "pad.n19")] {
        let s = twin(text, scene);
        let eq = s.equations();
        let names: Vec<&str> = eq.constraints.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names.len(), 7, "{names:?}");
        assert!(names.contains(&"touch.r4.gap"), "{names:?}");
        assert!(
            names.contains(&format!("touch.{label}.gap").as_str()),
            "{names:?}"
        );
        // At the initial state every gap is the body's stand-off from the undeformed pad.
        let mut x = vec![0.0; s.n_states()];
        s.initial_state(&mut x);
        let roots: Vec<_> = eq.constraints.iter().map(|c| c.value).collect();
        // (The DAG keeps the leaves of states folded away; they are not reached from roots.)
        let values = eq.dag.eval(&roots, |n| match n {
            bgdsl_codegen::ir::dag::Node::State(i) => x.get(*i as usize).copied().unwrap_or(0.0),
            _ => 0.0,
        });
        let r4 = names.iter().position(|n| *n == "touch.r4.gap").unwrap();
        assert!(
            (values[r4] - 1e-4).abs() <= 1e-15,
            "r4 starts 0.1 mm clear: {}",
            values[r4]
        );
        assert!(values.iter().all(|&g| g > 0.0), "{values:?}");
    }
}

/// The paper's own load through contact: the cylinder pushed down by case1's 0.01 N comes to
/// rest carrying exactly that force; r4's deflection beside case1's point load K^-1 F
/// (CONVENTIONS §1: ux = -3.25201e-4 m, uy = -2.19573e-3 m), and how many nodes touch (gap
/// within the barrier's reach).
#[test]
fn cylinder_under_case1_force() {
    let text = include_str!("../../../models/contact_cylinder.bg");
    let s = twin(text, "paper");
    let gap = output_index(&s, "touch.min_gap");
    let x = rest(&s, gap);
    let mut y = vec![0.0; s.n_outputs()];
    s.outputs(0.0, &x, &[], &mut y);
    let get = |name: &str| y[output_index(&s, name)];
    let touching: Vec<String> = (0..s.n_outputs())
        .filter(|&i| s.output_name(i).ends_with(".gap") && y[i] < 2e-4)
        .map(|i| format!("{} ({:.3e} m)", s.output_name(i), y[i]))
        .collect();
    eprintln!(
        "cylinder under 0.01 N: r4 = ({:.6e}, {:.6e}) m (case1's point load: -3.25201e-4, -2.19573e-3), r3.uy = {:.6e} m, r4 pressure {:.4e} Pa, nodes within reach: {}",
        get("r4.ux"),
        get("r4.uy"),
        get("r3.uy"),
        get("touch.r4.p"),
        touching.join(", ")
    );
    assert!(
        (get("touch.fy") - 0.01).abs() <= 1e-12,
        "the contact carries the push"
    );
    assert!(get("touch.min_gap") > 0.0 && get("touch.min_gap") < 2e-4);
    // The roller spreads the load over r4 and the nodes it reaches: r4 moves down, and (as
    // measured here: 1.91 mm) less than under the whole load as a point force at r4.
    assert!(get("r4.uy") < 0.0 && get("r4.uy") >= -2.19573e-3 * (1.0 + 1e-9));
}
