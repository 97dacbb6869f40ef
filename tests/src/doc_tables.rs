//! The measured tables of docs/INTEGRATORS.md come from the tests that measure them. Each sits
//! between `<!-- table: NAME -->` and `<!-- end table -->`. A test renders the table (header
//! and rows) and [`check`] compares it with the document, failing with the lines that differ;
//! with `BGDSL_UPDATE_DOCS=1` in the environment it writes them in instead.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Tests of one binary run in parallel threads; one document is rewritten by one at a time.
static DOC: Mutex<()> = Mutex::new(());

/// The environment variable that makes [`check`] rewrite the tables.
pub const UPDATE: &str = "BGDSL_UPDATE_DOCS";

/// `doc` relative to the workspace root.
pub fn doc_path(doc: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .join(doc)
}

/// The line range of table `name` in `lines`: between its marker and the end marker.
fn table_range(lines: &[&str], name: &str) -> Result<(usize, usize), String> {
    let start = format!("<!-- table: {name} -->");
    let begin = lines
        .iter()
        .position(|l| l.trim() == start)
        .ok_or_else(|| format!("no `{start}` marker"))?;
    let end = lines[begin..]
        .iter()
        .position(|l| l.trim() == "<!-- end table -->")
        .map(|k| begin + k)
        .ok_or_else(|| format!("table `{name}`: no `<!-- end table -->` after its marker"))?;
    Ok((begin + 1, end))
}

/// Compares table `name` of `doc` (relative to the workspace root) with `rows` (its header,
/// separator and rows), or writes `rows` in when [`UPDATE`] is set.
pub fn check(doc: &str, name: &str, rows: &[String]) -> Result<(), String> {
    let _one_at_a_time = DOC.lock().unwrap_or_else(|e| e.into_inner());
    let path = doc_path(doc);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{doc}: {e}"))?;
    let lines: Vec<&str> = text.lines().collect();
    let (first, end) = table_range(&lines, name).map_err(|e| format!("{doc}: {e}"))?;
    let current = &lines[first..end];
    if current.len() == rows.len() && current.iter().zip(rows).all(|(a, b)| a == b) {
        return Ok(());
    }
    if std::env::var_os(UPDATE).is_some() {
        let mut out: Vec<&str> = lines[..first].to_vec();
        out.extend(rows.iter().map(String::as_str));
        out.extend(&lines[end..]);
        let mut new = out.join("\n");
        new.push('\n');
        // Whole or not at all: a temporary file beside the document, then a rename.
        let tmp = path.with_extension("md.tmp");
        return std::fs::write(&tmp, new)
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|e| format!("{doc}: {e}"));
    }
    let mut diff = String::new();
    for r in current.iter().filter(|r| !rows.iter().any(|x| x == *r)) {
        diff.push_str(&format!("- {r}\n"));
    }
    for r in rows.iter().filter(|r| !current.contains(&r.as_str())) {
        diff.push_str(&format!("+ {r}\n"));
    }
    Err(format!(
        "{doc}: table `{name}` differs from what the test measures (- in the file, + measured):\n\
         {diff}rerun the test with {UPDATE}=1 to write the measured rows"
    ))
}
