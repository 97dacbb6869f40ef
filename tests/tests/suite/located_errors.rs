//! Data-driven: every model in `tests/cases/err/` is rejected with an error whose message
//! contains the `// expect:` text and whose location points at the `// at:` token, rendered
//! as `FILE:LINE:COL` for files (what `bgsim check` prints).

use bgdsl_codegen::diagnostic::{SourceFile, Span};

#[test]
fn every_bad_model_gets_a_located_error() {
    let mut dir: Vec<_> = std::fs::read_dir("cases/err")
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dir.sort();
    assert!(dir.len() >= 10, "the error cases are there");
    for path in dir {
        let text = std::fs::read_to_string(&path).unwrap();
        let header = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(key))
                .map(str::trim)
                .unwrap_or_else(|| panic!("{path:?} lacks `{key}`"))
        };
        let (expect, at) = (header("// expect:"), header("// at:"));
        let errors = match bgdsl_codegen::compile_text(&text) {
            Ok(_) => panic!("{path:?} compiled but should fail with `{expect}`"),
            Err(d) => d,
        };
        let file = SourceFile::new(path.display().to_string(), text.clone());
        let rendered = file.render(&errors);
        let hit = errors
            .errors
            .iter()
            .find(|e| e.message.contains(expect))
            .unwrap_or_else(|| panic!("{path:?}: no error mentions `{expect}`:\n{rendered}"));
        let Span::Text { lo, hi } = hit.span else {
            panic!("{path:?}: a text error has a text span")
        };
        assert!(
            text[lo..].starts_with(at) || text[lo..hi].contains(at),
            "{path:?}: error `{}` points at `{}`, expected `{at}`",
            hit.message,
            &text[lo..hi.max(lo + 1).min(text.len())]
        );
        let (line, col) = file.line_col(lo);
        assert!(
            rendered.contains(&format!("{}:{line}:{col}: ", path.display())),
            "{rendered}"
        );
    }
}
