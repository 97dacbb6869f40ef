//! `bgsim`: the command-line front end of bgdsl (CONVENTIONS §5).
//!
//! Each subcommand lives in its own module; this file holds only the argument definitions
//! (clap derive) and the dispatch. `paper` and `report` are thin wrappers over the study
//! writers of `bgdsl_studies`, which also hold the simulators compiled in (`engines`) and the
//! simulation core `simulate` shares (`run`, `output`). Every failure is a [`Failure`]: a message that already
//! names its place (`FILE:LINE:COL: error: ...` for model errors, `FILE: error: ...` for
//! file-level ones) and is printed to stderr with exit status 1. Nothing panics on bad input.

mod contact;
mod dot;
mod fmu;
mod generate;
mod input;
mod interrupt;
mod linearize;
mod paper;
mod report;
mod simulate;
mod statics;
mod strain;

use std::path::PathBuf;
use std::process::ExitCode;

use bgdsl::integrate::Method;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Parser, Subcommand, ValueEnum};

/// A failed command: the message to print (without a trailing newline).
pub use bgdsl_studies::Failure;

pub type CliResult = Result<(), Failure>;

#[derive(Parser, Debug)]
#[command(
    name = "bgsim",
    version,
    about = "Simulate, check and compile bgdsl bond-graph models",
    long_about = "Simulate, check and compile bgdsl bond-graph models.\n\n\
        Model errors are printed as FILE:LINE:COL: error: message (1-based, FILE as typed); \
        every failure exits with status 1."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate one scene of a model and write its outputs as CSV.
    Simulate(SimulateArgs),
    /// List the integration methods, one a line.
    Methods,
    /// Check a model file: each error as FILE:LINE:COL: message, exit status 1 on error.
    Check {
        /// The model file (.bg).
        file: String,
    },
    /// Write the generated Rust simulator of a model file (or check that it is up to date).
    Generate(GenerateArgs),
    /// Print the bond graph as Graphviz DOT, with bond numbers and causal strokes.
    Dot {
        /// The model file (.bg).
        file: String,
        /// Scene whose name labels the graph; optional when the model has at most one scene.
        #[arg(long)]
        scene: Option<String>,
    },
    /// State-space model A, B, C, D of a scene at a point, with poles, ranks and DC gain.
    Linearize(linearize::Args),
    Static(statics::Args),
    Contact(contact::Args),
    /// Export a scene as an FMI 2.0 FMU (co-simulation and/or model exchange).
    Fmu(fmu::Args),
    /// Simulate the paper's five fingertip cases into CSV files.
    Paper {
        /// Directory for the CSV files (created when missing).
        #[arg(long)]
        out: PathBuf,
    },
    /// Work-precision report: error against run time of every method on both engines.
    #[command(
        long_about = "Work-precision report: every method that applies, on both \
        engines (generated and run-time twin), over a sweep of tolerances or steps, on the \
        paper's five fingertip scenes and two textbook models; errors against an independent \
        reference (matrix exponential for linear scenes, radau5 at rtol 1e-13 otherwise); the \
        fingertip also generated in f32. Then the stability study on stiff and extreme scenes.\n\n\
        Writes DIR/work_precision.csv, DIR/work_precision.md and a log-log figure per scene \
        (PNG and SVG), then the `## Work-precision` section of docs/PERFORMANCE.md, \
        docs/figures/work_precision_case1.png, docs/STABILITY.md and its figures. The \
        derivative micro-benchmarks (criterion) and the scaling and peer runs have their own \
        commands in docs/PERFORMANCE.md. Takes a few minutes."
    )]
    Report {
        /// Directory for the report (created when missing).
        #[arg(long)]
        out: PathBuf,
        /// Regenerate into a temporary directory and exit with status 1 when the
        /// `## Work-precision` section of docs/PERFORMANCE.md differs. Timings differ from run
        /// to run, so only the non-timing columns are compared: the scenes, each table row's
        /// method and parameter, and its error rounded to one significant digit. Writes
        /// nothing.
        #[arg(long)]
        check: bool,
        /// A reduced configuration for tests (one scene, two tolerances, three runs); writes
        /// only DIR.
        #[arg(long, hide = true)]
        quick: bool,
        /// Only run the extreme cases of issue 15 and rewrite the `## 8. Extreme cases`
        /// section of docs/STABILITY.md (with --check: exit with status 1 when it differs);
        /// deterministic and under a second. DIR is not written.
        #[arg(long)]
        extremes: bool,
    },
}

/// Which simulator evaluates the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Engine {
    /// The straight-line simulator compiled into bgsim (FILE's content hash must match).
    Generated,
    /// The run-time twin: FILE is loaded, assembled and interpreted.
    Runtime,
}

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// The model file (.bg).
    pub file: String,
    /// Scene to simulate; optional when the model has at most one scene.
    #[arg(long)]
    pub scene: Option<String>,
    /// Engine [default: generated when compiled into bgsim with a matching content hash,
    /// else runtime]. The engine that ran is stated on stderr.
    #[arg(long, value_enum)]
    pub engine: Option<Engine>,
    /// Integration method (`bgsim methods` lists them).
    #[arg(long, default_value = "rodas4", value_parser = method_parser())]
    pub method: Method,
    /// End time in seconds [default: the scene's horizon, else 10].
    #[arg(long, value_name = "T", allow_hyphen_values = true, value_parser = positive)]
    pub t_end: Option<f64>,
    /// Output interval H in seconds: rows at t = k H for k = 0..=round(T/H); refused when
    /// the last row would be past T [default: the scene's sample, else T/100].
    #[arg(long, value_name = "H", allow_hyphen_values = true, value_parser = positive)]
    pub dt_out: Option<f64>,
    /// Step of fixed-step methods in seconds [default: the output interval].
    #[arg(long, value_name = "STEP", allow_hyphen_values = true, value_parser = positive)]
    pub dt: Option<f64>,
    /// Largest step in seconds, for every method: adaptive methods never step further,
    /// fixed-step methods take min(--dt, H_MAX) [default: no limit but the horizon].
    #[arg(long, value_name = "H_MAX", allow_hyphen_values = true, value_parser = positive)]
    pub h_max: Option<f64>,
    /// Relative tolerance of adaptive methods, 1e-14 <= R < 1 [default: 1e-6].
    #[arg(long, value_name = "R", allow_hyphen_values = true, value_parser = rtol)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of adaptive methods, the same for every state [default: per state,
    /// rtol * max(m_i, 1e-3 * M_kind, 1e-12), where m_i is the largest |x_i| seen at the
    /// output times of a coarse pilot run (rodas4, rtol 1e-3) or at t = 0, and M_kind the
    /// largest m_j among states of the same kind (displacements or momenta)].
    #[arg(long, value_name = "A", allow_hyphen_values = true, value_parser = non_negative)]
    pub atol: Option<f64>,
    /// Output CSV file: a header `t,OUTPUT,...` then one row per output time. Written whole
    /// on success; a failed or interrupted run leaves it untouched (its rows, if any, go to
    /// OUT.partial).
    #[arg(long, value_name = "OUT")]
    pub csv: PathBuf,
    /// Values for the scene's `input` sources, repeatable: NAME=EXPR (an expression of t in
    /// the model language, e.g. `F=2*step(0.5)`), or a CSV file with a header `t,NAME,...`
    /// (linear between rows; held with --input-hold).
    #[arg(long, value_name = "NAME=EXPR|FILE.csv", allow_hyphen_values = true)]
    pub input: Vec<String>,
    /// Hold each input CSV row's values until the next row (zero-order hold) instead of
    /// interpolating linearly.
    #[arg(long)]
    pub input_hold: bool,
    /// Most rows the CSV may have; a longer grid is refused before the run.
    #[arg(long, value_name = "N", default_value_t = simulate::MAX_ROWS)]
    pub max_rows: u64,
    /// Most steps (accepted and rejected) an adaptive method may take before it stops with
    /// an error; `trbdf2` at a tight rtol needs more than the default (docs/INTEGRATORS.md).
    #[arg(long, value_name = "N", default_value_t = bgdsl::integrate::Options::DEFAULT.max_steps)]
    pub max_steps: usize,
}

#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// The model file (.bg).
    pub file: String,
    /// The Rust file to write (written only when its bytes change); `-` or no -o writes the
    /// code to stdout. Messages go to stderr.
    #[arg(short = 'o', long = "out", value_name = "OUT.rs")]
    pub out: Option<String>,
    /// Do not write: exit with status 1 when OUT differs from what would be generated.
    #[arg(long)]
    pub check: bool,
    /// Print per scene: states, inputs, Jacobian nonzeros and the derivative's operations.
    #[arg(long)]
    pub stats: bool,
    /// Linear scenes with more Jacobian nonzeros than this are emitted as loops over constant
    /// sparse tables instead of straight-line code [default: 4096].
    #[arg(long, value_name = "NNZ")]
    pub table_threshold: Option<usize>,
    /// The derivative's form: `auto` (chosen per scene by a cost model; `--stats` says which
    /// and why), or forced: `straight` (straight-line code), `dense` (a column-major product,
    /// linear scenes up to 64 states) or `tables` (stencil tables, linear scenes).
    #[arg(long, value_name = "FORM", default_value = "auto", value_parser = ["auto", "straight", "dense", "tables", "blocks"])]
    pub form: String,
    /// The floating-point type of the generated scenes: `f64`, or `f32` for small targets
    /// (the scenes then implement `System<f32>` for `bgdsl::fixed` and `System<f64>`).
    #[arg(long, value_name = "TYPE", default_value = "f64", value_parser = ["f64", "f32"])]
    pub precision: String,
}

fn method_parser() -> impl TypedValueParser<Value = Method> {
    PossibleValuesParser::new(Method::ALL.map(Method::name))
        .try_map(|s| s.parse::<Method>().map_err(|e| e.to_string()))
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        Ok(v) => Err(format!(
            "{v} is not allowed: the value must be positive and finite"
        )),
        Err(e) => Err(e.to_string()),
    }
}

fn rtol(s: &str) -> Result<f64, String> {
    let v = s.parse::<f64>().map_err(|e| e.to_string())?;
    simulate::check_rtol(v)?;
    Ok(v)
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v >= 0.0 && v.is_finite() => Ok(v),
        Ok(v) => Err(format!(
            "{v} is not allowed: the value must be non-negative and finite"
        )),
        Err(e) => Err(e.to_string()),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Methods => {
            for m in Method::ALL {
                println!("{}", m.name());
            }
            Ok(())
        }
        Command::Check { file } => generate::check(&file),
        Command::Generate(args) => generate::run(&args),
        Command::Dot { file, scene } => dot::run(&file, scene.as_deref()),
        Command::Linearize(args) => linearize::run(&args),
        Command::Static(args) => statics::run(&args),
        Command::Contact(args) => contact::run(&args),
        Command::Fmu(args) => fmu::run(&args),
        Command::Paper { out } => paper::run(&out),
        Command::Report {
            out,
            check,
            quick,
            extremes,
        } => report::run(&out, check, quick, extremes),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure(msg)) => {
            eprintln!("{}", msg.trim_end());
            if interrupt::requested() {
                // The shell's convention for a run ended by SIGINT.
                ExitCode::from(130)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// Reads a model file; the error names the file as typed. A file that is not UTF-8 is refused
/// at its first invalid byte, as `FILE:LINE:COL` (the column counts the characters before it).
pub fn read_model(file: &str) -> Result<String, Failure> {
    let bytes = std::fs::read(file)
        .map_err(|e| Failure(format!("{file}: error: cannot read the model file: {e}")))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let valid = String::from_utf8_lossy(&bytes[..at]);
        let (line, col) = bgdsl_codegen::diagnostic::SourceFile::new(file, valid).line_col(at);
        Failure(format!(
            "{file}:{line}:{col}: error: invalid UTF-8: byte 0x{:02x} at byte offset {at}; \
             model files are UTF-8 text (re-save the file as UTF-8)",
            bytes[at]
        ))
    })
}

/// Compiles a model text; errors rendered as `FILE:LINE:COL: error: message`.
pub fn compile(file: &str, text: &str) -> Result<bgdsl_codegen::Compiled, Failure> {
    bgdsl_codegen::compile_text(text)
        .map_err(|d| Failure(bgdsl_codegen::diagnostic::SourceFile::new(file, text).render(&d)))
}

/// Loads a model text on the run-time twin (errors rendered as `FILE:LINE:COL: error:
/// message`) and picks its scene ([`choose_scene`]): the model, the scene's name, the scene.
pub fn twin_scene(
    file: &str,
    text: &str,
    wanted: Option<&str>,
) -> Result<(bgdsl_runtime::RuntimeModel, String, bgdsl_runtime::Scene), Failure> {
    let rt = bgdsl_runtime::RuntimeModel::from_text(text)
        .map_err(|d| Failure(bgdsl_codegen::diagnostic::SourceFile::new(file, text).render(&d)))?;
    let names = rt.scene_names();
    let scene = choose_scene(file, rt.name(), &names, wanted)?.to_string();
    let sc = rt
        .scene(&scene)
        .ok_or_else(|| Failure(format!("{file}: error: no scene `{scene}`")))?;
    Ok((rt, scene, sc))
}

/// Picks a scene name: `wanted` if given and present, else the only one.
pub fn choose_scene<'a>(
    file: &str,
    model: &str,
    names: &[&'a str],
    wanted: Option<&str>,
) -> Result<&'a str, Failure> {
    let list = names.join(", ");
    match wanted {
        Some(w) => names.iter().copied().find(|n| *n == w).ok_or_else(|| {
            Failure(format!(
                "{file}: error: model `{model}` has no scene `{w}`; its scenes: {list}"
            ))
        }),
        None => match names {
            [one] => Ok(one),
            [] => Err(Failure(format!(
                "{file}: error: model `{model}` has no scenes"
            ))),
            _ => Err(Failure(format!(
                "{file}: error: model `{model}` has {} scenes; choose one with --scene: {list}",
                names.len()
            ))),
        },
    }
}
