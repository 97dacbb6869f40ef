//! `cargo run --release -p bgdsl-peers --bin peers [-- --budget-ms MS] [--no-python]`
//!
//! Tunes and times every contender on case1 (see the crate documentation), writes the export
//! for the Python peers to `target/peers/case1.json`, runs `peers/scipy/bench.py` with the
//! virtual environment `target/peers-venv` when it exists, and prints one markdown table with
//! the ratios to bgdsl's fastest entry and the two targets; then the per-call table of
//! the derivative and Jacobian: generated, twin and CasADi (`target/casadi-venv`, made by
//! peers/casadi/setup.sh).

use bgdsl_peers::{Entry, Problem, TARGET, fmt_duration};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn main() {
    let mut budget = Duration::from_millis(1000);
    let mut python = true;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--budget-ms" => {
                let v = args.next().and_then(|v| v.parse().ok());
                budget = Duration::from_millis(v.expect("--budget-ms takes a number"));
            }
            "--no-python" => python = false,
            _ => {
                eprintln!("usage: peers [--budget-ms MS] [--no-python]");
                std::process::exit(2);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");

    let t0 = Instant::now();
    let p = Problem::assemble();
    eprintln!(
        "case1: n = {}, nnz(A) = {}; run-time assembly of A, c (not timed below): {}",
        p.n,
        p.csr.2.len(),
        fmt_duration(t0.elapsed())
    );

    let mut misses = Vec::new();
    eprintln!("tuning and timing bgdsl ...");
    let mut entries = bgdsl_peers::generated::entries(&p, budget, &mut misses);
    eprintln!("tuning and timing diffsol ...");
    entries.extend(bgdsl_peers::diffsol_peer::entries(&p, budget, &mut misses));

    let dir = root.join("target/peers");
    std::fs::create_dir_all(&dir).expect("cannot create target/peers");
    let export = dir.join("case1.json");
    std::fs::write(&export, p.export_json()).expect("cannot write the export");
    eprintln!("wrote {}", export.display());

    if python {
        entries.extend(scipy(&root, &export, budget, &mut misses));
    }
    // Per call: the generated code, the twin and CasADi's C, at the same state, in this run.
    let (samples, calls) = (200, 2000);
    let mut rows = bgdsl_peers::per_call::rust_rows(samples, calls);
    if python {
        rows.extend(bgdsl_peers::per_call::casadi_row(
            &root, &export, samples, calls,
        ));
    }
    print_table(&entries, &misses);
    interleaved(&p, &entries, budget);
    bgdsl_peers::per_call::print(&rows);
    if let Some(e) = entries.iter().find(|e| e.method == "exact") {
        let setup = bgdsl_peers::generated::exact_setup_time(budget);
        println!(
            "exact: discretize_system alone (e^{{A h}} and Gamma, set-up) {} of the run's {}",
            fmt_duration(setup),
            fmt_duration(e.median)
        );
    }
}

/// Runs the SciPy script with the project's virtual environment; its stdout carries one JSON
/// object per tuned method.
fn scipy(root: &Path, export: &Path, budget: Duration, misses: &mut Vec<Entry>) -> Vec<Entry> {
    let py: PathBuf = root.join("target/peers-venv/bin/python");
    if !py.exists() {
        eprintln!(
            "SciPy peers skipped: no virtual environment at target/peers-venv. Create it with\n    \
             python3 -m venv target/peers-venv && target/peers-venv/bin/pip install -r peers/scipy/requirements.txt\n\
             (or run peers/scipy/setup.sh), then run this again."
        );
        return Vec::new();
    }
    eprintln!("tuning and timing SciPy ...");
    let out = Command::new(&py)
        .arg(root.join("peers/scipy/bench.py"))
        .arg(export)
        .arg("--budget-ms")
        .arg(budget.as_millis().to_string())
        .output()
        .expect("cannot run the SciPy script");
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    if !out.status.success() {
        eprintln!("the SciPy script failed ({})", out.status);
        return Vec::new();
    }
    let mut entries = Vec::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        let s = |k: &str| v[k].as_str().unwrap_or("").to_string();
        let e = Entry {
            contender: s("contender"),
            method: s("method"),
            tolerances: s("tolerances"),
            error: v["error"].as_f64().unwrap_or(f64::INFINITY),
            median: Duration::from_secs_f64(v["median_s"].as_f64().unwrap_or(0.0)),
            runs: v["runs"].as_u64().unwrap_or(0) as usize,
            work: s("work"),
        };
        if e.error <= TARGET && e.runs > 0 {
            entries.push(e);
        } else {
            misses.push(e);
        }
    }
    entries
}

fn fastest(entries: &[Entry], pick: impl Fn(&Entry) -> bool) -> Option<&Entry> {
    entries.iter().filter(|e| pick(e)).min_by_key(|e| e.median)
}

fn print_table(entries: &[Entry], misses: &[Entry]) {
    let is_bgdsl = |e: &Entry| e.contender.starts_with("bgdsl");
    let Some(best) = fastest(entries, is_bgdsl) else {
        println!("no bgdsl entry met the target");
        return;
    };
    let base = best.median.as_secs_f64();
    println!(
        "| contender | method | tolerances | max rel error | median time | runs | time / bgdsl best | work per run |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for e in entries {
        println!(
            "| {} | {} | {} | {:.2e} | {} | {} | {:.2} | {} |",
            e.contender,
            e.method,
            e.tolerances,
            e.error,
            fmt_duration(e.median),
            e.runs,
            e.median.as_secs_f64() / base,
            e.work
        );
    }
    for e in misses {
        println!(
            "| {} | {} | none meets {TARGET:.0e} (closest: {}) | {:.2e} | - | - | - | - |",
            e.contender, e.method, e.tolerances, e.error
        );
    }
    println!();
    let adaptive = fastest(entries, is_bgdsl_adaptive);
    let diffsol = fastest(entries, is_diffsol);
    let scipy = fastest(entries, |e| e.contender.starts_with("SciPy"));
    println!(
        "bgdsl best: {} {} ({})",
        best.method,
        fmt_duration(best.median),
        best.tolerances
    );
    match scipy {
        Some(s) => {
            let r = s.median.as_secs_f64() / base;
            println!(
                "target bgdsl best >= 200x faster than SciPy's best ({} {}): {r:.0}x, {}",
                s.method,
                fmt_duration(s.median),
                if r >= 200.0 { "met" } else { "NOT met" }
            );
        }
        None => println!("target bgdsl best >= 200x faster than SciPy's best: not measured"),
    }
    match (adaptive, diffsol) {
        (Some(a), Some(d)) => {
            let r = d.median.as_secs_f64() / a.median.as_secs_f64();
            println!(
                "target bgdsl best adaptive ({} {}) >= 4x faster than diffsol's best ({} {} {}): {r:.1}x, {}",
                a.method,
                fmt_duration(a.median),
                d.contender,
                d.method,
                fmt_duration(d.median),
                if r >= 4.0 { "met" } else { "NOT met" }
            );
        }
        _ => println!("target bgdsl adaptive >= 4x faster than diffsol: not measured"),
    }
}

/// bgdsl's adaptive methods (not `exact`).
fn is_bgdsl_adaptive(e: &Entry) -> bool {
    e.contender.starts_with("bgdsl") && !e.method.starts_with("exact")
}

fn is_diffsol(e: &Entry) -> bool {
    e.contender.starts_with("diffsol")
}

/// The candidate of `cands` with the tolerances `tol`.
fn find<'a>(
    cands: Vec<bgdsl_peers::Candidate<'a>>,
    tol: &str,
) -> Option<bgdsl_peers::Candidate<'a>> {
    cands.into_iter().find(|c| c.tolerances == tol)
}

/// The tuned adaptive settings of bgdsl and of diffsol, re-timed in interleaved rounds
/// ([`bgdsl_peers::interleaved_rounds`]): the medians of the table come from timing windows
/// seconds apart, and on a shared machine a burst of load in one of them decides which method
/// looks best and moves the ratio. Per round, diffsol's fastest over bgdsl's fastest; the
/// median over the rounds.
fn interleaved(p: &Problem, entries: &[Entry], budget: Duration) {
    let ours: Vec<&Entry> = entries.iter().filter(|e| is_bgdsl_adaptive(e)).collect();
    let theirs: Vec<&Entry> = entries.iter().filter(|e| is_diffsol(e)).collect();
    if ours.is_empty() || theirs.is_empty() {
        return;
    }
    let mut cands = Vec::new();
    for e in &ours {
        let Some(c) = e
            .method
            .parse()
            .ok()
            .and_then(|m| find(bgdsl_peers::generated::candidates(p, m), &e.tolerances))
        else {
            println!("interleaved: {} {} not found again", e.method, e.tolerances);
            return;
        };
        cands.push(c);
    }
    for e in &theirs {
        let Some(c) = bgdsl_peers::diffsol_peer::of_entry(e).and_then(|(b, s)| {
            find(
                bgdsl_peers::diffsol_peer::candidates(p, b, s),
                &e.tolerances,
            )
        }) else {
            println!("interleaved: {} {} not found again", e.contender, e.method);
            return;
        };
        cands.push(c);
    }
    let rounds = 15;
    let times = bgdsl_peers::interleaved_rounds(&cands, 4 * budget, rounds);
    let mut ratios = Vec::new();
    let mut wins = vec![0; ours.len()];
    for t in &times {
        let (k, a) = t[..ours.len()]
            .iter()
            .enumerate()
            .min_by_key(|(_, d)| **d)
            .expect("bgdsl entries");
        let d = t[ours.len()..].iter().min().expect("diffsol entries");
        wins[k] += 1;
        ratios.push(d.as_secs_f64() / a.as_secs_f64());
    }
    ratios.sort_by(f64::total_cmp);
    let r = ratios[rounds / 2];
    let (k, _) = wins
        .iter()
        .enumerate()
        .max_by_key(|(_, w)| **w)
        .expect("wins");
    println!(
        "target bgdsl best adaptive >= 4x faster than diffsol's best, interleaved ({rounds} rounds \
         of every tuned adaptive setting, {} bgdsl's fastest in {} of them; diffsol's fastest / \
         bgdsl's fastest per round, median; {:.1}x to {:.1}x): {r:.1}x, {}\n",
        ours[k].method,
        wins[k],
        ratios[0],
        ratios[rounds - 1],
        if r >= 4.0 { "met" } else { "NOT met" }
    );
}
