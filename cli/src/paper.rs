//! `bgsim paper`: the paper's five fingertip cases as CSVs, figures and a summary table
//! (`bgdsl_studies::paper`), each case simulated by this command line's own `simulate` run.

use std::path::Path;
use std::time::Instant;

use bgdsl_studies::paper;

use crate::CliResult;
use crate::simulate::{Plan, prepare_generated, simulate_to_csv};

pub fn run(out: &Path) -> CliResult {
    let start = Instant::now();
    let written = paper::run(out, &|model, case, dt_out, csv| {
        let plan = Plan {
            dt_out: Some(dt_out),
            ..Plan::new(bgdsl::integrate::Method::DEFAULT)
        };
        let p = prepare_generated(model, case, model.source)?;
        simulate_to_csv(&p, &plan, csv, model.source)
    })?;
    for p in &written.files {
        println!("{}", p.display());
    }
    println!();
    print!("{}", written.summary);
    println!(
        "\nbgsim paper: {} cases, {} figures in {:.2} s",
        paper::CASES.len(),
        written.figures,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
