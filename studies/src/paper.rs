//! The paper's five fingertip cases (CONVENTIONS §1) as CSVs, figures and a summary table:
//! what `bgsim paper` writes.
//!
//! Each case is a scene of the compiled-in model `fingertip` ([`crate::engines`]), simulated
//! by the generated engine with the defaults of `bgsim simulate` (rodas4, rtol 1e-6, the
//! scene's horizon) but sampled every 0.01 s, so the undamped oscillations of case 3 are drawn
//! smoothly, into `DIR/<case>.csv`. That run is `bgsim simulate`'s own (its checks, Ctrl-C,
//! progress bar), so the caller passes it in ([`SimulateCsv`]): the CSVs are by definition
//! what `bgsim simulate` writes. Everything after that reads those CSVs back: the figures
//! ([`crate::plot`]) and the summary, whose static deflections come from a second,
//! independent path, the run-time twin's assembled `dx = A x + c` solved for `A x = -c`. Mesh
//! geometry and node names come from the analysed model (`MeshInfo`), never from a copy of
//! the grid in this file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use bgdsl::System;
use bgdsl_codegen::sema::model::MeshInfo;

use crate::Failure;
use crate::engines::{self, CompiledModel};
use crate::output::write_text as write;
use crate::plot::{DeformedMesh, Figure, LinePanel, MeshPanel, PALETTE, Panel, Series};

/// How one case becomes its CSV: `simulate(model, scene, dt_out, csv)` runs the compiled-in
/// scene with the defaults of `bgsim simulate` but the output interval `dt_out` and writes
/// `csv` as `bgsim simulate --csv` does (`t` and one column per distinct output).
pub type SimulateCsv<'a> =
    dyn Fn(&'static CompiledModel, &str, f64, &Path) -> Result<(), Failure> + 'a;

/// What [`run`] wrote.
pub struct Written {
    /// Every file, in the order written: the CSVs, the figures, summary.md, summary.csv.
    pub files: Vec<PathBuf>,
    /// How many of them are figures (PNG and SVG).
    pub figures: usize,
    /// The summary table (summary.md's text).
    pub summary: String,
}

/// The paper's cases, in its order.
pub const CASES: [&str; 5] = ["case1", "case3_undamped", "case3_damped", "case4", "case5"];

/// The model text bgsim was built from (checked against the compiled-in hash at run time).
const MODEL_TEXT: &str = include_str!("../../models/fingertip.bg");

/// The output interval of the paper's CSVs (s).
const SAMPLE: f64 = 0.01;

/// The node whose displacement the paper plots.
const PROBE: &str = "r4";

/// The times of Fig. 6 (s).
const FIG6_TIMES: [f64; 4] = [0.0, 0.5, 2.0, 10.0];

/// What each case applies, for titles (the loads of models/fingertip.bg).
fn load_of(case: &str) -> &'static str {
    match case {
        "case1" => "F = (0, -0.01) N at r4, R = 10 N s/m",
        "case3_undamped" => "F = (0, -0.001) N at r4, R = 0",
        "case3_damped" => "F = (0, -0.001) N at r4, R = 10 N s/m",
        "case4" => "F = 0.01 (-sin 30°, -cos 30°) N at r4, R = 10 N s/m",
        "case5" => "F = (0, -0.001) N at each of r3, r4, r5, R = 10 N s/m",
        _ => "",
    }
}

/// Simulates the cases into `out` (created when missing) with `simulate`, then draws the
/// figures and writes the summary.
pub fn run(out: &Path, simulate: &SimulateCsv<'_>) -> Result<Written, Failure> {
    let Some(model) = engines::by_name("fingertip") else {
        return Err(Failure::new(
            "bgsim: error: models/fingertip.bg is not compiled in yet (add it to \
             studies/src/engines.rs and rebuild bgsim)",
        ));
    };
    if bgdsl_codegen::content_hash(MODEL_TEXT) != model.content_hash {
        return Err(Failure(format!(
            "{}: error: the model text embedded for `bgsim paper` differs from the compiled-in \
             simulator; rebuild bgsim",
            model.source
        )));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| Failure(format!("{}: error: cannot create: {e}", out.display())))?;
    let mut files = Vec::new();
    let mut tables = Vec::new();
    for case in CASES {
        let csv = out.join(format!("{case}.csv"));
        simulate(model, case, SAMPLE, &csv)?;
        tables.push(Table::read(&csv)?);
        files.push(csv);
    }

    let twin = bgdsl_runtime::RuntimeModel::from_text(MODEL_TEXT).map_err(|d| {
        Failure(bgdsl_codegen::diagnostic::SourceFile::new(model.source, MODEL_TEXT).render(&d))
    })?;
    let mesh = twin
        .compiled()
        .model
        .meshes
        .first()
        .ok_or_else(|| Failure(format!("{}: error: the model has no mesh", model.source)))?;
    let runs: Vec<Run> = CASES
        .iter()
        .zip(tables)
        .map(|(&case, table)| {
            let mut run = Run::new(case, table, mesh)?;
            run.static_probe = static_deflection(&twin, case, model.source)?;
            Ok(run)
        })
        .collect::<Result<_, Failure>>()?;
    let get = |case: &str| runs.iter().find(|r| r.case == case).expect("a paper case");

    let mut figures = 0;
    for (stem, fig) in self::figures(mesh, &get)? {
        let paths = fig.save(&out.join(stem)).map_err(Failure)?;
        figures += paths.len();
        files.extend(paths);
    }

    let rows: Vec<SummaryRow> = runs
        .iter()
        .map(|r| SummaryRow::new(r, mesh))
        .collect::<Result<_, _>>()?;
    let summary = summary_markdown(&rows);
    let md_path = out.join("summary.md");
    let csv_path = out.join("summary.csv");
    write(&md_path, &summary)?;
    write(&csv_path, &summary_csv(&rows))?;
    files.push(md_path);
    files.push(csv_path);
    Ok(Written {
        files,
        figures,
        summary,
    })
}

/// A CSV of `bgsim simulate`, read back: the header and the rows as numbers.
struct Table {
    path: PathBuf,
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Result<Self, Failure> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Failure(format!("{}: error: cannot read: {e}", path.display())))?;
        let mut lines = text.lines();
        let names: Vec<String> = lines
            .next()
            .unwrap_or_default()
            .split(',')
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            let row: Vec<f64> = line
                .split(',')
                .map(str::parse)
                .collect::<Result<_, _>>()
                .map_err(|e| {
                    Failure(format!(
                        "{}:{}: error: not a number: {e}",
                        path.display(),
                        i + 2
                    ))
                })?;
            if row.len() != names.len() {
                return Err(Failure(format!(
                    "{}:{}: error: {} fields, the header has {}",
                    path.display(),
                    i + 2,
                    row.len(),
                    names.len()
                )));
            }
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(Failure(format!("{}: error: no rows", path.display())));
        }
        Ok(Table {
            path: path.to_path_buf(),
            names,
            rows,
        })
    }

    fn col(&self, name: &str) -> Result<usize, Failure> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            Failure(format!(
                "{}: error: no column `{name}`",
                self.path.display()
            ))
        })
    }
}

/// One case's samples, arranged for plotting: times, and per time every mesh node's
/// displacement.
struct Run {
    case: &'static str,
    table: Table,
    t: Vec<f64>,
    /// `u[row][node] = [ux, uy]` (m).
    u: Vec<Vec<[f64; 2]>>,
    /// The probe's static deflection `K^-1 F` (m), from the twin.
    static_probe: (f64, f64),
}

impl Run {
    fn new(case: &'static str, table: Table, mesh: &MeshInfo) -> Result<Self, Failure> {
        let n = mesh.mesh.node_count();
        let cols: Vec<[usize; 2]> = (0..n)
            .map(|k| {
                let label = mesh.node_label(k);
                Ok([
                    table.col(&format!("{label}.ux"))?,
                    table.col(&format!("{label}.uy"))?,
                ])
            })
            .collect::<Result<_, Failure>>()?;
        let t = table.rows.iter().map(|r| r[0]).collect();
        let u = table
            .rows
            .iter()
            .map(|r| cols.iter().map(|c| [r[c[0]], r[c[1]]]).collect())
            .collect();
        Ok(Run {
            case,
            table,
            t,
            u,
            static_probe: (f64::NAN, f64::NAN),
        })
    }

    fn series(&self, name: &str) -> Result<Vec<(f64, f64)>, Failure> {
        let c = self.table.col(name)?;
        Ok(self
            .t
            .iter()
            .zip(&self.table.rows)
            .map(|(&t, r)| (t, r[c]))
            .collect())
    }

    /// The row nearest to time `t`.
    fn row_at(&self, t: f64) -> usize {
        (0..self.t.len())
            .min_by(|&a, &b| (self.t[a] - t).abs().total_cmp(&(self.t[b] - t).abs()))
            .unwrap_or(0)
    }

    fn last(&self) -> usize {
        self.t.len() - 1
    }

    /// The largest `|u|` over all nodes and samples: (value, node, row).
    fn max_displacement(&self) -> (f64, usize, usize) {
        let mut best = (0.0, 0, 0);
        for (i, row) in self.u.iter().enumerate() {
            for (k, u) in row.iter().enumerate() {
                let m = u[0].hypot(u[1]);
                if m > best.0 {
                    best = (m, k, i);
                }
            }
        }
        best
    }

    /// Node positions at `row`, displacements multiplied by `scale`.
    fn deformed(&self, mesh: &MeshInfo, row: usize, scale: f64) -> Vec<[f64; 2]> {
        mesh.mesh
            .nodes()
            .iter()
            .zip(&self.u[row])
            .map(|(x, u)| [x[0] + scale * u[0], x[1] + scale * u[1]])
            .collect()
    }
}

/// The largest of 1, 2, 5, 10, 20, ... that draws `max_u` at most half the mesh's height, so
/// the deformation is visible without folding elements over.
fn exaggeration(mesh: &MeshInfo, max_u: f64) -> f64 {
    let ys = mesh.mesh.nodes().iter().map(|n| n[1]);
    let height = ys.clone().fold(f64::NEG_INFINITY, f64::max) - ys.fold(f64::INFINITY, f64::min);
    let mut best = 1.0;
    for decade in [1.0, 10.0, 100.0, 1000.0] {
        for m in [1.0, 2.0, 5.0] {
            let f = m * decade;
            if f * max_u <= 0.5 * height {
                best = f;
            }
        }
    }
    best
}

fn times_label(scale: f64) -> String {
    if scale == 1.0 {
        "displacements to scale".into()
    } else {
        format!("displacements x {scale}")
    }
}

/// The named nodes of the mesh (marked on mesh panels), the probe included.
fn marks(mesh: &MeshInfo) -> Vec<(usize, String)> {
    (0..mesh.mesh.node_count())
        .filter_map(|k| {
            mesh.labels
                .get(k)
                .cloned()
                .flatten()
                .filter(|l| l == PROBE)
                .map(|l| (k, l))
        })
        .collect()
}

/// The top row's nodes (largest y), left to right.
fn top_row(mesh: &MeshInfo) -> Vec<usize> {
    let nodes = mesh.mesh.nodes();
    let top = nodes.iter().map(|n| n[1]).fold(f64::NEG_INFINITY, f64::max);
    let mut row: Vec<usize> = (0..nodes.len())
        .filter(|&k| (nodes[k][1] - top).abs() <= 1e-12 * top.abs().max(1.0))
        .collect();
    row.sort_by(|&a, &b| nodes[a][0].total_cmp(&nodes[b][0]));
    row
}

fn line(label: &str, points: Vec<(f64, f64)>, color: usize) -> Series {
    Series {
        label: label.to_string(),
        points,
        color: PALETTE[color % PALETTE.len()],
        markers: false,
        dashed: false,
    }
}

/// Two panels, `r4.ux` and `r4.uy` against time, one curve per case and, dashed in the same
/// colour, the level it tends to (the static deflection).
fn probe_panels(runs: &[(&Run, usize)]) -> Result<Vec<Panel>, Failure> {
    ["ux", "uy"]
        .iter()
        .enumerate()
        .map(|(axis, c)| {
            let mut series = Vec::new();
            for &(r, color) in runs {
                series.push(line(r.case, r.series(&format!("{PROBE}.{c}"))?, color));
            }
            // Cases with the same static level (case 3 with and without damping) share a line.
            struct Level<'r> {
                value: f64,
                cases: Vec<&'r str>,
                color: usize,
                span: (f64, f64),
            }
            let mut levels: Vec<Level> = Vec::new();
            for &(r, color) in runs {
                let level = if axis == 0 {
                    r.static_probe.0
                } else {
                    r.static_probe.1
                };
                match levels
                    .iter_mut()
                    .find(|l| (l.value - level).abs() <= 1e-9 * level.abs())
                {
                    Some(l) => l.cases.push(r.case),
                    None => levels.push(Level {
                        value: level,
                        cases: vec![r.case],
                        color,
                        span: (r.t[0], r.t[r.last()]),
                    }),
                }
            }
            for l in levels {
                series.push(Series {
                    dashed: true,
                    ..line(
                        &format!("static K\u{207b}\u{b9}F of {}", l.cases.join(", ")),
                        vec![(l.span.0, l.value), (l.span.1, l.value)],
                        l.color,
                    )
                });
            }
            Ok(Panel::Lines(LinePanel {
                title: format!("{PROBE}.{c}: {} displacement of node {PROBE}", &c[1..]),
                x_label: ("t".into(), "s".into()),
                y_label: (format!("{PROBE}.{c}"), "m".into()),
                series,
            }))
        })
        .collect()
}

fn mesh_panel(title: String, mesh: &MeshInfo, deformed: Vec<DeformedMesh>) -> Panel {
    Panel::Mesh(MeshPanel {
        title,
        triangles: mesh.mesh.triangles().to_vec(),
        undeformed: mesh.mesh.nodes().to_vec(),
        deformed,
        marks: marks(mesh),
        outlines: Vec::new(),
    })
}

fn fmt_t(t: f64) -> String {
    format!("t = {t} s")
}

/// The paper's figures, each with its file stem.
fn figures<'a>(
    mesh: &MeshInfo,
    get: &dyn Fn(&str) -> &'a Run,
) -> Result<Vec<(&'static str, Figure)>, Failure> {
    let mut figs = Vec::new();

    // Fig. 6: case 1's pad at several times.
    let c1 = get("case1");
    figs.push(fig06(mesh, c1));

    // Figs. 7-8: case 3 without and with damping.
    let (und, dam) = (get("case3_undamped"), get("case3_damped"));
    figs.push((
        "fig07_08_case3_r4",
        Figure {
            title: "Figs. 7-8, case3: node r4 under F = (0, -0.001) N, undamped (R = 0) vs \
                    damped (R = 10 N s/m)"
                .into(),
            columns: 1,
            panels: probe_panels(&[(und, 1), (dam, 0)])?,
            size: (1100, 900),
        },
    ));

    // Figs. 9-10: inclined (case 4) against normal (case 1) force.
    let c4 = get("case4");
    figs.push((
        "fig09_10_case4_vs_case1_r4",
        Figure {
            title: "Figs. 9-10: node r4 under an inclined force (case4, 0.01 N at 30° to the \
                    vertical) vs a normal force (case1, 0.01 N)"
                .into(),
            columns: 1,
            panels: probe_panels(&[(c4, 1), (c1, 0)])?,
            size: (1100, 900),
        },
    ));
    figs.push(fig09_10_deformed(mesh, c4, c1));

    // Fig. 11: three forces (case 5) against one (case 3, damped).
    figs.push(fig11(mesh, get("case5"), dam)?);

    figs.push(energy_figure(get)?);
    Ok(figs)
}

/// Fig. 6: case 1's pad at several times.
fn fig06(mesh: &MeshInfo, c1: &Run) -> (&'static str, Figure) {
    let scale = exaggeration(mesh, c1.max_displacement().0);
    let panels = FIG6_TIMES
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let row = c1.row_at(t);
            mesh_panel(
                fmt_t(c1.t[row]),
                mesh,
                vec![DeformedMesh {
                    nodes: c1.deformed(mesh, row, scale),
                    color: PALETTE[i % PALETTE.len()],
                }],
            )
        })
        .collect();
    (
        "fig06_case1_deformed",
        Figure {
            title: format!(
                "Fig. 6, case1: pad at four times ({}; grey: undeformed), {}",
                times_label(scale),
                load_of("case1")
            ),
            columns: 2,
            panels,
            size: (1400, 760),
        },
    )
}

/// Figs. 9-10's deformed pads: inclined (case 4) against normal (case 1) force.
fn fig09_10_deformed(mesh: &MeshInfo, c4: &Run, c1: &Run) -> (&'static str, Figure) {
    let end4 = c4.last();
    let end1 = c1.last();
    let scale = exaggeration(mesh, c4.max_displacement().0.max(c1.max_displacement().0));
    let panels = [(c4, end4, 1), (c1, end1, 0)]
        .iter()
        .map(|&(r, row, color)| {
            mesh_panel(
                format!("{}, {}: {}", r.case, fmt_t(r.t[row]), load_of(r.case)),
                mesh,
                vec![DeformedMesh {
                    nodes: r.deformed(mesh, row, scale),
                    color: PALETTE[color],
                }],
            )
        })
        .collect();
    (
        "fig09_10_case4_vs_case1_deformed",
        Figure {
            title: format!(
                "Figs. 9-10: deformed pad, inclined (case4) vs normal (case1) force ({}; grey: \
             undeformed)",
                times_label(scale)
            ),
            columns: 1,
            panels,
            size: (1100, 900),
        },
    )
}

/// Fig. 11: three forces (case 5) against one (case 3, damped).
fn fig11(mesh: &MeshInfo, c5: &Run, dam: &Run) -> Result<(&'static str, Figure), Failure> {
    let mut panels = probe_panels(&[(c5, 2), (dam, 0)])?;
    let top = top_row(mesh);
    let shape = |r: &Run| {
        let row = r.last();
        let x = mesh.mesh.nodes();
        top.iter()
            .map(|&k| (x[k][0] + r.u[row][k][0], r.u[row][k][1]))
            .collect::<Vec<_>>()
    };
    let top_names: Vec<String> = top.iter().map(|&k| mesh.node_label(k)).collect();
    panels.push(Panel::Lines(LinePanel {
        title: format!(
            "top row ({} .. {}) at {}, to scale",
            top_names.first().map_or("", String::as_str),
            top_names.last().map_or("", String::as_str),
            fmt_t(c5.t[c5.last()])
        ),
        x_label: ("x + ux".into(), "m".into()),
        y_label: ("uy".into(), "m".into()),
        series: [(c5, 2), (dam, 0)]
            .iter()
            .map(|&(r, color)| Series {
                markers: true,
                ..line(r.case, shape(r), color)
            })
            .collect(),
    }));
    let scale = exaggeration(mesh, c5.max_displacement().0);
    let row = c5.last();
    panels.push(mesh_panel(
        format!(
            "case5 at {} ({}; grey: undeformed)",
            fmt_t(c5.t[row]),
            times_label(scale)
        ),
        mesh,
        vec![DeformedMesh {
            nodes: c5.deformed(mesh, row, scale),
            color: PALETTE[2],
        }],
    ));
    Ok((
        "fig11_case5_vs_case3_damped",
        Figure {
            title: format!(
                "Fig. 11: three forces (case5: {}) vs one force (case3_damped)",
                load_of("case5")
            ),
            columns: 2,
            panels,
            size: (1400, 900),
        },
    ))
}

/// The stored energy, in two panels: it grows with the square of the load, so the cases of
/// 0.001 N would lie flat at the bottom of a chart shared with those of 0.01 N.
fn energy_figure<'a>(get: &dyn Fn(&str) -> &'a Run) -> Result<(&'static str, Figure), Failure> {
    let energy_panel = |title: &str, cases: &[&str]| -> Result<Panel, Failure> {
        let series = cases
            .iter()
            .map(|&case| {
                let color = CASES.iter().position(|&c| c == case).unwrap_or(0);
                Ok(line(case, get(case).series("energy")?, color))
            })
            .collect::<Result<_, Failure>>()?;
        Ok(Panel::Lines(LinePanel {
            title: title.into(),
            x_label: ("t".into(), "s".into()),
            y_label: ("energy".into(), "J".into()),
            series,
        }))
    };
    Ok((
        "energy_all_cases",
        Figure {
            title: "Stored energy 1/2 qᵀKq + 1/2 pᵀM⁻¹p of the five cases".into(),
            columns: 1,
            panels: vec![
                energy_panel("loads of 0.01 N", &["case1", "case4"])?,
                energy_panel(
                    "loads of 0.001 N",
                    &["case3_undamped", "case3_damped", "case5"],
                )?,
            ],
            size: (1100, 900),
        },
    ))
}

/// One line of the summary: every figure read from the run or computed by the twin.
struct SummaryRow {
    case: &'static str,
    t_end: f64,
    ux: f64,
    uy: f64,
    static_ux: f64,
    static_uy: f64,
    max_u: f64,
    max_u_node: String,
    max_u_t: f64,
    energy: f64,
}

impl SummaryRow {
    fn new(r: &Run, mesh: &MeshInfo) -> Result<Self, Failure> {
        let last = &r.table.rows[r.last()];
        let (sx, sy) = r.static_probe;
        let (max_u, node, row) = r.max_displacement();
        Ok(SummaryRow {
            case: r.case,
            t_end: r.t[r.last()],
            ux: last[r.table.col(&format!("{PROBE}.ux"))?],
            uy: last[r.table.col(&format!("{PROBE}.uy"))?],
            static_ux: sx,
            static_uy: sy,
            max_u,
            max_u_node: mesh.node_label(node),
            max_u_t: r.t[row],
            energy: last[r.table.col("energy")?],
        })
    }
}

/// The probe's equilibrium displacement `K^-1 F`: the twin's `dx = A x + c` solved for
/// `A x = -c` (A is regular also without damping: its determinant is `det K det M^-1`), then
/// the scene's outputs at that state.
fn static_deflection(
    twin: &bgdsl_runtime::RuntimeModel,
    case: &str,
    file: &str,
) -> Result<(f64, f64), Failure> {
    let scene = twin
        .scene(case)
        .ok_or_else(|| Failure(format!("{file}: error: no scene `{case}`")))?;
    let lin = bgdsl_runtime::LinearScene::dense(scene)
        .ok_or_else(|| Failure(format!("{file}: error: scene `{case}` is not linear")))?;
    let x = lin.a_dense().lu().solve(&(-lin.c())).ok_or_else(|| {
        Failure(format!(
            "{file}: error: scene `{case}` has no equilibrium (A is singular)"
        ))
    })?;
    let mut y = vec![0.0; lin.n_outputs()];
    lin.outputs(0.0, x.as_slice(), &[], &mut y);
    let find = |name: &str| {
        (0..lin.n_outputs())
            .find(|&i| lin.output_name(i) == name)
            .map(|i| y[i])
            .ok_or_else(|| Failure(format!("{file}: error: no output `{name}`")))
    };
    Ok((find(&format!("{PROBE}.ux"))?, find(&format!("{PROBE}.uy"))?))
}

fn summary_markdown(rows: &[SummaryRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| case | t (s) | r4.ux (m) | r4.uy (m) | static r4.ux (m) | static r4.uy (m) | \
         r4.uy / static | max \\|u\\| (m) | at node, t (s) | energy (J) |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {:.6e} | {:.6e} | {:.6e} | {:.6e} | {:.4} | {:.6e} | {}, {} | {:.6e} |",
            r.case,
            r.t_end,
            r.ux,
            r.uy,
            r.static_ux,
            r.static_uy,
            r.uy / r.static_uy,
            r.max_u,
            r.max_u_node,
            r.max_u_t,
            r.energy
        );
    }
    s
}

/// The summary at full precision (Rust's `{}`, shortest round-trip), one case a row.
fn summary_csv(rows: &[SummaryRow]) -> String {
    let mut s = String::from(
        "case,t,r4.ux,r4.uy,static.r4.ux,static.r4.uy,max_u,max_u.node,max_u.t,energy\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            r.case,
            r.t_end,
            r.ux,
            r.uy,
            r.static_ux,
            r.static_uy,
            r.max_u,
            r.max_u_node,
            r.max_u_t,
            r.energy
        );
    }
    s
}
