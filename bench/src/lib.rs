//! Helpers shared by the derivative micro-benchmarks (`benches/derivative.rs`), the program
//! that turns their criterion output into the tables of `docs/PERFORMANCE.md`
//! (`src/bin/report.rs`) and the scaling program (`src/bin/scaling.rs`).
//!
//! The figures in the documentation are printed by these programs, never typed by hand: the
//! benchmark writes criterion's estimates, the report reads them back next to the operation
//! counts the emitter gives, and both name the same benchmarks through [`bench_dir`].

use std::path::{Path, PathBuf};

/// The paper's five scenes, in the order of `models/fingertip.bg`.
pub const SCENES: [&str; 5] = ["case1", "case3_undamped", "case3_damped", "case4", "case5"];

/// The implementations compared, as criterion function ids: the generated straight-line code,
/// the generated table form, `A x + c` with `A` dense (nalgebra `gemv`) and in CSR, and the
/// interpreting twin.
pub const VARIANTS: [&str; 5] = ["generated", "tables", "dense", "csr", "twin"];

/// The functions benchmarked, as the first part of a criterion group id.
pub const FUNCTIONS: [&str; 2] = ["derivative", "jacobian"];

/// The workspace root (the folder holding `models/` and `docs/`), today's date for the
/// reports' headers and the median of timings, shared by every study writer.
pub use bgdsl_studies::common::{median, today, workspace_root};

/// The criterion group id of one function on one scene, e.g. `derivative-case1`.
pub fn group_id(function: &str, scene: &str) -> String {
    format!("{function}-{scene}")
}

/// Where criterion keeps its results: `$CRITERION_HOME`, else `$CARGO_TARGET_DIR/criterion`,
/// else `target/criterion` in the workspace.
pub fn criterion_home() -> PathBuf {
    if let Some(h) = std::env::var_os("CRITERION_HOME") {
        return h.into();
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"));
    target.join("criterion")
}

/// The folder of one benchmark's latest estimates.
pub fn bench_dir(home: &Path, function: &str, scene: &str, variant: &str) -> PathBuf {
    home.join(group_id(function, scene))
        .join(variant)
        .join("new")
}

/// The median of a criterion `estimates.json` (nanoseconds per iteration).
pub fn median_from_estimates(json: &str) -> Option<f64> {
    let v: serde_json::Value = serde_json::from_str(json).ok()?;
    v.get("median")?.get("point_estimate")?.as_f64()
}

/// The median time of one benchmark of the latest run, in nanoseconds; `None` when it has not
/// been run.
pub fn median_ns(home: &Path, function: &str, scene: &str, variant: &str) -> Option<f64> {
    let path = bench_dir(home, function, scene, variant).join("estimates.json");
    median_from_estimates(&std::fs::read_to_string(path).ok()?)
}

/// The fastest of a criterion `sample.json`'s samples (each a batch of many iterations), in
/// nanoseconds per iteration: the statistic least disturbed by other load on a shared machine
/// (bursts only ever slow a sample down).
pub fn fastest_from_samples(json: &str) -> Option<f64> {
    let v: serde_json::Value = serde_json::from_str(json).ok()?;
    let iters = v.get("iters")?.as_array()?;
    let times = v.get("times")?.as_array()?;
    iters
        .iter()
        .zip(times)
        .filter_map(|(i, t)| Some(t.as_f64()? / i.as_f64()?))
        .min_by(f64::total_cmp)
}

/// The fastest sample of one benchmark of the latest run, in nanoseconds per iteration.
pub fn fastest_ns(home: &Path, function: &str, scene: &str, variant: &str) -> Option<f64> {
    let path = bench_dir(home, function, scene, variant).join("sample.json");
    fastest_from_samples(&std::fs::read_to_string(path).ok()?)
}

/// A state with every entry nonzero and of the size a loaded pad reaches (millimetres,
/// millinewton-seconds), the same for every implementation.
pub fn test_state(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 1e-3 * (0.7 * i as f64 + 0.3).sin())
        .collect()
}

/// Least-squares slope of `ln y` against `ln x`; `None` below two distinct points.
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_criterion_median() {
        let json = r#"{"mean":{"point_estimate":12.5},"median":{"point_estimate":11.25,"standard_error":0.1}}"#;
        assert_eq!(median_from_estimates(json), Some(11.25));
        assert_eq!(median_from_estimates("{}"), None);
    }

    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<_> = [10.0f64, 100.0, 1000.0]
            .iter()
            .map(|&x| (x, 3.0 * x.powf(1.1)))
            .collect();
        assert!((log_log_slope(&pts).unwrap() - 1.1).abs() < 1e-12);
        assert_eq!(log_log_slope(&pts[..1]), None);
    }
}
