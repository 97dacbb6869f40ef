//! `bgsim paper`: the paper's five fingertip cases (DESIGN.md §1).
//!
//! Each case is a scene of the compiled-in model `fingertip`, simulated with the defaults of
//! `bgsim simulate` (rodas4, the scene's horizon and sample) into `DIR/<case>.csv`. Plots and
//! the summary table are to come (they will read those CSVs).

use std::path::Path;

use crate::Failure;
use crate::engines;
use crate::simulate::{Plan, prepare_generated, simulate_to_csv};

/// The paper's cases, in its order.
pub const CASES: [&str; 5] = ["case1", "case3_undamped", "case3_damped", "case4", "case5"];

pub fn run(out: &Path) -> Result<(), Failure> {
    let Some(model) = engines::by_name("fingertip") else {
        return Err(Failure::new(
            "bgsim: error: models/fingertip.bg is not compiled in yet (add it to \
             cli/src/engines.rs and rebuild bgsim)",
        ));
    };
    std::fs::create_dir_all(out)
        .map_err(|e| Failure(format!("{}: error: cannot create: {e}", out.display())))?;
    let plan = Plan {
        method: bgdsl::integrate::Method::DEFAULT,
        t_end: None,
        dt_out: None,
        dt: None,
        rtol: 1e-6,
        atol: None,
    };
    for case in CASES {
        let p = prepare_generated(model, case, model.source)?;
        let csv = out.join(format!("{case}.csv"));
        simulate_to_csv(&p, &plan, &csv, model.source)?;
        println!("{}", csv.display());
    }
    Ok(())
}
