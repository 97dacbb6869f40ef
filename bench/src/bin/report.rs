//! Prints the "Derivative micro-benchmarks" tables of `docs/PERFORMANCE.md` from the latest
//! `cargo bench -p bgdsl-bench --bench derivative` run (criterion's medians) and the operation
//! counts the emitter reports, so no figure is typed by hand.
//!
//! `cargo run --release -p bgdsl-bench --bin report`

use bgdsl_bench::{SCENES, criterion_home, fastest_ns, median_ns, today, workspace_root};
use bgdsl_codegen::emit::{EmitOptions, Form, derivative_ops};

fn ns(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |t| {
        if t < 100.0 {
            format!("{t:.1}")
        } else {
            format!("{t:.0}")
        }
    })
}

fn ratio(slow: Option<f64>, fast: Option<f64>) -> String {
    match (slow, fast) {
        (Some(s), Some(f)) => format!("{:.1}x", s / f),
        _ => "n/a".into(),
    }
}

fn gflops(ops: usize, t: Option<f64>) -> String {
    t.map_or("n/a".into(), |t| format!("{:.2}", ops as f64 / t))
}

fn main() {
    let root = workspace_root();
    let text = std::fs::read_to_string(root.join("models/fingertip.bg"))
        .expect("models/fingertip.bg is readable");
    let compiled = bgdsl_codegen::compile_text(&text).expect("models/fingertip.bg compiles");
    let home = criterion_home();
    let lines = EmitOptions {
        form: Form::Straight,
        ..EmitOptions::default()
    };
    let tables = EmitOptions {
        form: Form::Tables,
        ..EmitOptions::default()
    };

    println!(
        "Medians and fastest samples of `cargo bench -p bgdsl-bench --bench derivative` read from {} on {} by \
         `cargo run --release -p bgdsl-bench --bin report`.\n",
        home.strip_prefix(&root).unwrap_or(&home).display(),
        today()
    );

    println!("#### Derivative, median ns per call\n");
    timing_table(&home, "derivative", median_ns);
    println!(
        "\n#### Derivative, fastest of criterion's samples, ns per call\n\n\
         Each sample is a batch of many calls; load from other processes only slows a sample \
         down, so the fastest one is the steadiest figure on a shared machine.\n"
    );
    timing_table(&home, "derivative", fastest_ns);

    println!("\n#### Derivative, operations per call and GFLOP/s\n");
    println!(
        "Operations: add + sub + mul + div of the emitted code (`emit::derivative_ops`; the \
         twin evaluates the same expression DAG as the straight-line code), 2 N^2 for dense \
         `gemv`, 2 nnz for CSR.\n"
    );
    println!(
        "| scene | N | nnz | ops generated | ops tables | ops dense | ops CSR | GFLOP/s generated | tables | dense | CSR | twin |"
    );
    println!(
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for scene in SCENES {
        let s = compiled
            .scene(scene)
            .expect("the paper's scenes are in models/fingertip.bg");
        let n = s.states.len();
        let nnz = s.jacobian.len();
        let (og, ot) = (
            derivative_ops(s, &lines).flops(),
            derivative_ops(s, &tables).flops(),
        );
        let (od, oc) = (2 * n * n, 2 * nnz);
        let t = |v| median_ns(&home, "derivative", scene, v);
        println!(
            "| {scene} | {n} | {nnz} | {og} | {ot} | {od} | {oc} | {} | {} | {} | {} | {} |",
            gflops(og, t("generated")),
            gflops(ot, t("tables")),
            gflops(od, t("dense")),
            gflops(oc, t("csr")),
            gflops(og, t("twin")),
        );
    }

    println!("\n#### Jacobian (its nonzeros in pattern order), median ns per call\n");
    timing_table(&home, "jacobian", median_ns);
}

/// One markdown table of ns per call of `function` (derivative or Jacobian), by the statistic
/// `stat` (median or fastest sample), for every scene and engine, with the ratios to the
/// generated code.
fn timing_table(
    home: &std::path::Path,
    function: &str,
    stat: fn(&std::path::Path, &str, &str, &str) -> Option<f64>,
) {
    println!(
        "| scene | generated | tables | dense | CSR | twin | dense / generated | CSR / generated | twin / generated |"
    );
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for scene in SCENES {
        let t = |v| stat(home, function, scene, v);
        let g = t("generated");
        println!(
            "| {scene} | {} | {} | {} | {} | {} | {} | {} | {} |",
            ns(g),
            ns(t("tables")),
            ns(t("dense")),
            ns(t("csr")),
            ns(t("twin")),
            ratio(t("dense"), g),
            ratio(t("csr"), g),
            ratio(t("twin"), g),
        );
    }
}
