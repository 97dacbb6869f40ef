//! Development helper: prints the causal dump and the generated source of a model file.
fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: gen FILE.bg");
        std::process::exit(2);
    };
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let t0 = std::time::Instant::now();
    match bgdsl_codegen::generate_source(&path, &text, "gen") {
        Ok(src) => {
            eprintln!("generated in {:.2?}", t0.elapsed());
            println!("{src}");
        }
        Err(d) => {
            eprint!(
                "{}",
                bgdsl_codegen::diagnostic::SourceFile::new(path, text).render(&d)
            );
            std::process::exit(1);
        }
    }
}
