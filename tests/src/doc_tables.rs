//! The measured tables of docs/INTEGRATORS.md come from the tests that measure them. Each sits
//! between `<!-- table: NAME -->` and `<!-- end table -->`. A test renders the table (header
//! and rows) and [`check`] compares it with the document, failing with the lines that differ;
//! with `BGDSL_UPDATE_DOCS=1` in the environment it writes them in instead, whole or not at
//! all, through the one doc writer of the studies (`bgdsl_studies::doc`).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use bgdsl_studies::doc::{self as writer, Block, Missing};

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

/// Compares table `name` of `doc` (relative to the workspace root) with `rows` (its header,
/// separator and rows), or writes `rows` in when [`UPDATE`] is set; through the studies' one
/// doc writer (`bgdsl_studies::doc`: the block between the markers, written atomically).
pub fn check(doc: &str, name: &str, rows: &[String]) -> Result<(), String> {
    let _one_at_a_time = DOC.lock().unwrap_or_else(|e| e.into_inner());
    let path = doc_path(doc);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{doc}: {e}"))?;
    let start = format!("<!-- table: {name} -->");
    let block = Block::Between(&start, "<!-- end table -->");
    let current = writer::current(&text, &block)
        .map_err(|e| format!("{doc}: table `{name}`: {e}"))?
        .ok_or_else(|| format!("{doc}: no `{start}` marker"))?;
    let measured: String = rows.iter().map(|r| format!("{r}\n")).collect();
    if current == measured {
        return Ok(());
    }
    if std::env::var_os(UPDATE).is_some() {
        let new = writer::splice(&text, &block, &measured, Missing::End)
            .map_err(|e| format!("{doc}: {e}"))?;
        return writer::write(&path, &new).map_err(|e| format!("{doc}: {e}"));
    }
    Err(format!(
        "{doc}: table `{name}` differs from what the test measures (- in the file, + measured):\n\
         {}rerun the test with {UPDATE}=1 to write the measured rows",
        writer::diff_lines(current, &measured)
    ))
}
