//! The table of docs/CONTACT.md "The cost of contact" from the latest run of
//! `cargo bench -p bgdsl-bench --bench contact`: per scene and function, the minimum and the
//! median per-call time of the generated code and of the twin (from criterion's samples,
//! `target/criterion/contact_*/{generated,twin}/new/sample.json`) and the twin's median over
//! the generated one's.
//!
//! `cargo run --release -p bgdsl-bench --bin contact_table`

use bgdsl_bench::{criterion_home, median};
use std::path::Path;

const SCENES: [&str; 4] = ["cylinder_6x2", "punch_6x2", "hertz_24x8", "hertz_48x16"];

/// Per-iteration times (ns) of one benchmark's samples, or `None` when it has not run.
fn per_call(home: &Path, group: &str, variant: &str) -> Option<Vec<f64>> {
    let path = home.join(group).join(variant).join("new/sample.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    let iters = v.get("iters")?.as_array()?;
    let times = v.get("times")?.as_array()?;
    iters
        .iter()
        .zip(times)
        .map(|(i, t)| Some(t.as_f64()? / i.as_f64()?))
        .collect()
}

fn fmt_ns(ns: f64) -> String {
    if ns < 1e3 {
        format!("{ns:.0} ns")
    } else if ns < 1e6 {
        format!("{:.2} us", ns / 1e3)
    } else {
        format!("{:.2} ms", ns / 1e6)
    }
}

fn main() {
    let home = criterion_home();
    println!(
        "| scene | function | generated min | generated median | twin min | twin median | twin / generated (medians) |"
    );
    println!("| --- | --- | ---: | ---: | ---: | ---: | ---: |");
    for scene in SCENES {
        for function in ["derivative", "jacobian"] {
            let group = format!("contact_{function}_{scene}");
            let stats = |variant| {
                per_call(&home, &group, variant).map(|mut v| {
                    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
                    (min, median(&mut v))
                })
            };
            let (g, t) = (stats("generated"), stats("twin"));
            if g.is_none() && t.is_none() {
                continue;
            }
            let cell = |s: Option<(f64, f64)>, k: usize| {
                s.map_or("-".to_string(), |(min, med)| {
                    fmt_ns(if k == 0 { min } else { med })
                })
            };
            let ratio = match (g, t) {
                (Some(g), Some(t)) => format!("{:.1}", t.1 / g.1),
                _ => "-".into(),
            };
            println!(
                "| {scene} | {function} | {} | {} | {} | {} | {ratio} |",
                cell(g, 0),
                cell(g, 1),
                cell(t, 0),
                cell(t, 1)
            );
        }
    }
}
