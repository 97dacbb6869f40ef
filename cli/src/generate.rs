//! `bgsim check` and `bgsim generate`: the compiler's front end and emitter on a file.
//!
//! `generate` has two modes, write and `--check`, over one function that produces the bytes
//! (`bgdsl_codegen::generate_source`); write mode leaves OUT untouched when its bytes are
//! already right, so build tools see no change.

use bgdsl_codegen::emit::count_ops;

use crate::{Failure, GenerateArgs};

/// `bgsim check FILE`.
pub fn check(file: &str) -> Result<(), Failure> {
    let text = crate::read_model(file)?;
    let c = crate::compile(file, &text)?;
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
pub fn command_line(file: &str, out: &str) -> String {
    format!("bgsim generate {file} -o {out}")
}

/// `bgsim generate FILE -o OUT [--check] [--stats]`.
pub fn run(args: &GenerateArgs) -> Result<(), Failure> {
    let file = args.file.as_str();
    let out = args.out.as_str();
    let text = crate::read_model(file)?;
    let source =
        bgdsl_codegen::generate_source(file, &text, &command_line(file, out)).map_err(|d| {
            Failure(bgdsl_codegen::diagnostic::SourceFile::new(file, text.as_str()).render(&d))
        })?;
    if args.stats {
        let c = crate::compile(file, &text)?;
        print!("{}", stats_table(&c));
    }
    let current = std::fs::read(out).ok();
    let up_to_date = current.as_deref() == Some(source.as_bytes());
    if args.check {
        if up_to_date {
            println!("{out}: up to date");
            return Ok(());
        }
        let why = if current.is_none() {
            "is missing"
        } else {
            "differs from the generated code"
        };
        return Err(Failure(format!(
            "{out}: error: {why}; regenerate with `{}`",
            command_line(file, out)
        )));
    }
    if up_to_date {
        println!("{out}: unchanged");
    } else {
        std::fs::write(out, source.as_bytes())
            .map_err(|e| Failure(format!("{out}: error: cannot write: {e}")))?;
        println!("{out}: written");
    }
    Ok(())
}

/// Per scene: states, inputs, Jacobian nonzeros and the derivative's operation counts, as an
/// aligned table with a header line.
pub fn stats_table(c: &bgdsl_codegen::Compiled) -> String {
    let w = c
        .scenes
        .iter()
        .map(|s| s.scene.len())
        .max()
        .unwrap_or(0)
        .max(5);
    let mut t = format!(
        "{:<w$} {:>6} {:>6} {:>7} {:>5} {:>5} {:>5} {:>5}\n",
        "scene", "states", "inputs", "jac_nnz", "add", "sub", "mul", "div"
    );
    for s in &c.scenes {
        let ops = count_ops(&s.dag, &s.derivative);
        t.push_str(&format!(
            "{:<w$} {:>6} {:>6} {:>7} {:>5} {:>5} {:>5} {:>5}\n",
            s.scene,
            s.states.len(),
            s.inputs.len(),
            s.jacobian.len(),
            ops.add,
            ops.sub,
            ops.mul,
            ops.div
        ));
    }
    t
}
