//! Friction on the contact (issue 10, docs/CONTACT.md): the regularized Coulomb R-field on
//! the slip velocity of each candidate of a contact field, on `models/contact_slide.bg` (a
//! cylinder pressed, then slid sideways) and `models/contact_rolling.bg` (a prescribed
//! normal force, a driven angular velocity, x free), checked against independent references:
//!
//! - the friction dissipates (`sum F s >= 0`) at every sample, and is part of the scene's
//!   `dissipation`;
//! - once sliding (|s| >> eps_v), the tangential force is `mu N` to the regularization's
//!   accuracy `mu N eps_v^2 / (2 s^2)`, with N the contact's pressure times the tributary area;
//! - the work of the drives equals stored + kinetic + dissipated energy (the power outputs
//!   integrated by Simpson's rule);
//! - generated code and the twin agree to 1e-12 at random states with friction active, and the
//!   Jacobian equals central differences to 1e-6;
//! - the smallest gap stays > 0 at every sample; the stiff methods run the scenes, verlet and
//!   exact refuse them.

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use bgdsl_tests::rel_err as rel_diff;
use bgdsl_tests::scenes::{agree, dense_jacobian, max_abs, near, output_index, twin};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

bgdsl::model!(file = "../models/contact_slide.bg");
bgdsl::model!(file = "../models/contact_rolling.bg");

const SLIDE: &str = include_str!("../../../models/contact_slide.bg");
const ROLLING: &str = include_str!("../../../models/contact_rolling.bg");

const MU: f64 = 0.5;
const EPS_V: f64 = 1e-5;

/// Every sample of a run: (t, outputs, state).
type Samples = Vec<(f64, Vec<f64>, Vec<f64>)>;

fn run(s: &dyn System<f64>, method: Method, grid: &Grid, rtol: f64) -> Result<Samples, Error> {
    run_with(s, method, grid, rtol, None)
}

/// As [`run`], with a fixed step `h` for the fixed-step methods.
fn run_with(
    s: &dyn System<f64>,
    method: Method,
    grid: &Grid,
    rtol: f64,
    h: Option<f64>,
) -> Result<Samples, Error> {
    let n = s.n_states();
    let opts = Options {
        rtol,
        atol: 1e-14,
        h,
        max_steps: 2_000_000,
        ..Options::DEFAULT
    };
    let mut x = vec![0.0; n];
    s.initial_state(&mut x);
    let (mut real, mut index) = (
        vec![0.0; method.workspace_len(n, s.jacobian_nnz(), 0)],
        vec![0; method.index_workspace_len(n)],
    );
    let mut out = Vec::new();
    integrate(
        s,
        method,
        grid,
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut real, &mut index),
        |t, x| {
            let mut y = vec![0.0; s.n_outputs()];
            s.outputs(t, x, &[], &mut y);
            out.push((t, y, x.to_vec()));
        },
    )?;
    Ok(out)
}

/// The tributary area of r3, r4, r5 on the 6 x 2 pad: 5 mm of edge times 5 mm thickness.
const AREA: f64 = 0.005 * 0.005;

/// At every sample: the friction's power `sum -ft s` is >= 0 and equals its `power` output,
/// each node's force opposes its slip, the scene's dissipation is at least the friction's,
/// and the smallest gap is > 0. Returns the largest friction power.
fn check_dissipation(s: &dyn System<f64>, samples: &Samples) -> f64 {
    let nodes = ["r3", "r4", "r5"];
    let idx = |q: &str| output_index(s, q);
    let (power, diss, gap) = (idx("slip.power"), idx("dissipation"), idx("touch.min_gap"));
    // Every candidate's gap is an admissibility constraint of the scene, none violated.
    assert_eq!(s.n_constraints(), 7, "one gap constraint per top node");
    assert!((0..7).any(|k| s.constraint_name(k) == "touch.r4.gap"));
    let mut peak = 0.0f64;
    for (t, y, x) in samples {
        assert_eq!(s.violated_constraint(*t, x, &[]), None, "t = {t}");
        let mut sum = 0.0;
        for n in nodes {
            let (sl, ft) = (
                y[idx(&format!("slip.{n}.s"))],
                y[idx(&format!("slip.{n}.ft"))],
            );
            assert!(ft * sl <= 0.0, "t = {t}: {n}'s friction opposes its slip");
            sum -= ft * sl;
        }
        assert!(y[power] >= 0.0, "t = {t}: friction power {:e}", y[power]);
        assert!(
            (y[power] - sum).abs() <= 1e-12 * sum.abs().max(1e-300),
            "t = {t}: power {:e} vs sum {sum:e}",
            y[power]
        );
        assert!(
            y[diss] >= y[power] * (1.0 - 1e-12),
            "t = {t}: dissipation {:e} includes friction {:e}",
            y[diss],
            y[power]
        );
        assert!(y[gap] > 0.0, "t = {t}: smallest gap {:e}", y[gap]);
        peak = peak.max(y[power]);
    }
    peak
}

/// Energy balance: `H(t) - H(0) = int (power - dissipation) dt` at every even sample, by
/// Simpson's rule on pairs of sample intervals. The drives' ramps switch (breakpoints) at
/// multiples of 0.1 s, which are ends of pairs, and the powers jump there (the roller's
/// inertial force follows the drive's acceleration); so each pair takes the right-hand
/// value at its start and the left-hand one at its end (the outputs at `t +- 1e-9 dt`, on
/// the sampled state, which is continuous). Returns (worst mismatch, peak work of the drives).
fn energy_balance(s: &dyn System<f64>, samples: &Samples, dt: f64) -> (f64, f64) {
    let (e, p, d) = (
        output_index(s, "energy"),
        output_index(s, "power"),
        output_index(s, "dissipation"),
    );
    let net = |k: usize, side: f64| {
        let (t, _, x) = &samples[k];
        let mut y = vec![0.0; s.n_outputs()];
        s.outputs(t + side * 1e-9 * dt, x, &[], &mut y);
        (y[p], y[d])
    };
    let h0 = samples[0].1[e];
    let (mut work, mut lost) = (0.0, 0.0);
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for k in (2..samples.len()).step_by(2) {
        let (w0, l0) = net(k - 2, 1.0);
        let (w1, l1) = net(k - 1, 0.0);
        let (w2, l2) = net(k, -1.0);
        work += dt / 3.0 * (w0 + 4.0 * w1 + w2);
        lost += dt / 3.0 * (l0 + 4.0 * l1 + l2);
        let h = samples[k].1[e];
        worst = worst.max((h - h0 - work + lost).abs());
        peak = peak.max(work.abs());
    }
    (worst, peak)
}

#[test]
fn sliding_friction_dissipates_and_is_mu_times_the_normal_force() {
    let s = contact_slide::slide::Scene;
    let grid = Grid::new(0.0, 0.005, 800);
    let samples = run(&s, Method::Rodas4, &grid, 1e-9).expect("the slide integrates");
    let peak = check_dissipation(&s, &samples);
    assert!(peak > 1e-6, "the slide dissipates: {peak:e}");
    let idx = |q: &str| output_index(&s, q);
    // Steady sliding, x driven at 1 mm/s: t in [1.7, 3.4].
    let (mut checked, mut worst_rel, mut smallest_ratio) = (0, 0.0f64, f64::INFINITY);
    let max_n = samples
        .iter()
        .flat_map(|(_, y, _)| ["r3", "r4", "r5"].map(|n| y[idx(&format!("slip.{n}.n"))]))
        .fold(0.0f64, f64::max);
    for (t, y, _) in samples.iter().filter(|(t, _, _)| (1.7..=3.4).contains(t)) {
        for n in ["r3", "r4", "r5"] {
            let normal = y[idx(&format!("slip.{n}.n"))];
            // The normal force is the contact's pressure times the tributary area.
            let p = y[idx(&format!("touch.{n}.p"))];
            assert!(
                (normal - p * AREA).abs() <= 1e-12 * normal.abs().max(1e-300),
                "t = {t}: {n}'s normal force {normal:e} vs p A {:e}",
                p * AREA
            );
            if normal < 1e-3 * max_n {
                continue;
            }
            let (sl, ft) = (
                y[idx(&format!("slip.{n}.s"))],
                y[idx(&format!("slip.{n}.ft"))],
            );
            let ratio = sl.abs() / EPS_V;
            assert!(ratio > 30.0, "t = {t}: {n} slides, |s| / eps_v = {ratio}");
            smallest_ratio = smallest_ratio.min(ratio);
            let coulomb = -sl.signum() * MU * normal;
            let bound = MU * normal * EPS_V * EPS_V / (2.0 * sl * sl);
            let err = (ft - coulomb).abs();
            assert!(
                err <= bound * (1.0 + 1e-6) + 1e-15 * normal,
                "t = {t}: {n}'s tangential force {ft:e} vs -sign(s) mu N = {coulomb:e} (bound {bound:e})"
            );
            worst_rel = worst_rel.max(err / (MU * normal));
            checked += 1;
        }
    }
    assert!(checked > 100, "enough sliding samples: {checked}");
    eprintln!(
        "sliding: {checked} node samples, |ft - mu N| / (mu N) worst {worst_rel:.2e}, |s| / eps_v >= {smallest_ratio:.1}, peak friction power {peak:.3e} W"
    );
}

#[test]
fn sliding_energy_balance() {
    let s = contact_slide::slide::Scene;
    let dt = 0.001;
    let grid = Grid::new(0.0, dt, 4000);
    let samples = run(&s, Method::Rodas4, &grid, 1e-11).expect("the slide integrates");
    check_dissipation(&s, &samples);
    let (worst, peak) = energy_balance(&s, &samples, dt);
    eprintln!(
        "slide energy balance: worst |H - H0 - W + D| = {worst:.3e} J, peak work {peak:.3e} J"
    );
    assert!(peak > 1e-6, "the drives do work: {peak:e}");
    assert!(
        worst <= 1e-6 * peak,
        "energy balance {worst:e} vs work {peak:e}"
    );
}

#[test]
fn rolling_cylinder_rolls_and_balances_energy() {
    let s = contact_rolling::roll::Scene;
    let dt = 1e-4;
    let grid = Grid::new(0.0, dt, 40000);
    let samples = run(&s, Method::Rodas4, &grid, 1e-11).expect("the roll integrates");
    check_dissipation(&s, &samples);
    let (worst, peak) = energy_balance(&s, &samples, dt);
    let idx = |q: &str| output_index(&s, q);
    let (vx, om, fy) = (idx("roller.vx"), idx("roller.omega"), idx("touch.fy"));
    // Spinning at -0.1 rad/s for t in [1.1, 3.0]: friction carries the roller along at
    // about -omega R = 1 mm/s, less the creep of the soft pad.
    let mut creep = Vec::new();
    for (t, y, _) in samples.iter().filter(|(t, _, _)| (1.5..=3.0).contains(t)) {
        assert!(
            (y[om] + 0.1).abs() < 1e-12,
            "t = {t}: driven omega {}",
            y[om]
        );
        let rolling = -y[om] * 0.01;
        creep.push(1.0 - y[vx] / rolling);
        // The normal force is held at 0.01 N by the load, to the roller's small vertical
        // accelerations.
        assert!(
            (y[fy] - 0.01).abs() < 1e-3,
            "t = {t}: normal force {:e}",
            y[fy]
        );
    }
    let worst_creep = max_abs(&creep);
    eprintln!(
        "rolling: creep 1 - v / (omega R) in [{:.3}, {:.3}]; energy balance worst {worst:.3e} J, peak work {peak:.3e} J",
        creep.iter().copied().fold(f64::INFINITY, f64::min),
        creep.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    );
    assert!(
        worst_creep < 0.15,
        "the roller rolls, not slides: creep {worst_creep}"
    );
    assert!(peak > 1e-7, "the drives do work: {peak:e}");
    assert!(
        worst <= 1e-6 * peak,
        "energy balance {worst:e} vs work {peak:e}"
    );
}

#[test]
fn generated_and_twin_agree_with_friction_active() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst = 0.0f64;
    let cases: [(&dyn System<f64>, bgdsl_runtime::Scene, f64); 2] = [
        (&contact_slide::slide::Scene, twin(SLIDE, "slide"), 2.5),
        (&contact_rolling::roll::Scene, twin(ROLLING, "roll"), 2.5),
    ];
    for (generated, t, at) in cases {
        let grid = Grid::new(0.0, at / 10.0, 10);
        let samples = run(&t, Method::Rodas4, &grid, 1e-8).expect("runs");
        let base = samples.last().expect("samples").2.clone();
        let (power, gap) = (
            output_index(&t, "slip.power"),
            output_index(&t, "touch.min_gap"),
        );
        for _ in 0..6 {
            let x = near(&t, &base, 1e-6, 1e-10, &mut rng);
            let mut y = vec![0.0; t.n_outputs()];
            t.outputs(at, &x, &[], &mut y);
            assert!(
                y[gap] > 0.0 && y[gap] < 2e-4,
                "contact active: gap {:e}",
                y[gap]
            );
            assert!(y[power] > 0.0, "friction active: power {:e}", y[power]);
            let err = agree(generated, &t, at, &x, 1e-15);
            assert!(err <= 1e-6, "Jacobian vs central differences {err:e}");
            worst = worst.max(err);
        }
    }
    eprintln!("friction Jacobian vs central differences: worst {worst:.2e}");
}

/// Which methods run the scenes: the adaptive ones (the stiff ones and dopri5) do, with every
/// gap > 0 and the same end state as rodas4, and so do the implicit fixed-step trapezoid and
/// midpoint rules at h = 1 ms; verlet (undamped mechanical systems only) and exact (linear
/// systems only) refuse them with a reason.
#[test]
fn stiff_methods_run_the_friction_scenes() {
    let scenes: [(&str, &dyn System<f64>); 2] = [
        ("slide", &contact_slide::slide::Scene),
        ("roll", &contact_rolling::roll::Scene),
    ];
    for (name, s) in scenes {
        let grid = Grid::new(0.0, 0.01, 400);
        let reference = run(s, Method::Rodas4, &grid, 1e-10).expect("rodas4 runs");
        let end = &reference.last().expect("samples").2;
        for (method, h, tol) in [
            (Method::Rodas5, None, 1e-6),
            (Method::Radau5, None, 1e-6),
            (Method::Trbdf2, None, 1e-6),
            (Method::Esdirk34, None, 1e-6),
            (Method::Dopri5, None, 1e-6),
            (Method::Trapezoid, Some(1e-3), 1e-5),
            (Method::Midpoint, Some(1e-3), 1e-5),
        ] {
            let samples = run_with(s, method, &grid, 1e-8, h)
                .unwrap_or_else(|e| panic!("{} runs {name}: {e}", method.name()));
            let gap = output_index(s, "touch.min_gap");
            assert!(
                samples.iter().all(|(_, y, _)| y[gap] > 0.0),
                "{}: gaps > 0",
                method.name()
            );
            let last = &samples.last().expect("samples").2;
            let d = rel_diff(last, end);
            eprintln!("{name}: {} ends {d:.1e} from rodas4", method.name());
            assert!(
                d < tol,
                "{} on {name}: end state {d:e} from rodas4",
                method.name()
            );
        }
        for method in [Method::Verlet, Method::Exact] {
            match run(s, method, &grid, 1e-8) {
                Err(Error::NotApplicable { reason, .. }) => {
                    eprintln!("{name}: {} refuses: {reason}", method.name())
                }
                Err(e) => panic!("{} on {name}: expected a refusal, got {e}", method.name()),
                Ok(_) => panic!("{} on {name}: expected a refusal", method.name()),
            }
        }
    }
}

/// rk4 at 1 ms on the friction scenes used to end 3.4 and 150 off with no error (the
/// regularized friction is far too stiff for it, but saturates, so the state stays finite):
/// the stability guard now refuses the step, before the first one, with the limit that the
/// spectral radius of the Jacobian at the start gives (computed here from nalgebra's
/// eigenvalues of the dense Jacobian, independently of the guard's power iteration); half that
/// step is refused later, when the contact has stiffened the scene.
#[test]
fn rk4_refuses_a_step_beyond_its_stability_limit_on_the_friction_scenes() {
    let scenes: [(&str, &dyn System<f64>); 2] = [
        ("slide", &contact_slide::slide::Scene),
        ("roll", &contact_rolling::roll::Scene),
    ];
    for (name, s) in scenes {
        let mut x0 = vec![0.0; s.n_states()];
        s.initial_state(&mut x0);
        let rho = dense_jacobian(s, 0.0, &x0)
            .complex_eigenvalues()
            .iter()
            .fold(0.0f64, |m, l| m.max(l.norm()));
        let expected = Method::Rk4.stability_limit().expect("rk4 has one") / rho;
        let grid = Grid::new(0.0, 0.01, 400);
        match run_with(s, Method::Rk4, &grid, 1e-8, Some(1e-3)) {
            Err(Error::UnstableStep { h, limit, t }) => {
                eprintln!(
                    "{name}: rk4 at 1 ms refused: stable below {limit:.4e} s (eigenvalues: {expected:.4e} s)"
                );
                assert_eq!((h, t), (1e-3, 0.0));
                assert!(
                    rel_diff(&[limit], &[expected]) < 1e-3,
                    "{name}: the guard's limit {limit:e} against the eigenvalues' {expected:e}"
                );
            }
            Err(e) => panic!("rk4 on {name}: expected UnstableStep, got {e}"),
            Ok(_) => panic!("rk4 on {name} at 1 ms: expected UnstableStep, it ran"),
        }
        // Half the start's limit passes the first check, but the contact stiffens the scene as
        // the cylinder presses in: the guard, estimated again along the run, stops it later.
        match run_with(s, Method::Rk4, &grid, 1e-8, Some(0.5 * expected)) {
            Err(Error::UnstableStep { limit, t, .. }) => {
                eprintln!(
                    "{name}: rk4 at {:.3e} s refused at t = {t}: stable below {limit:.4e} s",
                    0.5 * expected
                );
                assert!(
                    t > 0.0 && limit < 0.5 * expected,
                    "{name}: t = {t}, limit {limit:e}"
                );
            }
            other => panic!(
                "rk4 on {name} at half the start's limit: expected UnstableStep later, got {other:?}",
                other = other.map(|s| s.len())
            ),
        }
    }
}

// Polyline bodies: `body NAME = polyline { points: [[x, y], ...], at: [x, y] }`.

const PUNCH: &str = include_str!("../../../models/contact_punch.bg");
const ROLLER: &str = include_str!("../../../models/contact_roller.bg");

/// A closed polygon, counter-clockwise, as the language writes it.
fn points(p: &[[f64; 2]]) -> String {
    let v: Vec<String> = p
        .iter()
        .map(|q| format!("[{:e}, {:e}]", q[0], q[1]))
        .collect();
    format!("[{}]", v.join(", "))
}

/// A square block wider than the pad, its lower face where the flat punch's is: every
/// candidate lies under the inside of its lower edge, so its gap is the flat face's and the
/// scenes are the same: derivative, Jacobian and outputs at random states with the contact
/// active.
#[test]
fn polyline_block_is_the_flat_punch() {
    let block = points(&[[-0.02, 0.0], [0.02, 0.0], [0.02, 0.01], [-0.02, 0.01]]);
    let text = PUNCH.replace(
        "body punch = flat { width: 0.03, at: [0.015, 0.0101] };",
        &format!("body punch = polyline {{ points: {block}, at: [0.015, 0.0101] }};"),
    );
    assert_ne!(text, PUNCH, "the punch is replaced");
    let (flat, poly) = (twin(PUNCH, "press"), twin(&text, "press"));
    let n = flat.n_states();
    assert_eq!(poly.n_states(), n);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut x0 = vec![0.0; n];
    flat.initial_state(&mut x0);
    let gap = output_index(&flat, "touch.min_gap");
    for _ in 0..6 {
        let x = near(&flat, &x0, 3e-5, 1e-6, &mut rng);
        let (mut ff, mut fp) = (vec![0.0; n], vec![0.0; n]);
        flat.derivative(0.0, &x, &[], &mut ff);
        poly.derivative(0.0, &x, &[], &mut fp);
        assert!(
            rel_diff(&fp, &ff) <= 1e-12,
            "derivative {:e}",
            rel_diff(&fp, &ff)
        );
        // The polygon's distance has more structural nonzeros (its x terms vanish under the
        // inside of an edge): compare the dense Jacobians.
        let (jf, jp) = (
            dense_jacobian(&flat, 0.0, &x),
            dense_jacobian(&poly, 0.0, &x),
        );
        let d = (&jp - &jf).amax() / jf.amax();
        assert!(d <= 1e-12, "Jacobian {d:e}");
        let (mut yf, mut yp) = (vec![0.0; flat.n_outputs()], vec![0.0; poly.n_outputs()]);
        flat.outputs(0.0, &x, &[], &mut yf);
        poly.outputs(0.0, &x, &[], &mut yp);
        assert!(
            yf[gap] > 0.0 && yf[gap] < 2e-4,
            "contact active: {:e}",
            yf[gap]
        );
        assert!(
            rel_diff(&yp, &yf) <= 1e-12,
            "outputs {:e}",
            rel_diff(&yp, &yf)
        );
    }
}

/// The roller as a regular N-gon inscribed in its circle: every candidate's gap lies
/// between the circle's and the circle's plus the sagitta `R (1 - cos(pi / N))`; the
/// Jacobian equals central differences with the polygon in reach.
#[test]
fn polyline_polygon_approaches_the_circle() {
    let (r, nv) = (0.01, 64);
    let ring: Vec<[f64; 2]> = (0..nv)
        .map(|k| {
            // Vertices at half steps, so that no vertex lies straight under the centre.
            let a = (k as f64 + 0.5) * std::f64::consts::TAU / nv as f64;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let with_gaps = ROLLER.replace("output touch.fx", "output touch.gap, touch.fx");
    let text = with_gaps.replace(
        "body roller = circle { radius: 0.01, at: [0.015, 0.0201] };",
        &format!(
            "body roller = polyline {{ points: {}, at: [0.015, 0.0201] }};",
            points(&ring)
        ),
    );
    assert_ne!(text, with_gaps, "the roller is replaced");
    let (circle, poly) = (twin(&with_gaps, "press"), twin(&text, "press"));
    let n = circle.n_states();
    assert_eq!(poly.n_states(), n);
    let sagitta = r * (1.0 - (std::f64::consts::PI / nv as f64).cos());
    let gaps: Vec<usize> = (0..circle.n_outputs())
        .filter(|&i| {
            circle.output_name(i).ends_with(".gap") && circle.output_name(i) != "touch.min_gap"
        })
        .collect();
    assert!(gaps.len() >= 7, "per candidate gaps");
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut x0 = vec![0.0; n];
    circle.initial_state(&mut x0);
    let roller_y = (0..n)
        .find(|&i| circle.state_name(i) == "touch[roller.y]")
        .expect("the roller's displacement state");
    let mut worst = 0.0f64;
    for _ in 0..6 {
        let mut x = near(&circle, &x0, 1e-5, 1e-6, &mut rng);
        x[roller_y] = -5e-5;
        let (mut yc, mut yp) = (vec![0.0; circle.n_outputs()], vec![0.0; poly.n_outputs()]);
        circle.outputs(0.5, &x, &[], &mut yc);
        poly.outputs(0.5, &x, &[], &mut yp);
        for &g in &gaps {
            let excess = yp[g] - yc[g];
            assert!(
                (-1e-15..=sagitta + 1e-15).contains(&excess),
                "{}: polygon {:e} vs circle {:e} (sagitta {sagitta:e})",
                circle.output_name(g),
                yp[g],
                yc[g]
            );
        }
        let gap = output_index(&poly, "touch.min_gap");
        assert!(
            yp[gap] > 0.0 && yp[gap] < 2e-4,
            "contact active: {:e}",
            yp[gap]
        );
        worst = worst.max(agree(&poly, &poly, 0.5, &x, 1e-15));
    }
    eprintln!(
        "polygon roller: Jacobian vs central differences worst {worst:.2e}, sagitta {sagitta:.2e} m"
    );
    assert!(worst <= 1e-6, "Jacobian vs central differences {worst:e}");
}
