//! The one writer of generated blocks in docs/*.md: find the block between its markers,
//! replace it, and write the document whole or not at all (a temporary file beside it, then a
//! rename: [`crate::output::AtomicFile`]), or, in check mode, compare instead of writing.
//!
//! A block is either a level-2 section, from its heading line to the next `## ` line
//! ([`Block::Section`]: the `## Work-precision` section of docs/PERFORMANCE.md, the extreme
//! cases of docs/STABILITY.md), or the lines between two marker lines, markers kept
//! ([`Block::Between`]: the measured tables of docs/INTEGRATORS.md, written by the tests).
//! The whole-file documents (docs/STABILITY.md's study) go through [`write`] too.

use std::path::Path;

/// Where a generated block sits in a document.
#[derive(Clone, Copy, Debug)]
pub enum Block<'a> {
    /// The section whose heading line is this (`## ...`): from that line up to the next line
    /// that starts with `## `, or the end of the document.
    Section(&'a str),
    /// The lines strictly between the line `begin` and the next line `end` (each compared
    /// with surrounding whitespace trimmed); the marker lines stay.
    Between(&'a str, &'a str),
}

/// Where [`splice`] puts a [`Block::Section`] that the document lacks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Missing {
    /// After the title and its introduction: before the first `## ` line (or at the end).
    Top,
    /// After everything, one blank line apart.
    End,
}

/// The lines of `text` with their byte offsets: (start, start of the next line, the line
/// without its line ending).
fn lines(text: &str) -> impl Iterator<Item = (usize, usize, &str)> {
    let mut offset = 0;
    text.split_inclusive('\n').map(move |l| {
        let at = offset;
        offset += l.len();
        (at, offset, l.trim_end_matches(['\n', '\r']))
    })
}

impl Block<'_> {
    /// The byte range of the block in `text`: for a section, its heading line up to the next
    /// section; for markers, the lines between them. `None` when the block is not there; an
    /// error when a begin marker has no end marker after it.
    pub fn range(&self, text: &str) -> Result<Option<(usize, usize)>, String> {
        match *self {
            Block::Section(heading) => {
                let mut start = None;
                for (at, _, line) in lines(text) {
                    if start.is_none() && line.trim_end() == heading {
                        start = Some(at);
                    } else if start.is_some() && line.starts_with("## ") {
                        return Ok(start.map(|s| (s, at)));
                    }
                }
                Ok(start.map(|s| (s, text.len())))
            }
            Block::Between(begin, end) => {
                let mut all = lines(text);
                let Some((_, first, _)) = all.find(|(_, _, l)| l.trim() == begin) else {
                    return Ok(None);
                };
                match all.find(|(_, _, l)| l.trim() == end) {
                    Some((stop, _, _)) => Ok(Some((first, stop))),
                    None => Err(format!("no `{end}` after the `{begin}` marker")),
                }
            }
        }
    }

    /// What is missing, for messages: the heading or the begin marker.
    pub fn name(&self) -> &str {
        match *self {
            Block::Section(heading) => heading,
            Block::Between(begin, _) => begin,
        }
    }
}

/// The text of the block in `text` (see [`Block::range`]).
pub fn current<'t>(text: &'t str, block: &Block<'_>) -> Result<Option<&'t str>, String> {
    Ok(block.range(text)?.map(|(a, b)| &text[a..b]))
}

/// `text` with the block replaced by `content`. A section's content is its heading and body;
/// it ends with one newline and, when another section follows, one blank line. A marked
/// block's content is its lines, each ending with a newline. A missing section goes where
/// `missing` says; a missing marked block is an error naming its marker.
pub fn splice(
    text: &str,
    block: &Block<'_>,
    content: &str,
    missing: Missing,
) -> Result<String, String> {
    match *block {
        Block::Section(heading) => Ok(splice_section(text, heading, content, missing)),
        Block::Between(begin, _) => match block.range(text)? {
            Some((a, b)) => Ok(format!("{}{content}{}", &text[..a], &text[b..])),
            None => Err(format!("no `{begin}` marker")),
        },
    }
}

/// [`splice`] for a [`Block::Section`], which cannot fail.
pub fn splice_section(text: &str, heading: &str, content: &str, missing: Missing) -> String {
    let section = format!("{}\n", content.trim_end());
    let mut start = None;
    let mut found = None;
    for (at, _, line) in lines(text) {
        if start.is_none() && line.trim_end() == heading {
            start = Some(at);
        } else if let Some(s) = start
            && line.starts_with("## ")
        {
            found = Some((s, at));
            break;
        }
    }
    match found.or(start.map(|s| (s, text.len()))) {
        Some((a, b)) => {
            let rest = &text[b..];
            let sep = if rest.is_empty() { "" } else { "\n" };
            format!("{}{section}{sep}{rest}", &text[..a])
        }
        None if missing == Missing::End || text.trim().is_empty() => {
            let head = text.trim_end();
            let sep = if head.is_empty() { "" } else { "\n\n" };
            format!("{head}{sep}{section}")
        }
        None => {
            let at = lines(text)
                .find(|(_, _, l)| l.starts_with("## "))
                .map_or(text.len(), |(at, _, _)| at);
            let head = &text[..at];
            let head_sep = if head.ends_with("\n\n") {
                ""
            } else if head.ends_with('\n') {
                "\n"
            } else {
                "\n\n"
            };
            let tail = &text[at..];
            let tail_sep = if tail.is_empty() { "" } else { "\n" };
            format!("{head}{head_sep}{section}{tail_sep}{tail}")
        }
    }
}

/// Writes `text` to `path` whole or not at all: a temporary file beside it, renamed over it.
/// The error names the path.
pub fn write(path: &Path, text: &str) -> Result<(), String> {
    crate::output::write_text(path, text).map_err(|e| e.0)
}

/// What [`update`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Updated {
    /// The document already held this block.
    Unchanged,
    /// The block was written in.
    Written,
}

/// Splices `content` into the document at `path` (read right before, since others edit other
/// blocks) and writes it when it changed; with `check`, writes nothing and fails, naming the
/// lines that differ (`-` in the file, `+` fresh), when it would change. A missing document
/// counts as empty when writing a section.
pub fn update(
    path: &Path,
    block: &Block<'_>,
    content: &str,
    missing: Missing,
    check: bool,
) -> Result<Updated, String> {
    let shown = path.display();
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && !check => String::new(),
        Err(e) => return Err(format!("{shown}: error: cannot read: {e}")),
    };
    let new = splice(&text, block, content, missing).map_err(|e| format!("{shown}: error: {e}"))?;
    if new == text {
        return Ok(Updated::Unchanged);
    }
    if check {
        let old = current(&text, block)?.unwrap_or("");
        let fresh = current(&new, block)?.unwrap_or("");
        return Err(format!(
            "{shown}: error: `{}` differs from a fresh run (- in the file, + fresh):\n{}",
            block.name(),
            diff_lines(old, fresh)
        ));
    }
    write(path, &new)?;
    Ok(Updated::Written)
}

/// The lines of `old` missing from `new` (`- line`) and of `new` missing from `old`
/// (`+ line`), each counted with its multiplicity; "(the same lines in another order)" when
/// both hold the same lines.
pub fn diff_lines(old: &str, new: &str) -> String {
    use std::collections::BTreeMap;
    let count = |t: &str| {
        let mut m: BTreeMap<String, usize> = BTreeMap::new();
        for l in t.lines() {
            *m.entry(l.to_string()).or_insert(0) += 1;
        }
        m
    };
    let (o, n) = (count(old), count(new));
    let mut out = String::new();
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for l in old.lines() {
        let k = seen.entry(l).or_insert(0);
        *k += 1;
        if *k > n.get(l).copied().unwrap_or(0) {
            out.push_str(&format!("  - {l}\n"));
        }
    }
    seen.clear();
    for l in new.lines() {
        let k = seen.entry(l).or_insert(0);
        *k += 1;
        if *k > o.get(l).copied().unwrap_or(0) {
            out.push_str(&format!("  + {l}\n"));
        }
    }
    if out.is_empty() {
        out.push_str("  (the same lines in another order)\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str =
        "# Title\n\nIntro.\n\n## A\n\nold a\n\n## B\n\n<!-- t -->\n| x |\n<!-- end -->\nb\n";

    #[test]
    fn a_section_is_replaced_up_to_the_next_heading() {
        let new = splice(
            DOC,
            &Block::Section("## A"),
            "## A\n\nnew a\n\n\n",
            Missing::End,
        )
        .unwrap();
        assert_eq!(new, DOC.replace("old a", "new a"));
        // The last section runs to the end.
        let new = splice(DOC, &Block::Section("## B"), "## B\n\nnone", Missing::End).unwrap();
        assert_eq!(new, "# Title\n\nIntro.\n\n## A\n\nold a\n\n## B\n\nnone\n");
    }

    #[test]
    fn a_missing_section_goes_to_the_top_or_the_end() {
        let top = splice(DOC, &Block::Section("## Z"), "## Z\n\nz\n", Missing::Top).unwrap();
        assert_eq!(top, DOC.replace("## A\n", "## Z\n\nz\n\n## A\n"));
        let end = splice(DOC, &Block::Section("## Z"), "## Z\n\nz\n", Missing::End).unwrap();
        assert_eq!(end, format!("{}\n\n## Z\n\nz\n", DOC.trim_end()));
        let empty = splice("", &Block::Section("## Z"), "## Z\n", Missing::Top).unwrap();
        assert_eq!(empty, "## Z\n");
    }

    #[test]
    fn a_marked_block_keeps_its_markers_and_a_missing_end_is_named() {
        let b = Block::Between("<!-- t -->", "<!-- end -->");
        assert_eq!(current(DOC, &b).unwrap(), Some("| x |\n"));
        let new = splice(DOC, &b, "| y |\n| z |\n", Missing::End).unwrap();
        assert_eq!(new, DOC.replace("| x |\n", "| y |\n| z |\n"));
        let e = splice("<!-- t -->\n| x |\n", &b, "", Missing::End).unwrap_err();
        assert!(e.contains("<!-- end -->"), "{e}");
        let e = splice("no markers\n", &b, "", Missing::End).unwrap_err();
        assert!(e.contains("<!-- t -->"), "{e}");
    }

    #[test]
    fn update_writes_atomically_and_check_names_the_lines_that_differ() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("D.md");
        std::fs::write(&path, DOC).unwrap();
        let b = Block::Section("## A");
        let same = "## A\n\nold a\n";
        assert_eq!(
            update(&path, &b, same, Missing::End, true),
            Ok(Updated::Unchanged)
        );
        let e = update(&path, &b, "## A\n\nnew a\n", Missing::End, true).unwrap_err();
        assert!(e.contains("  - old a\n  + new a\n"), "{e}");
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            DOC,
            "check writes nothing"
        );
        assert_eq!(
            update(&path, &b, "## A\n\nnew a\n", Missing::End, false),
            Ok(Updated::Written)
        );
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            DOC.replace("old a", "new a")
        );
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "no temporary file left");
    }

    #[test]
    fn the_line_diff_counts_repeated_lines() {
        assert_eq!(diff_lines("a\na\nb\n", "a\nb\nc\n"), "  - a\n  + c\n");
        assert_eq!(
            diff_lines("a\nb\n", "b\na\n"),
            "  (the same lines in another order)\n"
        );
    }
}
