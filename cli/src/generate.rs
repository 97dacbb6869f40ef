//! `bgsim check` and `bgsim generate`: the compiler's front end and emitter on a file.
//!
//! `generate` has two modes, write and `--check`, over one function that produces the bytes
//! (`bgdsl_codegen::generate_source`); write mode leaves OUT untouched when its bytes are
//! already right, so build tools see no change.

use bgdsl_codegen::emit::{EmitOptions, Form, Precision, derivative_ops};

use std::io::Write;

use crate::{Failure, GenerateArgs};
use bgdsl_studies::output::{AtomicFile, same_file};

/// `bgsim check FILE`: the diagnostics are the command's output, so they go to stdout (one
/// `FILE:LINE:COL: error: message` a line); the exit status says whether there were any.
pub fn check(file: &str) -> Result<(), Failure> {
    let text = crate::read_model(file)?;
    let c = match bgdsl_codegen::compile_text(&text) {
        Ok(c) => c,
        Err(d) => {
            print!(
                "{}",
                bgdsl_codegen::diagnostic::SourceFile::new(file, text.as_str()).render(&d)
            );
            let n = d.errors.len();
            return Err(Failure(format!(
                "{file}: {n} error{}",
                if n == 1 { "" } else { "s" }
            )));
        }
    };
    // Warnings are printed like errors but do not fail the check.
    print!(
        "{}",
        bgdsl_codegen::diagnostic::SourceFile::new(file, text.as_str()).render_list(&c.warnings)
    );
    println!(
        "{file}: ok: model `{}`, {} scene{} ({})",
        c.model.name,
        c.scenes.len(),
        if c.scenes.len() == 1 { "" } else { "s" },
        c.scenes
            .iter()
            .map(|s| s.scene.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// The command line written into a generated file's header.
pub fn command_line(
    file: &str,
    out: &str,
    table_threshold: Option<usize>,
    precision: Precision,
    form: Form,
) -> String {
    let mut c = format!("bgsim generate {file} -o {out}");
    if let Some(t) = table_threshold {
        c.push_str(&format!(" --table-threshold {t}"));
    }
    if form != Form::Auto {
        c.push_str(&format!(" --form {}", form.name()));
    }
    if precision != Precision::F64 {
        c.push_str(&format!(" --precision {}", precision.name()));
    }
    c
}

fn options(args: &GenerateArgs) -> EmitOptions {
    let mut o = EmitOptions::default();
    if let Some(t) = args.table_threshold {
        o.table_threshold = t;
    }
    // clap admits only the names `Precision::from_name` knows.
    o.precision = Precision::from_name(&args.precision).unwrap_or_default();
    o.form = Form::from_name(&args.form).unwrap_or_default();
    o
}

/// `bgsim generate FILE [-o OUT] [--check] [--stats]`. Without `-o`, or with `-o -`, the
/// code goes to stdout and every message to stderr. A regular OUT is replaced whole (a
/// temporary file renamed over it) and only when its bytes change; anything else (a device
/// such as /dev/stdout, a pipe) is written to directly, never read.
pub fn run(args: &GenerateArgs) -> Result<(), Failure> {
    let file = args.file.as_str();
    let out = args.out.as_deref().filter(|o| *o != "-");
    let text = crate::read_model(file)?;
    let opts = options(args);
    let command = command_line(
        file,
        out.unwrap_or("-"),
        args.table_threshold,
        opts.precision,
        opts.form,
    );
    let source =
        bgdsl_codegen::generate_source_with(file, &text, &command, &opts).map_err(|d| {
            Failure(bgdsl_codegen::diagnostic::SourceFile::new(file, text.as_str()).render(&d))
        })?;
    let stats = if args.stats {
        let c = crate::compile(file, &text)?;
        Some(stats_table(&c, &opts))
    } else {
        None
    };
    let Some(out) = out else {
        if args.check {
            return Err(Failure(
                "generate: error: --check compares with a file: name it with -o OUT.rs".into(),
            ));
        }
        // The code is stdout's content, so the table goes to stderr.
        if let Some(t) = &stats {
            eprint!("{t}");
        }
        let mut o = std::io::stdout().lock();
        return o
            .write_all(source.as_bytes())
            .and_then(|()| o.flush())
            .map_err(|e| Failure(format!("generate: error: cannot write to stdout: {e}")));
    };
    if let Some(t) = &stats {
        print!("{t}");
    }
    let path = std::path::Path::new(out);
    if same_file(path, std::path::Path::new(file)) {
        return Err(Failure(format!(
            "{out}: error: -o names the model file {file}; writing the code there would destroy \
             the model: choose another output file"
        )));
    }
    // Only a regular file is read back or replaced; a device or pipe is written to directly
    // (reading /dev/stdout when it is a pipe would wait forever).
    let regular = std::fs::metadata(path).map_or(true, |m| m.is_file());
    let current = if regular {
        std::fs::read(path).ok()
    } else {
        None
    };
    let up_to_date = current.as_deref() == Some(source.as_bytes());
    if args.check {
        if up_to_date {
            eprintln!("{out}: up to date");
            return Ok(());
        }
        let why = if !regular {
            "is not a regular file"
        } else if current.is_none() {
            "is missing"
        } else {
            "differs from the generated code"
        };
        return Err(Failure(format!(
            "{out}: error: {why}; regenerate with `{command}`"
        )));
    }
    if up_to_date {
        eprintln!("{out}: unchanged");
    } else if regular {
        let mut f = AtomicFile::create(path)?;
        f.writer()
            .write_all(source.as_bytes())
            .map_err(|e| Failure(format!("{out}: error: cannot write: {e}")))?;
        f.commit()?;
        eprintln!("{out}: written");
    } else {
        std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|mut f| f.write_all(source.as_bytes()))
            .map_err(|e| Failure(format!("{out}: error: cannot write: {e}")))?;
    }
    Ok(())
}

/// Per contact field with a pruning margin (`reach:`, docs/CONTACT.md), how many of its
/// candidates were pruned and which, after a blank line; empty without one.
fn pruned_candidates(c: &bgdsl_codegen::Compiled) -> String {
    use bgdsl_codegen::sema::model::Law;
    let Some(scene) = c.model.scenes.first() else {
        return String::new();
    };
    let mut t = String::new();
    for (i, law) in scene.laws.iter_enumerated() {
        let Law::Contact(ct) = law else { continue };
        let Some(margin) = ct.reach else { continue };
        let names: Vec<&str> = ct
            .nodes
            .iter()
            .filter(|n| n.pruned)
            .map(|n| n.label.as_str())
            .collect();
        if t.is_empty() {
            t.push_str("\ncontact candidates pruned (out of the body's reach, `reach:`):\n");
        }
        let name = &c.model.elements[i].name;
        t.push_str(&format!(
            "  {name}: {} of {} (margin {margin:?} m){}{}\n",
            names.len(),
            ct.nodes.len(),
            if names.is_empty() { "" } else { ": " },
            names.join(", ")
        ));
    }
    t
}

/// Per scene: states, inputs, Jacobian nonzeros, the derivative's form (straight-line or
/// tables) and its operation counts, as an aligned table with a header line; then, after a
/// blank line, why each derivative form was chosen (the cost model's estimates), the form of each scene's `exact_step`; then the constants a scene re-exports
/// from an earlier one; then the breakpoints of the scenes that have any (the table's rows stay
/// the lines up to the first blank one).
pub fn stats_table(c: &bgdsl_codegen::Compiled, opts: &EmitOptions) -> String {
    let w = c
        .scenes
        .iter()
        .map(|s| s.scene.len())
        .max()
        .unwrap_or(0)
        .max(5);
    let mut t = format!(
        "{:<w$} {:>6} {:>6} {:>7} {:>8} {:>5} {:>5} {:>5} {:>5}\n",
        "scene", "states", "inputs", "jac_nnz", "form", "add", "sub", "mul", "div"
    );
    for s in &c.scenes {
        let ops = derivative_ops(s, opts);
        let form = opts.derivative_form(s).form.name();
        t.push_str(&format!(
            "{:<w$} {:>6} {:>6} {:>7} {:>8} {:>5} {:>5} {:>5} {:>5}\n",
            s.scene,
            s.states.len(),
            s.inputs.len(),
            s.jacobian.len(),
            form,
            ops.add,
            ops.sub,
            ops.mul,
            ops.div
        ));
    }
    t.push_str("\nderivative form (auto: the least estimated cost; --form forces one):\n");
    for s in &c.scenes {
        let choice = opts.derivative_form(s).describe();
        t.push_str(&format!("  {}: {choice}\n", s.scene));
    }
    let exact: Vec<_> = c
        .scenes
        .iter()
        .filter_map(|s| Some((s, bgdsl_codegen::emit::exact_form(s)?)))
        .collect();
    if !exact.is_empty() {
        t.push_str("\nexact_step (x <- Phi x + Gamma_u u + gamma), the form emitted:\n");
        for (s, form) in exact {
            t.push_str(&format!("  {}: {form}\n", s.scene));
        }
    }
    let shared = bgdsl_codegen::emit::shared_constants(&c.scenes, opts);
    if !shared.is_empty() {
        t.push_str(
            "\nconstants emitted once and re-exported (same value as an earlier scene's):\n",
        );
        let mut i = 0;
        while i < shared.len() {
            let (scene, _, first) = &shared[i];
            let names: Vec<&str> = shared[i..]
                .iter()
                .take_while(|(s, _, f)| s == scene && f == first)
                .map(|(_, name, _)| name.as_str())
                .collect();
            t.push_str(&format!("  {scene}: {} (from {first})\n", names.join(", ")));
            i += names.len();
        }
    }
    t.push_str(&pruned_candidates(c));
    let timed: Vec<_> = c
        .scenes
        .iter()
        .filter(|s| !s.breakpoints.is_empty())
        .collect();
    if !timed.is_empty() {
        t.push_str("\nbreakpoints (s), where integrators end a step:\n");
        for s in timed {
            let times: Vec<String> = s.breakpoints.iter().map(|b| format!("{b:?}")).collect();
            t.push_str(&format!("  {}: {}\n", s.scene, times.join(", ")));
        }
    }
    t
}
