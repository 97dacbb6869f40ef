//! Stability of the integrators on linear scenes `dx/dt = A x + c`.
//!
//! Everything here is computed from the run-time twin's `A` and `c`
//! ([`bgdsl_runtime::LinearScene`]), independently of the integrators under test:
//!
//! - [`Spectrum`]: the eigenvalues of `A`. When `A` has the mechanical block form of the
//!   paper's scenes (`q' = p / m`, `p' = -K q - (r / m) p + f`, one scalar `m` and `r`), they
//!   come from the symmetric eigenvalues `mu` of `K / m` as the roots of `s^2 + (r/m) s + mu`,
//!   each root taken in its cancellation-free form, so the slow modes of a very stiff scene
//!   keep full relative accuracy; a Schur decomposition of `A` cross-checks them.
//! - [`crate::common::LinearExact`]: the exact solution on the output grid by the exponential
//!   of the augmented matrix `[[A, c], [0, 0]] t` at every sample; the same from two
//!   exponentials of half the time cross-checks it.
//! - [`spectral_step_limit`]: the largest `h` with `|R(h lambda)| <= 1` for every eigenvalue,
//!   from the method's stability function; [`observed_step_limit`] finds it by bisection on
//!   actual runs.
//! - [`run_method`]: one run of a method at its default tolerance with per-state `atol`,
//!   compared with the reference (CONVENTIONS §6: worst output column of max |error| over max
//!   |reference|).

use crate::common::{GroupError, LinearExact, outputs_of};
use bgdsl::integrate::{Error, Grid, Method, Options, Stats, Workspace, integrate};
use bgdsl::{StateKind, System};
use nalgebra::{Complex, DMatrix, DVector, SymmetricEigen};
use std::time::Instant;

/// The eigenvalues of `A` and the figures the study reports.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// The eigenvalues (structural when [`Spectrum::structural`], else Schur).
    pub eigenvalues: Vec<Complex<f64>>,
    /// Whether they come from the mechanical block form (see the module note).
    pub structural: bool,
    /// Largest |lambda| (the spectral radius).
    pub rho: f64,
    /// Smallest |lambda|.
    pub min_abs: f64,
    /// Smallest and largest |Re lambda|.
    pub min_re: f64,
    pub max_re: f64,
    /// Largest |Im lambda|.
    pub max_im: f64,
    /// The spectral radius by a Schur decomposition of `A`.
    pub schur_rho: f64,
}

impl Spectrum {
    /// The spectrum of `a`; `kinds` are the state kinds (for the block form).
    pub fn new(a: &DMatrix<f64>, kinds: &[StateKind]) -> Spectrum {
        let schur: Vec<Complex<f64>> = a.clone().complex_eigenvalues().iter().copied().collect();
        let schur_rho = schur.iter().fold(0.0f64, |m, l| m.max(l.norm()));
        let (eigenvalues, structural) = match structural_eigenvalues(a, kinds) {
            Some(e) => (e, true),
            None => (schur, false),
        };
        let fold = |f: &dyn Fn(&Complex<f64>) -> f64, init: f64, pick: fn(f64, f64) -> f64| {
            eigenvalues.iter().fold(init, |m, l| pick(m, f(l)))
        };
        Spectrum {
            rho: fold(&|l| l.norm(), 0.0, f64::max),
            min_abs: fold(&|l| l.norm(), f64::INFINITY, f64::min),
            min_re: fold(&|l| l.re.abs(), f64::INFINITY, f64::min),
            max_re: fold(&|l| l.re.abs(), 0.0, f64::max),
            max_im: fold(&|l| l.im.abs(), 0.0, f64::max),
            eigenvalues,
            structural,
            schur_rho,
        }
    }

    /// The stiffness ratio max |Re| / min |Re| (infinite for an undamped scene).
    pub fn stiffness_ratio(&self) -> f64 {
        if self.min_re > 0.0 {
            self.max_re / self.min_re
        } else {
            f64::INFINITY
        }
    }
}

/// The eigenvalues of `A = [[0, g I], [-K, -a I]]` (states ordered q then p, paired by
/// position) as the roots of `s^2 + a s + g mu_K`; `None` when `A` lacks that form.
fn structural_eigenvalues(a: &DMatrix<f64>, kinds: &[StateKind]) -> Option<Vec<Complex<f64>>> {
    let q: Vec<usize> = (0..kinds.len())
        .filter(|&i| kinds[i] == StateKind::Displacement)
        .collect();
    let p: Vec<usize> = (0..kinds.len())
        .filter(|&i| kinds[i] == StateKind::Momentum)
        .collect();
    let nd = q.len();
    if nd == 0 || p.len() != nd {
        return None;
    }
    let g = a[(q[0], p[0])];
    let damp = -a[(p[0], p[0])];
    if g <= 0.0 {
        return None;
    }
    let mut k = DMatrix::zeros(nd, nd);
    let mut knorm = 0.0f64;
    for i in 0..nd {
        for j in 0..nd {
            k[(i, j)] = -a[(p[i], q[j])];
            knorm = knorm.max(k[(i, j)].abs());
        }
    }
    for i in 0..nd {
        for j in 0..nd {
            let (eqp, epp) = if i == j { (g, -damp) } else { (0.0, 0.0) };
            let close = |x: f64, y: f64, s: f64| (x - y).abs() <= 1e-12 * s;
            if !close(a[(q[i], p[j])], eqp, g)
                || !close(a[(p[i], p[j])], epp, damp.abs().max(1e-300))
                || a[(q[i], q[j])] != 0.0
                || !close(k[(i, j)], k[(j, i)], knorm)
            {
                return None;
            }
        }
    }
    let mu = SymmetricEigen::new(k).eigenvalues;
    let mut out = Vec::with_capacity(2 * nd);
    for &m in mu.iter() {
        let m = g * m;
        let disc = damp * damp - 4.0 * m;
        if disc >= 0.0 {
            // Real roots: the large one without cancellation, the small one as m / large.
            let big = -0.5 * (damp + disc.sqrt());
            out.push(Complex::new(big, 0.0));
            out.push(Complex::new(if big != 0.0 { m / big } else { 0.0 }, 0.0));
        } else {
            let im = 0.5 * (-disc).sqrt();
            out.push(Complex::new(-0.5 * damp, im));
            out.push(Complex::new(-0.5 * damp, -im));
        }
    }
    Some(out)
}

/// The stability function `R(z)` of an explicit method's step (its amplification of a mode
/// `x' = lambda x` with `z = h lambda`), or for verlet the condition `h omega < 2`.
pub fn stability_function(method: Method, z: Complex<f64>) -> f64 {
    let one = Complex::new(1.0, 0.0);
    match method {
        Method::Rk4 => (one + z * (one + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))).norm(),
        // Dormand-Prince 5: the 5th-order Taylor polynomial plus z^6 / 600.
        Method::Dopri5 => (one
            + z * (one
                + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z / 600.0))))))
            .norm(),
        // Velocity Verlet on q'' = -omega^2 q: |eigenvalues| of the step map are 1 while
        // h omega <= 2 and grow beyond.
        Method::Verlet => {
            if z.norm() <= 2.0 {
                1.0
            } else {
                2.0
            }
        }
        _ => 0.0,
    }
}

/// The largest `h` with `|R(s lambda)| <= 1` for all `s` in `[0, h]` and every eigenvalue
/// (the first exit from the stability region along each ray), for an explicit method;
/// `None` for the others.
pub fn spectral_step_limit(method: Method, spectrum: &Spectrum) -> Option<f64> {
    method.stability_limit()?;
    let tol = 1e-12;
    let mut h_min = f64::INFINITY;
    for &l in &spectrum.eigenvalues {
        let r = l.norm();
        if r == 0.0 {
            continue;
        }
        // Scan s |lambda| in (0, 4] for the first exit, then bisect on it.
        let unstable = |s: f64| stability_function(method, l * s) > 1.0 + tol;
        let steps = 800;
        let mut lo = 0.0;
        let mut hi = f64::NAN;
        for k in 1..=steps {
            let s = 4.0 / r * k as f64 / steps as f64;
            if unstable(s) {
                hi = s;
                break;
            }
            lo = s;
        }
        if hi.is_nan() {
            continue;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if unstable(mid) { hi = mid } else { lo = mid }
        }
        h_min = h_min.min(lo);
    }
    Some(h_min)
}

/// A simple seeded generator for perturbations (xorshift64*): reproducible, no dependency.
struct Xorshift(u64);

impl Xorshift {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Whether `method` at fixed step `h` stays bounded for `steps` steps on `sys`, started at
/// the equilibrium `x_star` plus a seeded perturbation of every displacement (of the size of
/// the equilibrium's largest displacement; of every state when there are no displacements).
/// The deviation is measured by the stored energy of `x - x_star` ([`System::energy`], a
/// quadratic form for these scenes), which does not change as a mode trades displacement for
/// momentum. A run is unstable when it errs (non-finite state) or that energy grows 1e12-fold
/// (an amplitude 1e6-fold: a mode with |R| = 1 + eps grows by e^(eps steps), so 4000 steps
/// resolve the limit to about 0.1 %).
pub fn stable_at<S: System + ?Sized>(
    sys: &S,
    method: Method,
    x_star: &[f64],
    h: f64,
    steps: usize,
    work: &mut [f64],
) -> bool {
    let n = sys.n_states();
    let has_q = (0..n).any(|i| sys.state_kind(i) == StateKind::Displacement);
    let pick = |i: usize| !has_q || sys.state_kind(i) == StateKind::Displacement;
    let sq = (0..n)
        .filter(|&i| pick(i))
        .fold(0.0f64, |m, i| m.max(x_star[i].abs()));
    let sq = if sq > 0.0 { sq } else { 1.0 };
    let mut rng = Xorshift(0x9E37_79B9_7F4A_7C15);
    let mut x: Vec<f64> = (0..n)
        .map(|i| x_star[i] + if pick(i) { sq * rng.next() } else { 0.0 })
        .collect();
    let mut d = vec![0.0; n];
    let mut dev = |x: &[f64]| {
        for i in 0..n {
            d[i] = x[i] - x_star[i];
        }
        sys.energy(0.0, &d, &[]).abs()
    };
    let e0 = dev(&x);
    let per_sample = 50;
    let grid = Grid::new(0.0, h * per_sample as f64, steps / per_sample);
    let opts = Options {
        h: Some(h),
        ..Options::DEFAULT
    };
    let mut grew = false;
    let r = integrate(
        sys,
        method,
        &grid,
        &opts,
        &[],
        &mut x,
        Workspace::new(work, &mut []),
        |_, xs| {
            // NaN counts as growth.
            grew |= dev(xs).partial_cmp(&(1e12 * e0)) != Some(core::cmp::Ordering::Less);
        },
    );
    r.is_ok() && !grew
}

/// The largest stable fixed step of `method` on `sys`, by bisection between `guess / 8` and
/// `8 guess` on [`stable_at`] (20 halvings: 1e-5 relative); `None` when the bracket does not
/// hold a limit.
pub fn observed_step_limit<S: System + ?Sized>(
    sys: &S,
    method: Method,
    x_star: &[f64],
    guess: f64,
) -> Option<f64> {
    let n = sys.n_states();
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let steps = 4000;
    let (mut lo, mut hi) = (guess / 8.0, guess * 8.0);
    if !stable_at(sys, method, x_star, lo, steps, &mut work)
        || stable_at(sys, method, x_star, hi, steps, &mut work)
    {
        return None;
    }
    for _ in 0..20 {
        let mid = (lo * hi).sqrt();
        if stable_at(sys, method, x_star, mid, steps, &mut work) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// Output columns grouped into outputs: a vector output (`pad.u`, one column `pad.NODE.ux`
/// or `pad.NODE.uy` per entry, or entries named `NAME[...]`) is one group, compared in the max-norm of its reference (CONVENTIONS §6), so entries near zero
/// do not fail spuriously; a scalar output is a group of its own.
pub fn output_groups<S: System + ?Sized>(sys: &S) -> Vec<(String, Vec<usize>)> {
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for j in 0..sys.n_outputs() {
        let name = sys.output_name(j);
        let key = if let Some((head, _)) = name.split_once('[') {
            head.to_string()
        } else if name.matches('.').count() >= 2 {
            let mesh = name.split('.').next().unwrap_or(name);
            format!("{mesh}.u")
        } else {
            name.to_string()
        };
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.1.push(j),
            None => groups.push((key, vec![j])),
        }
    }
    groups
}

/// The error of a run against the reference (CONVENTIONS §6).
#[derive(Clone, Debug, Default)]
pub struct RelError {
    /// Worst over the outputs of max over the samples of |error| over max over the samples of
    /// |reference| (the max-norm over a vector output's entries).
    pub worst: f64,
    /// The same at the last sample compared.
    pub last: f64,
    /// The output where `worst` occurs.
    pub output: String,
}

/// Compares `run` with `reference` per output group (see [`output_groups`]). A group that is
/// zero in the reference is skipped when the run has it zero too, and counts as infinite
/// error otherwise. Samples the run did not reach are not compared.
pub fn relative_error(
    groups: &[(String, Vec<usize>)],
    reference: &[Vec<f64>],
    run: &[Vec<f64>],
) -> RelError {
    let mut out = RelError::default();
    for (name, cols) in groups {
        let e = GroupError::new(reference, run, cols);
        let scale = e.scale;
        let nan_is_infinite = |d: f64| if d.is_nan() { f64::INFINITY } else { d };
        let (err, fin) = (nan_is_infinite(e.max), nan_is_infinite(e.last));
        let rel = |e: f64| {
            if !e.is_finite() {
                f64::INFINITY
            } else if scale > 0.0 {
                e / scale
            } else if e == 0.0 {
                0.0
            } else {
                f64::INFINITY
            }
        };
        if rel(err) > out.worst || out.output.is_empty() {
            out.worst = out.worst.max(rel(err));
            out.output = name.clone();
        }
        out.last = out.last.max(rel(fin));
    }
    out
}

/// One run of a method against the reference.
#[derive(Clone, Debug)]
pub struct Run {
    pub method: Method,
    pub result: Result<Stats, Error>,
    /// Relative output error over the samples delivered.
    pub error: RelError,
    /// Samples delivered (101 for a complete run).
    pub samples: usize,
    /// Least wall time of the repeats, in seconds.
    pub seconds: f64,
}

impl Run {
    /// Finished without an error but off the reference by more than `tol`.
    pub fn silent_failure(&self, tol: f64) -> bool {
        self.result.is_ok() && self.error.worst.partial_cmp(&tol) != Some(core::cmp::Ordering::Less)
    }
}

/// Runs `method` on `sys` over `grid` from `x0` at `rtol` with per-state `atol`, fixed-step methods at their default step (the output interval), and
/// compares the outputs with `reference_outputs`. Cheap runs are repeated (up to 5 times,
/// about 0.2 s) and the least wall time kept.
pub fn run_method<S: System + ?Sized>(
    sys: &S,
    method: Method,
    x0: &[f64],
    grid: &Grid,
    rtol: f64,
    atol: &[f64],
    reference_outputs: &[Vec<f64>],
) -> Run {
    let n = sys.n_states();
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0usize; method.index_workspace_len(n)];
    let opts = Options {
        rtol,
        atol_per_state: Some(atol),
        ..Options::DEFAULT
    };
    let mut seconds = f64::INFINITY;
    let mut total = 0.0;
    let mut outcome = None;
    for _ in 0..5 {
        let mut x = x0.to_vec();
        let mut states: Vec<Vec<f64>> = Vec::with_capacity(grid.n + 1);
        let t = Instant::now();
        let result = integrate(
            sys,
            method,
            grid,
            &opts,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |_, xs| states.push(xs.to_vec()),
        );
        let s = t.elapsed().as_secs_f64();
        seconds = seconds.min(s);
        total += s;
        outcome = Some((result, states));
        if total > 0.2 {
            break;
        }
    }
    let (result, states) = outcome.expect("at least one run");
    let outs = outputs_of(sys, grid, states.iter().map(Vec::as_slice));
    let error = relative_error(&output_groups(sys), reference_outputs, &outs);
    Run {
        method,
        result,
        error,
        samples: states.len(),
        seconds,
    }
}

/// One step of an adaptive method from an exact state: the method's own local error estimate
/// against its true local error, both in the weighted RMS norm the step control uses.
#[derive(Clone, Copy, Debug)]
pub struct LocalError {
    /// The step size.
    pub h: f64,
    /// The weighted norm of the method's error estimate (the step is accepted when <= 1).
    pub estimated: f64,
    /// The weighted norm of `x1 - exp(A h) x0 - ...`, the step's true local error.
    pub actual: f64,
}

/// Measures [`LocalError`] for one step of `h` of `method` from `x0` at `t0` on the linear
/// scene `x' = A x + c`, treating the integrator as a black box: with `rtol = s rtol0` and
/// `atol = s atol0` the weighted norm of a linear step scales as `1 / s`, and the step is
/// accepted exactly when its norm is at most 1, so bisection on `s` over one-step runs
/// (`h0 = h_max = h`, `max_steps = 1`) finds the estimate's norm at `s = 1`. `None` when
/// no run in the bracket succeeds.
#[allow(clippy::too_many_arguments)]
pub fn one_step_local_error<S: System + ?Sized>(
    sys: &S,
    a: &DMatrix<f64>,
    c: &DVector<f64>,
    method: Method,
    t0: f64,
    x0: &[f64],
    h: f64,
    rtol: f64,
    atol: &[f64],
) -> Option<LocalError> {
    let n = sys.n_states();
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0usize; method.index_workspace_len(n)];
    let grid = Grid::new(t0, h, 1);
    let mut step = |s: f64| -> Option<Vec<f64>> {
        let at: Vec<f64> = atol.iter().map(|v| v * s).collect();
        let opts = Options {
            rtol: rtol * s,
            atol_per_state: Some(&at),
            h0: Some(h),
            h_max: Some(h),
            max_steps: 1,
            ..Options::DEFAULT
        };
        let mut x = x0.to_vec();
        integrate(
            sys,
            method,
            &grid,
            &opts,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |_, _| {},
        )
        .ok()
        .map(|_| x)
    };
    // Bisection in log s: rejected at lo, accepted at hi.
    let (mut lo, mut hi) = (1e-12f64, 1e12f64);
    let x1 = step(hi)?;
    if step(lo).is_some() {
        lo = 0.0;
    }
    if lo > 0.0 {
        for _ in 0..80 {
            let mid = (lo * hi).sqrt();
            if step(mid).is_some() {
                hi = mid;
            } else {
                lo = mid;
            }
            if hi / lo < 1.0 + 1e-6 {
                break;
            }
        }
    }
    let exact = LinearExact::new(a, c, x0).at(h);
    let xe = exact.as_slice();
    let mut s2 = 0.0;
    for i in 0..n {
        let sc = atol[i] + rtol * x0[i].abs().max(x1[i].abs());
        let r = (x1[i] - xe[i]) / sc;
        s2 += r * r;
    }
    Some(LocalError {
        h,
        estimated: hi,
        actual: (s2 / n as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_real_axis_limit_matches_the_documented_constant() {
        let s = Spectrum {
            eigenvalues: vec![Complex::new(-1.0, 0.0)],
            structural: true,
            rho: 1.0,
            min_abs: 1.0,
            min_re: 1.0,
            max_re: 1.0,
            max_im: 0.0,
            schur_rho: 1.0,
        };
        let h = spectral_step_limit(Method::Rk4, &s).unwrap();
        assert!((h - 2.785).abs() < 1e-3, "{h}");
        let h = spectral_step_limit(Method::Dopri5, &s).unwrap();
        assert!((h - 3.3).abs() < 0.01, "{h}");
    }

    #[test]
    fn structural_eigenvalues_of_one_oscillator() {
        // q' = 2 p, p' = -3 q - 4 p: s^2 + 4 s + 6 = 0, s = -2 +- i sqrt(2).
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 2.0, -3.0, -4.0]);
        let s = Spectrum::new(&a, &[StateKind::Displacement, StateKind::Momentum]);
        assert!(s.structural);
        assert!((s.max_im - 2f64.sqrt()).abs() < 1e-14 && (s.max_re - 2.0).abs() < 1e-14);
        assert!((s.rho - s.schur_rho).abs() < 1e-12);
    }
}
