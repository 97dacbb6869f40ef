//! The resumable stepper against the whole-horizon loop on the paper's fingertip (case1, the
//! checked-in generated simulator): advancing sample by sample, 101 calls, gives the same
//! samples as one whole-horizon run, with no more factorizations, because the stepper keeps
//! its step size, Jacobian and factorization from call to call (the whole-horizon run is
//! held to the exact modal reference in integrators_paper.rs).

use bgdsl::integrate::{Grid, Integrator, Method, Options, Stats, Workspace, integrate};
use bgdsl_generated::fingertip::case1;

const GRID: Grid = Grid::new(0.0, 0.1, 100);

fn storage(method: Method) -> (Vec<f64>, Vec<usize>) {
    (
        vec![0.0; method.workspace_len(case1::N, case1::JAC_NNZ, case1::NU)],
        vec![0; method.index_workspace_len(case1::N)],
    )
}

/// The whole horizon in one call.
fn whole(method: Method, opts: &Options<'_>) -> (Vec<Vec<f64>>, Stats) {
    let (mut real, mut index) = storage(method);
    let mut x = case1::X0.to_vec();
    let mut samples = Vec::new();
    let stats = integrate(
        &case1::Scene,
        method,
        &GRID,
        opts,
        &[],
        &mut x,
        Workspace::new(&mut real, &mut index),
        |_, x| samples.push(x.to_vec()),
    )
    .unwrap();
    (samples, stats)
}

/// One `advance_to` per sample, as a controller would call it.
fn sample_by_sample(method: Method, opts: &Options<'_>) -> (Vec<Vec<f64>>, Stats) {
    let (mut real, mut index) = storage(method);
    let ws = Workspace::new(&mut real, &mut index);
    let mut sim = Integrator::new(&case1::Scene, method, opts, ws).unwrap();
    // The horizon is known: the last step ends on it, as in the whole-horizon run.
    sim.set_stop_time(Some(GRID.time(GRID.n)));
    let mut x = case1::X0.to_vec();
    let mut samples = vec![x.clone()];
    for k in 1..=GRID.n {
        sim.advance_to(GRID.time(k), &mut x).unwrap();
        samples.push(x.clone());
    }
    (samples, sim.stats())
}

#[test]
fn advancing_sample_by_sample_equals_the_whole_horizon_run() {
    for method in [
        Method::Rodas4,
        Method::Rodas5,
        Method::Radau5,
        Method::Esdirk34,
        Method::Dopri5,
        Method::Trapezoid,
    ] {
        let opts = Options {
            rtol: 1e-6,
            atol: 1e-10,
            h: Some(0.01),
            ..Options::default()
        };
        let (a, sa) = whole(method, &opts);
        let (b, sb) = sample_by_sample(method, &opts);
        assert_eq!(a.len(), 101);
        assert_eq!(b.len(), 101);
        let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = a
            .iter()
            .zip(&b)
            .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
            .fold(0.0f64, f64::max);
        println!(
            "{method:>9}: whole horizon {} steps, {} LU; sample by sample {} steps, {} LU; \
             largest difference {diff:.3e} (of max |x| {scale:.3e})",
            sa.accepted, sa.lu_decomps, sb.accepted, sb.lu_decomps
        );
        assert!(diff <= 1e-12 * scale, "{method}: {diff:e}");
        assert!(
            sb.lu_decomps as f64 <= 1.2 * sa.lu_decomps as f64,
            "{method}: {} LU sample by sample against {}",
            sb.lu_decomps,
            sa.lu_decomps
        );
    }
}
