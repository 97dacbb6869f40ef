//! docs/CLI.md cannot drift from bgsim: its `console` examples run (in a folder with a copy
//! of `models/` and the page's `csv` files), and every option it names exists in `--help`.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

fn doc() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/CLI.md")).unwrap()
}

/// The fenced blocks of a Markdown text: (info string, body).
fn blocks(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut current: Option<(String, String)> = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("```") {
            match current.take() {
                Some(b) => out.push(b),
                None => current = Some((rest.trim().to_string(), String::new())),
            }
        } else if let Some((_, body)) = &mut current {
            body.push_str(line);
            body.push('\n');
        }
    }
    out
}

/// The `.bg` files of `from` and of its subfolders (models/contact/, ...) into `to`.
fn copy_models(from: &Path, to: &Path) {
    std::fs::create_dir(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap();
        if p.is_dir() {
            copy_models(&p, &to.join(name));
        } else if p.extension().is_some_and(|x| x == "bg") {
            std::fs::copy(&p, to.join(name)).unwrap();
        }
    }
}

#[test]
fn the_console_examples_of_cli_md_run_as_shown() {
    let dir = tempfile::tempdir().unwrap();
    copy_models(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../models"),
        &dir.path().join("models"),
    );
    let all = blocks(&doc());
    for (info, body) in &all {
        if let Some(name) = info.strip_prefix("csv,file=") {
            std::fs::write(dir.path().join(name), body).unwrap();
        }
    }
    let mut commands = 0;
    for (info, body) in all.iter().filter(|(i, _)| i == "console") {
        let mut runs: Vec<(String, Vec<String>)> = Vec::new();
        for line in body.lines() {
            if let Some(cmd) = line.strip_prefix("$ ") {
                runs.push((cmd.to_string(), Vec::new()));
            } else if !line.trim().is_empty() {
                let (_, expected) = runs.last_mut().unwrap_or_else(|| panic!("{info}: {body}"));
                expected.push(line.trim().to_string());
            }
        }
        for (cmd, expected) in runs {
            // Words as a shell splits them here: a word in single quotes loses its quotes
            // (the examples quote the words a shell would glob, like `touch[roller.y]=...`).
            let args: Vec<&str> = cmd
                .split_whitespace()
                .map(|w| {
                    w.strip_prefix('\'')
                        .and_then(|w| w.strip_suffix('\''))
                        .unwrap_or(w)
                })
                .collect();
            assert_eq!(args[0], "bgsim", "{cmd}");
            let o = Command::new(env!("CARGO_BIN_EXE_bgsim"))
                .args(&args[1..])
                .current_dir(dir.path())
                .output()
                .unwrap();
            let text = format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
            let fails = expected.iter().any(|e| e.contains("error:"));
            assert_eq!(!o.status.success(), fails, "`{cmd}`:\n{text}");
            for e in &expected {
                assert!(
                    text.lines().any(|l| l.trim().starts_with(e.as_str())),
                    "`{cmd}`: no line starts with\n{e}\nin\n{text}"
                );
            }
            commands += 1;
        }
    }
    assert!(commands >= 8, "{commands} examples");
}

#[test]
fn every_option_cli_md_names_exists() {
    let help = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_bgsim"))
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}");
        String::from_utf8(o.stdout).unwrap()
    };
    let mut all_help = help(&["--help"]);
    for c in [
        "simulate", "methods", "check", "generate", "dot", "paper", "report", "static", "contact",
    ] {
        all_help.push_str(&help(&[c, "--help"]));
    }
    let text = doc();
    let mut named = BTreeSet::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while let Some(k) = text[i..].find("--") {
        let start = i + k;
        let mut end = start + 2;
        while end < bytes.len() && (bytes[end].is_ascii_lowercase() || bytes[end] == b'-') {
            end += 1;
        }
        let opt = text[start..end].trim_end_matches('-');
        if opt.len() > 2 {
            named.insert(opt.to_string());
        }
        i = end;
    }
    // Options of cargo, not of bgsim.
    named.remove("--release");
    assert!(named.len() >= 15, "{named:?}");
    for opt in &named {
        let found = all_help
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
            .any(|w| w == opt);
        assert!(found, "docs/CLI.md names {opt}, which no --help lists");
    }
}
