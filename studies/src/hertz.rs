//! The Hertz limit of the contact field (docs/CONTACT.md, "Hertz limit"; issue 10): a
//! frictionless rigid cylinder R = 10 mm pressed into the paper's pad (plane stress, so
//! `E* = E`; bottom fixed), on refined meshes (models/contact/hertz_NXxNY.bg, written by
//! models/contact/make.sh), by a force `F` on the cylinder, solved for static equilibrium on
//! the run-time twin by [`crate::statics::input_path`] (sparse LU). Measured at each load:
//! the pressure-moment half-width `a = 2 sqrt(Σ p (x - x_c)^2 / Σ p)` (per-node pressures
//! `touch.NODE.p`, x_c their centre), beside Hertz's `a_H = sqrt(4 P R / (π E*))` with
//! `P = F / t`, the indentation (the cylinder's lowest point below the undeformed top) and
//! the local exponent `d ln a / d ln F` between loads.

use crate::statics::{LoadPoint, StaticOptions, input_path_from};
use bgdsl::System;
use bgdsl_runtime::RuntimeModel;
use std::path::Path;

/// Young's modulus (Pa), thickness (m), cylinder radius (m), pad height (m), and the
/// cylinder's initial stand-off above the top (m), as in models/contact/make.sh.
pub const E: f64 = 1000.0;
pub const T: f64 = 0.005;
pub const R: f64 = 0.01;
pub const H: f64 = 0.01;
pub const START_GAP: f64 = 1e-6;

/// Hertz's half-width for a line load `F / t` on a cylinder (plane stress: `E* = E`).
pub fn hertz_a(force: f64) -> f64 {
    (4.0 * (force / T) * R / (std::f64::consts::PI * E)).sqrt()
}

/// The force at which Hertz's half-width is `a`.
pub fn hertz_force(a: f64) -> f64 {
    a * a * std::f64::consts::PI * E * T / (4.0 * R)
}

/// One static equilibrium of the Hertz scene.
#[derive(Clone, Debug)]
pub struct Point {
    pub force: f64,
    /// Pressure-moment half-width (m).
    pub a: f64,
    pub a_hertz: f64,
    /// The cylinder's lowest point below the undeformed top (m).
    pub indentation: f64,
    /// Contact force on the cylinder (N), equal to `force` at rest.
    pub fy: f64,
    pub min_gap: f64,
    /// Per top node: (undeformed x, pressure in Pa).
    pub pressure: Vec<(f64, f64)>,
    /// Newton iterations spent reaching this load from the previous one.
    pub iterations: usize,
}

/// The pressure-moment half-width `2 sqrt(Σ p (x - x_c)^2 / Σ p)` of per-node pressures.
pub fn moment_half_width(pressure: &[(f64, f64)]) -> f64 {
    let total: f64 = pressure.iter().map(|p| p.1).sum();
    let xc = pressure.iter().map(|p| p.0 * p.1).sum::<f64>() / total;
    2.0 * (pressure
        .iter()
        .map(|p| p.1 * (p.0 - xc).powi(2))
        .sum::<f64>()
        / total)
        .sqrt()
}

/// The model file of an `nx x ny` mesh.
pub fn model_path(root: &Path, (nx, ny): (usize, usize)) -> std::path::PathBuf {
    root.join(format!("models/contact/hertz_{nx}x{ny}.bg"))
}

/// The Hertz scene of one mesh on the twin, with the indices its measures read.
pub struct HertzScene {
    pub path: std::path::PathBuf,
    pub mesh: (usize, usize),
    pub scene: bgdsl_runtime::Scene,
    fy: usize,
    gap: usize,
    /// The cylinder's vertical displacement state, `touch[roller.y]`.
    pub body_y: usize,
    /// Per top node: undeformed x and the index of its pressure output.
    nodes: Vec<(f64, usize)>,
}

impl HertzScene {
    /// Loads models/contact/hertz_NXxNY.bg's scene `press` (one input, push.y).
    pub fn load(root: &Path, mesh: (usize, usize)) -> Result<Self, String> {
        let path = model_path(root, mesh);
        let model = RuntimeModel::load(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let scene = model.scene("press").ok_or("no scene `press`")?;
        if scene.n_inputs() != 1 {
            return Err(format!("{}: expected one input (push.y)", path.display()));
        }
        let (nx, ny) = mesh;
        let out = |name: &str| {
            (0..scene.n_outputs())
                .find(|&i| scene.output_name(i) == name)
                .ok_or(format!("{}: no output {name}", path.display()))
        };
        let dx = 0.03 / nx as f64;
        let nodes: Vec<(f64, usize)> = (0..=nx)
            .map(|i| {
                Ok((
                    i as f64 * dx,
                    out(&format!("touch.pad.n{}.p", ny * (nx + 1) + i))?,
                ))
            })
            .collect::<Result<_, String>>()?;
        let body_y = (0..scene.n_states())
            .find(|&i| scene.state_name(i) == "touch[roller.y]")
            .ok_or(format!("{}: no state touch[roller.y]", path.display()))?;
        Ok(HertzScene {
            fy: out("touch.fy")?,
            gap: out("touch.min_gap")?,
            body_y,
            nodes,
            path,
            mesh,
            scene,
        })
    }

    /// The measures of the equilibrium `p` at the input `u`, under the load `force`.
    pub fn point(&self, p: &LoadPoint, u: &[f64], force: f64) -> Point {
        let mut y = vec![0.0; self.scene.n_outputs()];
        self.scene.outputs(0.0, &p.x, u, &mut y);
        let pressure: Vec<(f64, f64)> = self.nodes.iter().map(|&(xn, k)| (xn, y[k])).collect();
        Point {
            force,
            a: moment_half_width(&pressure),
            a_hertz: hertz_a(force),
            indentation: -p.x[self.body_y] - START_GAP,
            fy: y[self.fy],
            min_gap: y[self.gap],
            pressure,
            iterations: p.iterations,
        }
    }
}

/// The Newton settings of the Hertz scenes.
pub fn options() -> StaticOptions {
    StaticOptions {
        // The displacements are ~1e-4 m and the barrier's stand-off ~1e-7 m: an absolute
        // 1e-14 m keeps the pressures to about 1e-7 relative.
        tol: 1e-14,
        max_iterations: 60,
        max_bisections: 16,
    }
}

/// The static equilibria of the Hertz scene on an `nx x ny` mesh at the increasing forces
/// `forces` (N, pressing down).
pub fn solve(root: &Path, mesh: (usize, usize), forces: &[f64]) -> Result<Vec<Point>, String> {
    let hs = HertzScene::load(root, mesh)?;
    let scene = &hs.scene;
    let (nx, ny) = mesh;
    let steps: Vec<Vec<f64>> = forces.iter().map(|f| vec![-f]).collect();
    let mut x = vec![0.0; scene.n_states()];
    scene.initial_state(&mut x);
    let opts = options();
    let mut points = Vec::new();
    let mut u0 = vec![0.0];
    for (k, step) in steps.iter().enumerate() {
        let t0 = std::time::Instant::now();
        let (mut p, err) = input_path_from(scene, &u0, std::slice::from_ref(step), &mut x, &opts);
        if let Some(e) = err {
            return Err(format!(
                "{}: load step {} of {}: {e}",
                hs.path.display(),
                k + 1,
                forces.len()
            ));
        }
        eprintln!(
            "  {}x{} step {}: F = {:.4e} N, {} Newton iterations, {:.2} s",
            nx,
            ny,
            k + 1,
            forces[k],
            p[0].iterations,
            t0.elapsed().as_secs_f64()
        );
        points.append(&mut p);
        u0.clone_from(step);
    }
    Ok(points
        .iter()
        .zip(&steps)
        .zip(forces)
        .map(|((p, u), &force)| hs.point(p, u, force))
        .collect())
}

/// The mesh of the curves (force against indentation, the local exponent, the pressure
/// profiles): the finest whose whole load path runs in about a minute on the twin.
pub const CURVE_MESH: (usize, usize) = (96, 32);

/// The meshes of the convergence table.
pub const MESHES: [(usize, usize); 6] = [(6, 2), (12, 4), (24, 8), (48, 16), (96, 32), (192, 64)];

/// The Hertz half-widths relative to the pad's height of the table's loads; the curves run
/// over [`CURVE_WIDTHS`].
pub const TABLE_WIDTHS: [f64; 2] = [0.1, 0.2];

/// Hertz half-widths / h of the curves' loads (force against indentation, the exponent).
pub const CURVE_WIDTHS: [f64; 8] = [0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5];

/// The loads (N) of the Hertz half-widths `widths` (relative to h).
pub fn forces(widths: &[f64]) -> Vec<f64> {
    widths.iter().map(|w| hertz_force(w * H)).collect()
}

/// The local exponents `d ln a / d ln F` between consecutive points, at the geometric mean
/// of their Hertz half-widths relative to h: (a_H / h, exponent).
pub fn local_exponents(points: &[Point]) -> Vec<(f64, f64)> {
    points
        .windows(2)
        .map(|w| {
            (
                (w[0].a_hertz * w[1].a_hertz).sqrt() / H,
                (w[1].a / w[0].a).ln() / (w[1].force / w[0].force).ln(),
            )
        })
        .collect()
}

/// The heading of docs/CONTACT.md's section this study writes.
pub const SECTION: &str = "## Hertz limit";

/// One mesh's run: the table's loads and, on the finest meshes, the curve's.
pub struct MeshRun {
    pub mesh: (usize, usize),
    pub points: Vec<Point>,
    pub seconds: f64,
}

fn fmt_table(runs: &[MeshRun]) -> String {
    let mut t = String::from("| mesh | element (mm) |");
    for w in TABLE_WIDTHS {
        t.push_str(&format!(" a / a_H at a_H = {w} h |"));
    }
    t.push_str(" stand-off at a_H = 0.2 h (m) | Newton iterations |\n| --- | --- |");
    for _ in TABLE_WIDTHS {
        t.push_str(" --- |");
    }
    t.push_str(" --- | --- |\n");
    for r in runs {
        let at = |w: f64| {
            r.points
                .iter()
                .find(|p| (p.a_hertz / H - w).abs() < 1e-9)
                .expect("the table's loads are solved on every mesh")
        };
        t.push_str(&format!(
            "| {} x {} | {:.4} |",
            r.mesh.0,
            r.mesh.1,
            30.0 / r.mesh.0 as f64
        ));
        for w in TABLE_WIDTHS {
            let p = at(w);
            t.push_str(&format!(" {:.4} |", p.a / p.a_hertz));
        }
        t.push_str(&format!(
            " {:.2e} | {} |\n",
            at(0.2).min_gap,
            r.points.iter().map(|p| p.iterations).sum::<usize>()
        ));
    }
    t
}

/// Runs the study and writes docs/CONTACT.md's section [`SECTION`], docs/figures/hertz.csv
/// and docs/figures/hertz_{width,force,pressure}.{png,svg}; with `check`, writes nothing and
/// fails when the section differs from a fresh run (the timings go to stderr only).
pub fn write_doc(root: &Path, check: bool, meshes: &[(usize, usize)]) -> Result<(), String> {
    let mut runs = Vec::new();
    let curve_mesh = if meshes.contains(&CURVE_MESH) {
        CURVE_MESH
    } else {
        *meshes.last().ok_or("no meshes")?
    };
    for &mesh in meshes {
        let t0 = std::time::Instant::now();
        let widths: Vec<f64> = if mesh == curve_mesh {
            CURVE_WIDTHS.to_vec()
        } else {
            TABLE_WIDTHS.to_vec()
        };
        let points = solve(root, mesh, &forces(&widths))?;
        let seconds = t0.elapsed().as_secs_f64();
        eprintln!(
            "hertz {}x{}: {} loads ({seconds:.1} s)",
            mesh.0,
            mesh.1,
            points.len()
        );
        for p in &points {
            eprintln!(
                "  F = {:.4e} N: a = {:.4e} m, a_H = {:.4e} m ({:.4}), indentation {:.4e} m, min gap {:.2e} m, fy {:.6e}",
                p.force,
                p.a,
                p.a_hertz,
                p.a / p.a_hertz,
                p.indentation,
                p.min_gap,
                p.fy
            );
        }
        runs.push(MeshRun {
            mesh,
            points,
            seconds,
        });
    }
    let fine = runs
        .iter()
        .find(|r| r.mesh == curve_mesh)
        .expect("the curve's mesh ran");
    let exps = local_exponents(&fine.points);
    let mut body = format!("{SECTION}\n\n{INTRO}\n");
    body.push_str(&fmt_table(&runs));
    body.push_str(&format!(
        "\nOn the {} x {} mesh, the local exponent `d ln a / d ln F` between consecutive loads \
         (Hertz: 1/2 on a half-space):\n\n| a_H / h | d ln a / d ln F |\n| --- | --- |\n",
        fine.mesh.0, fine.mesh.1
    ));
    for (w, e) in &exps {
        body.push_str(&format!("| {w:.3} | {e:.4} |\n"));
    }
    body.push_str(&format!("\n{OUTRO}\n"));
    body.push_str(
        "![half-width against force](figures/hertz_width.svg)\n\n\
         ![force against indentation, pressure along the surface](figures/hertz_curves.svg)\n\n",
    );
    println!("{body}");
    if !check {
        figures(root, &runs)?;
        csv(root, &runs)?;
    }
    crate::doc::update(
        &root.join("docs/CONTACT.md"),
        &crate::doc::Block::Section(SECTION),
        &body,
        crate::doc::Missing::End,
        check,
    )
    .map(|_| ())
}

fn csv(root: &Path, runs: &[MeshRun]) -> Result<(), String> {
    let mut text = String::from("nx,ny,force,a,a_hertz,indentation,min_gap,contact_force\n");
    for r in runs {
        for p in &r.points {
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                r.mesh.0,
                r.mesh.1,
                crate::output::fmt_f64(p.force),
                crate::output::fmt_f64(p.a),
                crate::output::fmt_f64(p.a_hertz),
                crate::output::fmt_f64(p.indentation),
                crate::output::fmt_f64(p.min_gap),
                crate::output::fmt_f64(p.fy)
            ));
        }
    }
    crate::output::write_text(&root.join("docs/figures/hertz.csv"), &text).map_err(|e| e.0)
}

fn figures(root: &Path, runs: &[MeshRun]) -> Result<(), String> {
    use crate::plot::{Figure, LinePanel, Panel, Series, cycle_color};
    let fine = runs.iter().max_by_key(|r| r.points.len()).expect("one run");
    let curves: Vec<(String, &[Point])> = runs
        .iter()
        .map(|r| (format!("{} x {}", r.mesh.0, r.mesh.1), &r.points[..]))
        .collect();
    width_figure(
        "Contact half-width (pressure moment) against force",
        &curves,
        &fine.points,
        &root.join("docs/figures/hertz_width"),
    )?;
    let force = LinePanel {
        title: format!(
            "Force against indentation ({} x {})",
            fine.mesh.0, fine.mesh.1
        ),
        x_label: ("indentation".into(), "mm".into()),
        y_label: ("F".into(), "mN".into()),
        series: vec![Series {
            label: "static solve".into(),
            points: fine
                .points
                .iter()
                .map(|p| (p.indentation * 1e3, p.force * 1e3))
                .collect(),
            color: cycle_color(0, &[]),
            markers: true,
            dashed: false,
        }],
    };
    let picks: Vec<(String, &Point)> = [0.1, 0.2, 0.4]
        .iter()
        .filter_map(|w| {
            let p = fine
                .points
                .iter()
                .find(|p| (p.a_hertz / H - w).abs() < 1e-9)?;
            Some((format!("a_H = {w} h"), p))
        })
        .collect();
    let pressure = pressure_series(&picks);
    Figure {
        title: "Cylinder R = 10 mm on the pad: static equilibria".into(),
        columns: 2,
        panels: vec![
            Panel::Lines(force),
            Panel::Lines(LinePanel {
                title: "Pressure along the surface beside Hertz's semi-ellipse".into(),
                x_label: ("x - 15 mm".into(), "mm".into()),
                y_label: ("p".into(), "Pa".into()),
                series: pressure,
            }),
        ],
        size: (1400, 600),
    }
    .save(&root.join("docs/figures/hertz_curves"))
    .map(|_| ())
}

/// The half-width against force on log-log axes, one curve per labelled path (a line where it
/// has more than two points), beside Hertz's at `reference`'s forces; writes `STEM.{png,svg}`.
pub fn width_figure(
    title: &str,
    curves: &[(String, &[Point])],
    reference: &[Point],
    stem: &Path,
) -> Result<(), String> {
    use crate::plot::loglog::{LogLog, Series};
    let mut series: Vec<Series> = curves
        .iter()
        .map(|(label, points)| Series {
            label: label.clone(),
            points: points.iter().map(|p| (p.force, p.a)).collect(),
            line: points.len() > 2,
        })
        .collect();
    series.push(Series {
        label: "Hertz a = sqrt(4 P R / (pi E*))".into(),
        points: reference.iter().map(|p| (p.force, p.a_hertz)).collect(),
        line: true,
    });
    LogLog {
        title: title.into(),
        x_label: "F (N)".into(),
        y_label: "a (m)".into(),
        series,
    }
    .save(stem)
}

/// The pressure along the surface (x about the pad's centre, in mm) at each labelled point,
/// beside Hertz's semi-ellipse `p0 sqrt(1 - x^2 / a_H^2)`, `p0 = 2 P / (π a_H)` (dashed, in
/// the same colour).
pub fn pressure_series(picks: &[(String, &Point)]) -> Vec<crate::plot::Series> {
    use crate::plot::{Series, cycle_color};
    let xc = 0.015;
    let mut pressure = Vec::new();
    for (k, (label, p)) in picks.iter().enumerate() {
        let p0 = 2.0 * (p.force / T) / (std::f64::consts::PI * p.a_hertz);
        pressure.push(Series {
            label: label.clone(),
            points: p
                .pressure
                .iter()
                .filter(|q| (q.0 - xc).abs() <= 2.0 * p.a_hertz)
                .map(|q| ((q.0 - xc) * 1e3, q.1))
                .collect(),
            color: cycle_color(k, &[]),
            markers: true,
            dashed: false,
        });
        pressure.push(Series {
            label: format!("Hertz, {label}"),
            points: (0..=100)
                .map(|i| {
                    let x = -p.a_hertz + 2.0 * p.a_hertz * i as f64 / 100.0;
                    (
                        x * 1e3,
                        p0 * (1.0 - (x / p.a_hertz).powi(2)).max(0.0).sqrt(),
                    )
                })
                .collect(),
            color: cycle_color(k, &[]),
            markers: false,
            dashed: true,
        });
    }
    pressure
}

const INTRO: &str = "\
A frictionless rigid cylinder R = 10 mm pressed into the paper's pad (30 x 10 mm, E = 1000 Pa, \
nu = 0.5, plane stress so E* = E, t = 5 mm, bottom fixed) by a force F on the cylinder, on the \
refined meshes of models/contact/ (written by `models/contact/make.sh`). Each load is a static \
equilibrium found by `bgdsl_studies::statics` (Newton on the twin's equations with its sparse \
Jacobian factorized by faer's sparse LU, load steps in increasing F, a line search that keeps \
every gap > 0). The half-width `a` is the pressure moment `2 sqrt(Σ p (x - x_c)^2 / Σ p)` of the \
per-node pressures about their centre x_c, against Hertz's `a_H = sqrt(4 P R / (π E*))`, \
P = F / t. The barrier is d̂ = 2e-6 m, κ = 1e6 N/m³: its stand-off (the gap at rest under the \
body, about κ d̂² / p) is 1.4e-8 to 3.1e-7 m, under 0.5 % of the indentation at every load \
(docs/figures/hertz.csv: 4e-5 to 1.8e-3 m). \
`cargo run --release -p bgdsl-studies --bin hertz` writes this section; `-- --check` \
compares it with a fresh run.\n";

const OUTRO: &str = "\
Why the exponent falls: Hertz's `a ∝ F^(1/2)` is the half-space's. The pad is a layer of \
height h = 10 mm bonded to a rigid base. While a ≪ h the layer under the contact looks like a \
half-space; as the contact widens relative to h, the rigid base takes the load through a layer \
ever thinner relative to a, which is stiffer than a half-space, so a grows more slowly than \
F^(1/2). In the limit a ≫ h the layer acts like a Winkler foundation (the pressure \
proportional to the local indentation δ − x²/(2R), over h), so δ ∝ a²/R, F ∝ E a³/(R h) and \
a ∝ F^(1/3): the exponent falls from 1/2 towards 1/3. The same layer shows in the pressure: \
at a_H = 0.4 h the peak is about 10 % above Hertz's `p0 = 2 P / (π a_H)` over a narrower \
contact. On the 6 x 2 and 12 x 4 meshes a single node carries the whole load at these \
indentations (its neighbours stay farther than d̂), so the moment width is 0 there. At small \
loads the exponent scatters about 1/2 as nodes enter the contact one by one.\n";

#[cfg(test)]
mod tests {
    use super::*;

    /// Hertz's relation and its inverse, and the moment width of a sampled semi-ellipse
    /// `p0 sqrt(1 - x^2/a^2)`, whose second moment is a^2/4 exactly (so 2 sqrt(a^2/4) = a).
    #[test]
    fn hertz_and_the_moment_width_of_a_semi_ellipse() {
        let a = 1.3e-3;
        assert!((hertz_a(hertz_force(a)) - a).abs() <= 1e-15);
        let n = 200_000;
        let p: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let x = 0.01 - a + 2.0 * a * i as f64 / n as f64;
                (x, (1.0 - ((x - 0.01) / a).powi(2)).max(0.0).sqrt())
            })
            .collect();
        let w = moment_half_width(&p);
        assert!((w - a).abs() <= 1e-6 * a, "{w}");
    }

    /// The static solve of the 24 x 8 Hertz scene: at every load the contact carries the
    /// applied force (the cylinder's equilibrium), no gap closes, the stand-off stays inside
    /// the barrier's reach (2e-6 m) and well under the indentation, and the width grows with
    /// the load.
    #[test]
    fn the_24x8_hertz_scene_carries_its_load() {
        let root = crate::common::workspace_root();
        let points = solve(&root, (24, 8), &forces(&TABLE_WIDTHS)).unwrap();
        assert_eq!(points.len(), 2);
        for p in &points {
            assert!(
                (p.fy - p.force).abs() <= 1e-8 * p.force,
                "{} vs {}",
                p.fy,
                p.force
            );
            assert!(p.min_gap > 0.0 && p.min_gap < 2e-6, "{}", p.min_gap);
            assert!(
                p.min_gap < 1e-3 * p.indentation,
                "{} vs {}",
                p.min_gap,
                p.indentation
            );
        }
        assert!(points[1].a > points[0].a && points[1].indentation > points[0].indentation);
    }
}
