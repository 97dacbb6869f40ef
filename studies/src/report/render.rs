//! The report's files: the CSV of every run, the per-scene tables (markdown), the log-log
//! figures, and the `## Work-precision` section of docs/PERFORMANCE.md with its `--check`.
//!
//! A table row is, for one method, the loosest parameter (largest tolerance or step) whose run
//! on the generated engine reaches [`TARGET_ERROR`]: the cheapest such run, since a method's
//! time grows as its parameter tightens. The row is chosen by the parameter and the errors,
//! never by the timings, so that the rows and their non-timing columns are the same from run
//! to run and `--check` can compare them while the timings drift.

use std::fmt::Write as _;
use std::path::Path;

use bgdsl::integrate::Method;

use super::{Config, EngineKind, Param, Row, SceneReport, TARGET_ERROR};
use crate::Failure;
use crate::common::today;
use crate::doc::{self, Block, Missing};
use crate::plot::{LinePanel, Series, cycle_color};

/// The heading of the docs section this module owns.
pub const SECTION: &str = "## Work-precision";

/// The command that regenerates the report (quoted in the docs).
pub const COMMAND: &str = "cargo run --release -p bgsim -- report --out out/report";

pub fn csv(reports: &[SceneReport]) -> String {
    let mut s = String::from(
        "model,scene,engine,method,parameter,value,error,final_error,median_s,runs,steps,\
         rejected,f_evals,jac_evals,lu_decomps\n",
    );
    for r in reports.iter().flat_map(|r| &r.rows) {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:e},{:e},{:e},{:e},{},{},{},{},{},{}",
            r.model,
            r.scene,
            r.engine.name(),
            r.method,
            r.param.kind(),
            r.param.value(),
            r.error,
            r.final_error,
            r.seconds,
            r.runs,
            r.stats.accepted,
            r.stats.rejected,
            r.stats.f_evals,
            r.stats.jac_evals,
            r.stats.lu_decomps
        );
    }
    s
}

/// Line colours after the studies' palette (Okabe-Ito), for up to eleven methods: black, then
/// darker tones.
const MORE_COLORS: [plotters::style::RGBColor; 5] = {
    use plotters::style::RGBColor as C;
    [
        C(0, 0, 0),
        C(140, 86, 75),
        C(117, 112, 179),
        C(102, 166, 30),
        C(166, 118, 29),
    ]
};

/// Error against median run time, one curve per method and engine (generated solid, run-time
/// twin dashed with hollow markers).
pub fn figure(r: &SceneReport) -> LinePanel {
    let mut series = Vec::new();
    for (i, method) in Method::ALL.into_iter().enumerate() {
        for engine in [EngineKind::Generated, EngineKind::Runtime] {
            let points: Vec<(f64, f64)> = r
                .rows
                .iter()
                .filter(|row| row.method == method && row.engine == engine)
                .map(|row| (row.seconds, row.error.max(1e-17)))
                .collect();
            if points.is_empty() {
                continue;
            }
            series.push(Series {
                label: if engine == EngineKind::Generated {
                    method.name().to_string()
                } else {
                    String::new()
                },
                points,
                color: cycle_color(i, &MORE_COLORS),
                markers: true,
                dashed: engine == EngineKind::Runtime,
            });
        }
    }
    LinePanel {
        title: format!(
            "{} / {}: error against run time (solid: generated, dashed: run-time twin)",
            r.model, r.scene
        ),
        x_label: ("median wall time of a run".into(), "s".into()),
        y_label: ("worst output's relative error".into(), "1".into()),
        series,
    }
}

fn find(r: &SceneReport, m: Method, p: Param, e: EngineKind) -> Option<&Row> {
    r.rows
        .iter()
        .find(|row| row.method == m && row.param == p && row.engine == e)
}

/// The markdown tables of every scene (shared by work_precision.md and the docs section).
pub fn tables(reports: &[SceneReport], figure_dir: Option<&str>) -> String {
    let mut s = String::new();
    for r in reports {
        let _ = writeln!(s, "### {} / {} ({} states)\n", r.model, r.scene, r.n_states);
        let _ = writeln!(s, "{}.\n", r.reference_note);
        if let Some(dir) = figure_dir
            && r.scene == "case1"
        {
            let _ = writeln!(
                s,
                "![{} / {}: error against run time]({dir}/work_precision_{}.png)\n",
                r.model, r.scene, r.scene
            );
        }
        s.push_str(
            "| method | parameter | generated (s) | error | final error | runtime (s) | \
             runtime / generated |\n| --- | --- | ---: | ---: | ---: | ---: | ---: |\n",
        );
        for method in Method::ALL {
            let gen_rows: Vec<&Row> = r
                .rows
                .iter()
                .filter(|row| row.method == method && row.engine == EngineKind::Generated)
                .collect();
            if gen_rows.is_empty() {
                continue;
            }
            match gen_rows.iter().find(|row| row.error <= TARGET_ERROR) {
                Some(g) => {
                    let rt = find(r, method, g.param, EngineKind::Runtime);
                    let (rt_s, ratio) = match rt {
                        Some(rt) => (
                            format!("{:.3e}", rt.seconds),
                            format!("{:.1}", rt.seconds / g.seconds),
                        ),
                        None => ("—".into(), "—".into()),
                    };
                    let _ = writeln!(
                        s,
                        "| {method} | {} | {:.3e} | {:.1e} | {:.1e} | {rt_s} | {ratio} |",
                        g.param.text(),
                        g.seconds,
                        g.error,
                        g.final_error
                    );
                }
                None => {
                    let best = gen_rows
                        .iter()
                        .min_by(|a, b| a.error.total_cmp(&b.error))
                        .expect("non-empty");
                    let _ = writeln!(
                        s,
                        "| {method} | not reached (best: {}) | — | {:.1e} | {:.1e} | — | — |",
                        best.param.text(),
                        best.error,
                        best.final_error
                    );
                }
            }
        }
        if !r.skips.is_empty() {
            s.push('\n');
            for k in &r.skips {
                let _ = writeln!(s, "- `{}`: {}", k.method, k.reason);
            }
        }
        s.push('\n');
        if !r.single.is_empty() {
            s.push_str(&super::single::table(&r.single));
        }
    }
    s
}

fn description(cfg: &Config) -> String {
    let rtols: Vec<String> = cfg.rtols.iter().map(|r| format!("{r:.0e}")).collect();
    let ks = cfg
        .halvings
        .iter()
        .map(|k| k.to_string())
        .collect::<Vec<_>>();
    format!(
        "Error against wall time for every method on both engines: the generated simulator \
         compiled into bgsim and the run-time twin that interprets the same model file. \
         Output grid: the scene's horizon with 101 samples. Adaptive methods run at rtol {} \
         with the library's per-state atol rule at that rtol (`scaled_atol`); fixed-step \
         methods at h = dt_out / 2^k, k = {}, within their stability limit. The error is \
         CONVENTIONS §6's: per output column, max over samples of |error| over max over samples \
         of |reference|, worst column (\"final error\": the same at the last sample). Time: one \
         warm-up run, then the median of at least {} runs filling about {} ms, set-up \
         (workspace, atol rule) included.\n\n\
         Each table row is the loosest parameter of that method whose generated run reaches \
         an error ≤ {TARGET_ERROR:.0e} (the cheapest such run), with the twin's time at the \
         same parameter; \"not reached\" gives the method's best error instead. Times come \
         from a shared 2-core machine and drift between runs; the ratios are the figures to \
         read. `bgsim report --check` compares only the methods, parameters and errors \
         (rounded to one significant digit) of these tables.\n",
        rtols.join(", "),
        ks.join(", "),
        cfg.min_runs,
        cfg.budget.as_millis(),
    )
}

/// The whole of work_precision.md.
pub fn markdown(reports: &[SceneReport], cfg: &Config) -> String {
    format!(
        "# Work-precision\n\n{}\nThe figures: `work_precision_SCENE.png` beside this file.\n\n{}",
        description(cfg),
        tables(reports, None)
    )
}

/// The docs section, from its heading to its end.
pub fn docs_section(reports: &[SceneReport], cfg: &Config) -> String {
    format!(
        "{SECTION}\n\n{}\nRegenerate with `{COMMAND}` (also rewrites this section and \
         docs/figures/work_precision_case1.png); last run {}.\n\n{}",
        description(cfg),
        today(),
        tables(reports, Some("figures"))
    )
}

/// Writes the section into docs/PERFORMANCE.md ([`crate::doc`]): replaced where it is, else
/// inserted at the top (after the title and its introduction, before the first section),
/// else a new file. The file is read right before writing (others edit other sections).
pub fn update_docs(doc: &Path, section: &str) -> Result<(), Failure> {
    if !doc.exists() {
        let text = format!("# Performance\n\n{}\n", section.trim_end());
        return doc::write(doc, &text).map_err(Failure);
    }
    doc::update(doc, &Block::Section(SECTION), section, Missing::Top, false)
        .map(|_| ())
        .map_err(Failure)
}

/// What `--check` compares: scene headings, and per table row the method, the parameter and
/// the error rounded to one significant digit.
fn structure(section: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in section.lines() {
        if line.starts_with("### ") {
            out.push(line.to_string());
        } else if line.starts_with("| ") && !line.starts_with("| method") {
            let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            if cells.len() < 4 || cells[0].starts_with("---") {
                continue;
            }
            let err = cells[3]
                .parse::<f64>()
                .map_or_else(|_| cells[3].to_string(), |e| format!("{e:.0e}"));
            out.push(format!("| {} | {} | {err} |", cells[0], cells[1]));
        }
    }
    out
}

/// Compares the docs' section with a fresh one on [`structure`]; the error names the first
/// difference.
pub fn compare_sections(doc_text: &str, fresh: &str) -> Result<(), String> {
    let Some(current) = doc::current(doc_text, &Block::Section(SECTION))? else {
        return Err(format!("no `{SECTION}` section; write it with `{COMMAND}`"));
    };
    let (old, new) = (structure(current), structure(fresh));
    if old == new {
        return Ok(());
    }
    let diff = doc::diff_lines(&old.join("\n"), &new.join("\n"));
    Err(format!(
        "the `{SECTION}` section is out of date (methods, parameters or errors rounded to one \
         digit differ; - in the file, + regenerated):\n{diff}rerun `{COMMAND}`"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_is_replaced_or_inserted_after_the_title_and_others_are_kept() {
        let dir = std::env::temp_dir().join(format!("bgsim-render-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let doc = dir.join("PERFORMANCE.md");
        std::fs::write(&doc, "# Performance\n\nIntro.\n\n## Scaling\n\nkeep\n").unwrap();
        update_docs(&doc, "## Work-precision\n\none\n").unwrap();
        let t = std::fs::read_to_string(&doc).unwrap();
        assert_eq!(
            t,
            "# Performance\n\nIntro.\n\n## Work-precision\n\none\n\n## Scaling\n\nkeep\n"
        );
        update_docs(&doc, "## Work-precision\n\ntwo\n").unwrap();
        let t = std::fs::read_to_string(&doc).unwrap();
        assert_eq!(
            t,
            "# Performance\n\nIntro.\n\n## Work-precision\n\ntwo\n\n## Scaling\n\nkeep\n"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn check_ignores_timings_and_rounds_errors() {
        let a = "## Work-precision\n\n### m / s\n\n| method | parameter |\n| --- | --- |\n\
                 | rodas4 | rtol 1e-7 | 1.0e-3 | 4.4e-7 | 1e-8 | 2e-2 | 20.0 |\n";
        let b = a.replace("1.0e-3", "1.9e-3").replace("4.4e-7", "4.1e-7");
        assert!(compare_sections(a, &b).is_ok());
        let c = a.replace("4.4e-7", "5.6e-7");
        assert!(compare_sections(a, &c).is_err());
    }
}
