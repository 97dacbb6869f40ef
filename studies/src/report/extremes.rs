//! The extreme cases of issue 15 ("every run right, warned, or refused"), run through the
//! library paths bgsim itself uses: codegen's compile of a model text (errors and warnings),
//! the run-time twin with the integrators and their `Error` values, and bgsim's own grid and
//! tolerance checks. Each case is classified ([`classify`]) and the table is written as the
//! `## 8. Extreme cases` section of docs/STABILITY.md by `bgsim report` (`--extremes`
//! regenerates or, with `--check`, compares that section alone; it takes well under a second).
//! Cases that only the command line can show (files, signals, stdout, the CSV format) are
//! listed with the cli test that covers them.

use std::fmt::Write as _;
use std::path::Path;

use bgdsl::System;
use bgdsl::integrate::{Method, Options};
use bgdsl_runtime::{LinearScene, RuntimeModel};
use nalgebra::DVector;

use crate::doc::{self, Block, Missing, Updated};
use crate::run::{MAX_ROWS, check_rtol, integrate_grid, output_grid};

/// The heading of the section in docs/STABILITY.md.
pub const HEADING: &str = "## 8. Extreme cases (issue 15)";

/// What a case ended in.
#[derive(Clone, Debug, PartialEq)]
pub enum Ran {
    /// An error came back; the message.
    Refused(String),
    /// It ran, with warnings; the first one.
    Warned(String),
    /// It ran without a word; its error against `reference`, and the error allowed.
    Finished {
        error: f64,
        tol: f64,
        reference: &'static str,
    },
    /// It ran without a word and nothing checks the numbers (a case that should be refused).
    Silent(String),
}

/// The table's outcome column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Right,
    Warned,
    Refused,
    /// Finished without a word and not within its tolerance of the reference: what issue 15
    /// asks to end. Never expected in the table.
    Wrong,
}

impl Outcome {
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Right => "right",
            Outcome::Warned => "warned",
            Outcome::Refused => "refused",
            Outcome::Wrong => "WRONG (silent)",
        }
    }
}

/// Right when the numbers match the reference to the tolerance, warned or refused when the
/// library said so, wrong otherwise.
pub fn classify(ran: &Ran) -> Outcome {
    match ran {
        Ran::Refused(_) => Outcome::Refused,
        Ran::Warned(_) => Outcome::Warned,
        Ran::Finished { error, tol, .. } if *error <= *tol => Outcome::Right,
        Ran::Finished { .. } | Ran::Silent(_) => Outcome::Wrong,
    }
}

/// The message or figure column: the message's first line, without the file prefix, cut to
/// about 160 characters.
fn detail(ran: &Ran) -> String {
    match ran {
        Ran::Refused(m) | Ran::Warned(m) | Ran::Silent(m) => shorten(m),
        Ran::Finished {
            error,
            tol,
            reference,
        } => format!("max error {error:.1e} against {reference} (allowed {tol:.0e})"),
    }
}

fn shorten(msg: &str) -> String {
    let line = msg.lines().next().unwrap_or("").trim();
    // Drop a leading `FILE:` or `FILE:LINE:COL:` before `error:` / `warning:`.
    let line = ["error: ", "warning: "]
        .iter()
        .find_map(|k| line.find(k).map(|i| &line[i..]))
        .unwrap_or(line);
    let line = line.replace('|', "\\|");
    const MAX: usize = 160;
    if line.chars().count() > MAX {
        let cut: String = line.chars().take(MAX).collect();
        // At a word boundary, and never inside a code span.
        let mut cut = cut
            .rsplit_once(' ')
            .map_or(cut.clone(), |(a, _)| a.to_string());
        if cut.matches('`').count() % 2 == 1 {
            cut.push('`');
        }
        format!("{cut} ...")
    } else {
        line
    }
}

/// One row of the table.
pub struct Case {
    pub name: String,
    pub saw: &'static str,
    pub ran: Ran,
}

/// A model text compiled as `bgsim check` does: refused on an error, warned on a warning.
fn compile(text: &str) -> Ran {
    match bgdsl_codegen::compile_text(text) {
        Err(d) => {
            Ran::Refused(bgdsl_codegen::diagnostic::SourceFile::new("model.bg", text).render(&d))
        }
        Ok(c) => match c.warnings.first() {
            Some(w) => Ran::Warned(w.message.clone()),
            None => Ran::Silent("compiles without a word".into()),
        },
    }
}

/// A variant of models/series_rlc.bg compiled, then run on the twin: at the zero state its
/// scene `nominal` has `d inductor.p / dt = V0`, so the folded value of `V0` is read off the
/// derivative and compared with `expected`.
fn compile_source_effort(text: &str, expected: f64) -> Ran {
    if let r @ Ran::Refused(_) = compile(text) {
        return r;
    }
    let model = match RuntimeModel::from_text(text) {
        Ok(m) => m,
        Err(d) => {
            return Ran::Refused(
                bgdsl_codegen::diagnostic::SourceFile::new("model.bg", text).render(&d),
            );
        }
    };
    let Some(twin) = model.scene("nominal") else {
        return Ran::Refused("no scene `nominal`".into());
    };
    let n = twin.n_states();
    let Some(k) = (0..n).find(|&i| twin.state_name(i).starts_with("inductor")) else {
        return Ran::Refused("no state `inductor.p`".into());
    };
    let mut dx = vec![0.0; n];
    twin.derivative(0.0, &vec![0.0; n], &vec![0.0; twin.n_inputs()], &mut dx);
    Ran::Finished {
        error: ((dx[k] - expected) / expected).abs(),
        tol: 1e-15,
        reference: if expected == 5.0 {
            "V0 = 5 (an even count of minus signs)"
        } else {
            "V0 = 20000 (the sum)"
        },
    }
}

fn variant(root: &Path, rel: &str, from: &str, to: &str) -> Result<String, String> {
    let text = std::fs::read_to_string(root.join(rel)).map_err(|e| format!("{rel}: {e}"))?;
    if !text.contains(from) {
        return Err(format!("{rel}: `{from}` not found"));
    }
    Ok(text.replacen(from, to, 1))
}

/// Runs `exact` on a linear, damped scene of tests/models/fingertip_stiff.bg through the
/// twin and compares the last sample with the static limit `x* = -A^-1 c`.
pub fn exact_static_limit(root: &Path, scene: &str) -> Result<Ran, String> {
    let file = "tests/models/fingertip_stiff.bg";
    let model = RuntimeModel::load(&root.join(file)).map_err(|e| e.to_string())?;
    let twin = model
        .scene(scene)
        .ok_or_else(|| format!("{file}: no scene `{scene}`"))?;
    let (t_end, dt_out) = (
        twin.horizon().ok_or("no horizon")?,
        twin.sample().ok_or("no sample")?,
    );
    let lin = LinearScene::dense(twin).ok_or_else(|| format!("{file}:{scene}: not linear"))?;
    let a = lin.a_dense();
    let c: DVector<f64> = lin.c().clone();
    let x_static = a
        .lu()
        .solve(&(-c))
        .ok_or_else(|| format!("{file}:{scene}: A is singular"))?;
    let sys = lin.scene();
    let grid = match output_grid(t_end, dt_out, MAX_ROWS, file) {
        Ok((g, _)) => g,
        Err(f) => return Ok(Ran::Refused(f.0)),
    };
    let mut x = vec![0.0; sys.n_states()];
    sys.initial_state(&mut x);
    let mut last = Vec::new();
    match integrate_grid(
        sys,
        Method::Exact,
        &mut x,
        &grid,
        &Options::DEFAULT,
        |_, x| {
            last = x.to_vec();
        },
    ) {
        Err(e) => Ok(Ran::Refused(e.to_string())),
        Ok(_) => {
            let scale = x_static.amax();
            let error = last
                .iter()
                .zip(x_static.iter())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / scale;
            let error = if last.iter().all(|v| v.is_finite()) {
                error
            } else {
                f64::INFINITY
            };
            Ok(Ran::Finished {
                error,
                tol: 1e-9,
                reference: "the static limit -A^-1 c",
            })
        }
    }
}

fn grid(t_end: f64, dt_out: f64) -> Ran {
    match output_grid(t_end, dt_out, MAX_ROWS, "model.bg") {
        Err(f) => Ran::Refused(f.0),
        Ok((_, Some(w))) => Ran::Warned(w),
        Ok((g, None)) => Ran::Silent(format!("a grid of {} rows", g.n + 1)),
    }
}

fn rtol(r: f64) -> Ran {
    match check_rtol(r) {
        Err(m) => Ran::Refused(format!("error: --rtol {m}")),
        Ok(()) => Ran::Silent("accepted".into()),
    }
}

/// Every case reachable through the library, run.
pub fn run_cases(root: &Path) -> Result<Vec<Case>, String> {
    let mut cases = Vec::new();
    let mut push = |name: &str, saw: &'static str, ran: Ran| {
        cases.push(Case {
            name: name.into(),
            saw,
            ran,
        });
    };
    push(
        "1. `exact`, R = 1e9, h = 1e9, T = 1e11 (fingertip_stiff `r1e9_h1e9`)",
        "r4.uy -2.59 m / -6e209, energy NaN",
        exact_static_limit(root, "r1e9_h1e9")?,
    );
    push(
        "1. `exact`, R = 1e6, h = 1e9, T = 1e11 (`r1e6_h1e9`)",
        "(same family)",
        exact_static_limit(root, "r1e6_h1e9")?,
    );
    push(
        "1. `exact`, R = 1, h = 1e9, T = 1e11 (`r1_h1e9`)",
        "(same family)",
        exact_static_limit(root, "r1_h1e9")?,
    );
    let piston = "models/hydraulic_piston.bg";
    push(
        "2. m = 1e-300, hydraulic piston",
        "inf/NaN in 390 of 401 rows, exit 0",
        compile(&variant(
            root,
            piston,
            "param m = 5.0;",
            "param m = 1e-300;",
        )?),
    );
    push(
        "2. J = 1e-308, DC motor",
        "inf/NaN columns, exit 0",
        compile(&variant(
            root,
            "models/dc_motor.bg",
            "param Jr = 2.0e-4;",
            "param Jr = 1e-308;",
        )?),
    );
    push(
        "2. `init p = 1e308`, series RLC",
        "inf energy, exit 0",
        compile(&variant(
            root,
            "models/series_rlc.bg",
            "init inductor.p = 0.0;",
            "init inductor.p = 1e308;",
        )?),
    );
    push(
        "3. `--t-end 1e308` (dt-out 0.1)",
        "one row, exit 0",
        grid(1e308, 0.1),
    );
    push(
        "3. `--dt-out 1e-320` (t-end 1)",
        "one row, exit 0",
        grid(1.0, 1e-320),
    );
    push(
        "3. `sample 5` with `horizon 1`",
        "one row, exit 0",
        grid(1.0, 5.0),
    );
    push(
        "3. `--dt-out 100 --t-end 10`",
        "one row, exit 0",
        grid(10.0, 100.0),
    );
    push(
        "4. `--dt-out 1e-300` (t-end 10)",
        "215 MB in 5 s, forever",
        grid(10.0, 1e-300),
    );
    push(
        "4. `--t-end 1e9 --dt-out 1e-3`",
        "8 minutes, no CSV",
        grid(1e9, 1e-3),
    );
    let rlc = "models/series_rlc.bg";
    let from = "param V0 = 5.0;";
    let deep = |open: &str, close: &str, n: usize, mid: &str| {
        format!("param V0 = {}{mid}{};", open.repeat(n), close.repeat(n))
    };
    push(
        "9. 5,000 nested parentheses",
        "stack overflow, exit 134",
        compile(&variant(root, rlc, from, &deep("(", ")", 5000, "5.0"))?),
    );
    push(
        "9. a 20,000-term `1+1+...`",
        "stack overflow, exit 134",
        compile_source_effort(
            &variant(
                root,
                rlc,
                from,
                &format!("param V0 = {}1;", "1+".repeat(19_999)),
            )?,
            20_000.0,
        ),
    );
    push(
        "9. 100,000 unary minus signs",
        "stack overflow, exit 134",
        compile_source_effort(
            &variant(root, rlc, from, &deep("-", "", 100_000, "5.0"))?,
            5.0,
        ),
    );
    push(
        "11. `1e400`",
        "\"invalid number\"",
        compile(&variant(root, rlc, from, "param V0 = 1e400;")?),
    );
    push(
        "12. `--t-end 1 --dt-out 0.4`",
        "rows up to t = 1.2",
        grid(1.0, 0.4),
    );
    push(
        "12. `--t-end 1 --dt-out 0.3`",
        "(short grid)",
        grid(1.0, 0.3),
    );
    push("13. `--rtol 1e10`", "accepted, 1.4 % off", rtol(1e10));
    push(
        "13. `--rtol -1e-6`",
        "clap's \"unexpected argument\"",
        rtol(-1e-6),
    );
    push("13. `--rtol 0`", "ran", rtol(0.0));
    push(
        "Energies: `I m { H: p^3 }`",
        "passes check, fails later",
        compile(
            "model e { Se s = 0.0; 1 j; I m { H: p^3 }; R d = 1.0;\n\
             bond s -> j; bond j -> m; bond j -> d; }",
        ),
    );
    Ok(cases)
}

/// Cases only the command line can show, with the cli test (cli/tests/suite/*.rs) that runs them.
const CLI_ONLY: &[(&str, &str, &str)] = &[
    (
        "2. non-finite output values at run time",
        "inf/NaN rows, exit 0",
        "simulate_checks.rs `non_finite_outputs_stop_the_run_naming_the_column_and_the_time`",
    ),
    (
        "3. an empty model",
        "CSV with only `t`",
        "simulate_checks.rs `grids_that_collapse_to_one_row_are_refused_with_the_reason`",
    ),
    (
        "4. the row limit and `--max-rows`",
        "unbounded output",
        "simulate_checks.rs `grids_above_the_row_limit_are_refused_before_the_run_and_max_rows_raises_it`",
    ),
    (
        "6. `--csv` equal to the model file",
        "model overwritten",
        "simulate_checks.rs `csv_equal_to_the_model_file_is_refused_and_the_model_kept`",
    ),
    (
        "7. a failed run (rk4 `--dt 1`, verlet, exact)",
        "good CSV truncated",
        "simulate_checks.rs `failed_runs_leave_the_earlier_csv_untouched`, `a_run_that_fails_midway_keeps_its_whole_rows_in_a_partial_file`",
    ),
    (
        "7. SIGINT mid-run",
        "row cut in the middle",
        "simulate_checks.rs `an_interrupted_run_leaves_the_old_csv_and_whole_rows_in_the_partial_file`",
    ),
    (
        "8. `generate -o -` / piped stdout",
        "hang, corrupted file",
        "simulate_checks.rs `generate_writes_code_to_stdout_and_messages_to_stderr`",
    ),
    (
        "11. 10 MB of random ASCII",
        "296,528 error lines",
        "check_input.rs `a_large_junk_file_prints_a_capped_list`",
    ),
    (
        "11. invalid UTF-8",
        "no position",
        "check_input.rs `invalid_utf8_is_located`",
    ),
    (
        "14. a 1e6 N load on the 1 cm pad",
        "r4.uy = -2.09e5 m, no word",
        "simulate_checks.rs `large_strains_are_warned_naming_the_element_and_the_time`",
    ),
    (
        "15. CSV number format",
        "327-character fields",
        "simulate_checks.rs `csv_numbers_are_shortest_round_trip_with_exponents_at_the_extremes`",
    ),
    (
        "Engine named on stderr; a user file named like a compiled-in model",
        "misleading \"stale\" message",
        "simulate_checks.rs `the_engine_that_ran_is_stated_on_stderr`, `a_user_file_named_like_a_compiled_model_is_called_another_file_not_a_stale_build`",
    ),
];

/// The section: the table of run cases, then the command-line-only ones.
pub fn section(cases: &[Case]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{HEADING}\n");
    let _ = writeln!(
        s,
        "Each case of issue 15 that the library can show is run by `bgsim report` \
         (studies/src/report/extremes.rs): model texts through codegen's compile (errors and \
         warnings, as `bgsim check`), the `exact` runs through the run-time twin and the \
         integrators, grids and tolerances through bgsim's own checks. *Right*: the numbers \
         match the named reference; *warned*: the library warned; *refused*: the message, \
         its first line shortened. `bgsim report --extremes` regenerates this section alone; \
         `--extremes --check` compares it.\n"
    );
    let _ = writeln!(
        s,
        "| case | what the issue saw | outcome | message or figure |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for c in cases {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            c.name,
            c.saw,
            classify(&c.ran).name(),
            detail(&c.ran)
        );
    }
    let _ = writeln!(
        s,
        "\nOnly the command line shows these; they are not run here, but by the cli tests \
         named:\n"
    );
    let _ = writeln!(s, "| case | what the issue saw | covered by |");
    let _ = writeln!(s, "|---|---|---|");
    for (case, saw, test) in CLI_ONLY {
        let _ = writeln!(s, "| {case} | {saw} | cli/tests/suite/{test} |");
    }
    s
}

/// Replaces (or appends) the section in `doc`'s text ([`crate::doc`]).
pub fn splice(doc: &str, section: &str) -> String {
    doc::splice_section(doc, HEADING, section, Missing::End)
}

/// Runs the cases and rewrites (or with `check`, compares) the section of docs/STABILITY.md.
pub fn update(root: &Path, check: bool) -> Result<(), String> {
    let path = root.join("docs/STABILITY.md");
    let cases = run_cases(root)?;
    let block = Block::Section(HEADING);
    match doc::update(&path, &block, &section(&cases), Missing::End, check) {
        Ok(Updated::Unchanged) if check => {
            eprintln!(
                "{}: the extreme-cases section is up to date",
                path.display()
            );
            Ok(())
        }
        Ok(Updated::Unchanged | Updated::Written) => {
            println!("{}", path.display());
            Ok(())
        }
        Err(e) if check => Err(format!(
            "{e}run `bgsim report --out DIR --extremes` to rewrite it"
        )),
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> &'static Path {
        Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
    }

    #[test]
    fn a_grid_past_its_end_is_classified_refused() {
        let ran = grid(1.0, 0.4);
        assert_eq!(classify(&ran), Outcome::Refused, "{ran:?}");
        assert!(detail(&ran).starts_with("error: "), "{}", detail(&ran));
        assert_eq!(classify(&rtol(1e10)), Outcome::Refused);
        assert_eq!(classify(&grid(1.0, 0.3)), Outcome::Warned);
        assert_eq!(classify(&grid(1.0, 0.25)), Outcome::Wrong);
    }

    #[test]
    fn exact_on_r_1e9_reaches_the_static_limit_and_is_classified_right() {
        let ran = exact_static_limit(root(), "r1e9_h1e9").unwrap();
        assert_eq!(classify(&ran), Outcome::Right, "{ran:?}");
        let Ran::Finished { error, .. } = ran else {
            unreachable!()
        };
        assert!(error <= 1e-9, "{error:e}");
        // A wrong result is not right.
        let off = Ran::Finished {
            error: 1.0,
            tol: 1e-9,
            reference: "x",
        };
        assert_eq!(classify(&off), Outcome::Wrong);
    }

    #[test]
    fn the_section_in_docs_stability_is_up_to_date() {
        update(root(), true).unwrap();
    }

    #[test]
    fn splice_replaces_the_section_and_keeps_the_rest() {
        let doc = format!("# T\n\n## 7. Figures\n\nf\n\n{HEADING}\n\nold\n\n## 9. Later\n\nz\n");
        let out = splice(&doc, &format!("{HEADING}\n\nnew\n"));
        assert!(out.contains("new") && !out.contains("old"), "{out}");
        assert!(
            out.contains("## 9. Later\n\nz\n") && out.contains("## 7. Figures"),
            "{out}"
        );
        assert_eq!(splice(&out, &format!("{HEADING}\n\nnew\n")), out);
        let appended = splice("# T\n", &format!("{HEADING}\n\nnew\n"));
        assert_eq!(appended, format!("# T\n\n{HEADING}\n\nnew\n"));
    }
}
