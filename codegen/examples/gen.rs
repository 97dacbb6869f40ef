fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    match bgdsl_codegen::compile_text(&text) {
        Ok(c) => println!("{}", c.causal_dump()),
        Err(d) => {
            eprintln!(
                "{}",
                bgdsl_codegen::diagnostic::SourceFile::new(path.clone(), text.clone()).render(&d)
            );
            return;
        }
    }
    println!(
        "{}",
        bgdsl_codegen::generate_source(&path, &text, "gen").unwrap()
    );
}
