//! Files that bgsim and the studies write: whole or not at all, and numbers as they round-trip.
//!
//! [`AtomicFile`] writes into a temporary file in the target's folder and renames it over the
//! target only when the command succeeds, so a failed or interrupted run never leaves a
//! truncated file under the name a script reads, and never destroys an earlier good one. A run
//! that has something worth keeping after a failure moves it to `OUT.partial` instead
//! ([`AtomicFile::keep_partial`]); [`write_text`] writes a whole text that way. [`fmt_f64`] is
//! the CSV number format of docs/CLI.md.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::Failure;

/// A number as the CSV files write it: the shortest decimal that parses back to the same
/// `f64`, in plain notation for magnitudes from 1e-5 up to 1e16 (`0.05`, `3`, `209000`) and
/// with an exponent outside that range (`1e-7`, `2.5e-320`, `1.2e300`), as Rust's `{:?}`
/// prints it; integers lose the `{:?}` form's trailing `.0`, which is not needed to round-trip.
///
/// ```text
/// 0.0 -> 0    1.0 -> 1    0.1 -> 0.1    1e-7 -> 1e-7    5e-324 -> 5e-324    1e300 -> 1e300
/// ```
pub fn fmt_f64(v: f64) -> String {
    let debug = format!("{v:?}");
    if debug.contains('e') {
        debug
    } else {
        format!("{v}")
    }
}

/// A file written under a temporary name in the target's folder and renamed over the target
/// on [`AtomicFile::commit`]. Dropped without a commit, it removes the temporary file and
/// leaves the target as it was.
pub struct AtomicFile {
    target: PathBuf,
    tmp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates the temporary file next to `target`.
    pub fn create(target: &Path) -> Result<Self, Failure> {
        let shown = target.display();
        // Through a symbolic link to the file it names, so the link stays a link (and
        // `/dev/stdout` redirected to a file writes that file).
        let resolved;
        let target = match std::fs::symlink_metadata(target) {
            Ok(m) if m.file_type().is_symlink() => {
                resolved = target
                    .canonicalize()
                    .map_err(|e| Failure(format!("{shown}: error: cannot follow the link: {e}")))?;
                resolved.as_path()
            }
            _ => target,
        };
        let name = target
            .file_name()
            .ok_or_else(|| Failure(format!("{shown}: error: not a file name")))?
            .to_string_lossy()
            .into_owned();
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if target.is_dir() {
            return Err(Failure(format!(
                "{shown}: error: is a directory; name a file to write"
            )));
        }
        let pid = std::process::id();
        let mut last_err = None;
        for k in 0..100u32 {
            let tmp = dir.join(format!(".{name}.{pid}.{k}.tmp"));
            match OpenOptions::new().write(true).create_new(true).open(&tmp) {
                Ok(f) => {
                    return Ok(AtomicFile {
                        target: target.to_path_buf(),
                        tmp,
                        writer: Some(BufWriter::new(f)),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last_err = Some(e),
                Err(e) => {
                    return Err(Failure(format!(
                        "{shown}: error: cannot create a file in {}: {e}",
                        dir.display()
                    )));
                }
            }
        }
        Err(Failure(format!(
            "{shown}: error: cannot create a temporary file in {}: {}",
            dir.display(),
            last_err.map_or_else(String::new, |e| e.to_string())
        )))
    }

    /// The writer (buffered).
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        // Present until `finish` takes it, which consumes `self`.
        self.writer.as_mut().expect("AtomicFile used after finish")
    }

    fn flush_and_close(&mut self) -> std::io::Result<()> {
        if let Some(mut w) = self.writer.take() {
            w.flush()?;
            w.get_ref().sync_all()?;
        }
        Ok(())
    }

    /// Flushes the data and renames the temporary file over the target.
    pub fn commit(mut self) -> Result<(), Failure> {
        let shown = self.target.display().to_string();
        self.flush_and_close()
            .map_err(|e| Failure(format!("{shown}: error: cannot write: {e}")))?;
        copy_permissions(&self.target, &self.tmp);
        std::fs::rename(&self.tmp, &self.target)
            .map_err(|e| Failure(format!("{shown}: error: cannot replace the file: {e}")))?;
        Ok(())
    }

    /// Keeps what was written as `TARGET.partial` (replacing an older one) and leaves the
    /// target untouched; returns that path.
    pub fn keep_partial(mut self) -> Result<PathBuf, Failure> {
        let mut partial = self.target.clone().into_os_string();
        partial.push(".partial");
        let partial = PathBuf::from(partial);
        let shown = partial.display().to_string();
        self.flush_and_close()
            .map_err(|e| Failure(format!("{shown}: error: cannot write: {e}")))?;
        std::fs::rename(&self.tmp, &partial)
            .map_err(|e| Failure(format!("{shown}: error: cannot write: {e}")))?;
        Ok(partial)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.tmp.exists() {
            self.writer.take();
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `text` to `path` whole or not at all (an [`AtomicFile`]); the error names the path.
pub fn write_text(path: &Path, text: &str) -> Result<(), Failure> {
    write_bytes(path, text.as_bytes())
}

/// Writes `bytes` to `path` whole or not at all (an [`AtomicFile`]); the error names the path.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let mut f = AtomicFile::create(path)?;
    f.writer()
        .write_all(bytes)
        .map_err(|e| Failure(format!("{}: error: cannot write: {e}", path.display())))?;
    f.commit()
}

/// A replaced file keeps its permissions (the temporary file was created with the defaults).
fn copy_permissions(from: &Path, to: &Path) {
    if let Ok(m) = std::fs::metadata(from) {
        let _ = std::fs::set_permissions(to, m.permissions());
    }
}

/// Whether two paths name the same file: the same canonical path (for a target that does not
/// exist yet, its canonical folder and name).
pub fn same_file(a: &Path, b: &Path) -> bool {
    fn canon(p: &Path) -> Option<PathBuf> {
        if let Ok(c) = p.canonicalize() {
            return Some(c);
        }
        let name = p.file_name()?;
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.canonicalize().ok()?,
            _ => std::env::current_dir().ok()?,
        };
        Some(dir.join(name))
    }
    match (canon(a), canon(b)) {
        (Some(x), Some(y)) => x == y,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_use_exponents_only_at_the_extremes() {
        let cases = [
            (0.0, "0"),
            (1.0, "1"),
            (0.1, "0.1"),
            (-2.5, "-2.5"),
            (0.05, "0.05"),
            (209000.0, "209000"),
            (1e-7, "1e-7"),
            (1.5e-5, "1.5e-5"),
            (5e-324, "5e-324"),
            (1e300, "1e300"),
            (f64::MAX, "1.7976931348623157e308"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
        ];
        for (v, s) in cases {
            assert_eq!(fmt_f64(v), s);
            assert_eq!(fmt_f64(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
        // No field is longer than the 24 characters of the longest shortest form.
        for v in [1.0 / 3.0, -1e-310, 123456789.12345679, 2.0f64.powi(-1074)] {
            let s = fmt_f64(v);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }

    #[test]
    fn an_atomic_file_replaces_the_target_only_on_commit() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.csv");
        std::fs::write(&target, "old").unwrap();
        let mut f = AtomicFile::create(&target).unwrap();
        f.writer().write_all(b"new").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
        let mut f = AtomicFile::create(&target).unwrap();
        f.writer().write_all(b"part").unwrap();
        let p = f.keep_partial().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "part");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        let mut f = AtomicFile::create(&target).unwrap();
        f.writer().write_all(b"new").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        #[cfg(unix)]
        {
            let link = dir.path().join("link.csv");
            std::os::unix::fs::symlink(&target, &link).unwrap();
            let mut f = AtomicFile::create(&link).unwrap();
            f.writer().write_all(b"through").unwrap();
            f.commit().unwrap();
            assert!(
                std::fs::symlink_metadata(&link)
                    .unwrap()
                    .file_type()
                    .is_symlink()
            );
            assert_eq!(std::fs::read_to_string(&target).unwrap(), "through");
        }
    }
}
