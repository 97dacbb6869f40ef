//! Large deformation of the fingertip: r4's static deflection against the load, for the
//! linear CST and the Neo-Hookean CST (docs/FEM.md, "Linear and Neo-Hookean under load").
//!
//! The scenes are the paper's (CONVENTIONS §1) in models/large_deformation/, their `press`
//! scene with the r4 load as an input, on the 6 x 2 mesh and on the 24 x 8 refinement (r4
//! stays the top node at x = 15 mm). Each curve is a load
//! path of static equilibria ([`crate::statics::load_path`]) from case1's load / 100 to 300
//! times it; the linear curve is `K^-1 F` at every load, the Neo-Hookean one follows the
//! tangent stiffness until an element would invert (`J <= 0`) or the path stops.

use crate::plot::loglog::{LogLog, Series};
use crate::statics::{StaticError, StaticOptions, load_path};
use bgdsl::System;
use bgdsl_runtime::RuntimeModel;
use std::fmt::Write as _;
use std::path::Path;

/// case1's load at r4 (N, downwards).
pub const CASE1: f64 = 0.01;

/// The load factors of the table (multiples of case1).
pub const TABLE_FACTORS: [f64; 5] = [0.001, 1.0, 10.0, 100.0, 300.0];

/// The materials compared: (label, the file stem in models/large_deformation/).
pub const MATERIALS: [(&str, &str); 2] = [("linear", "linear"), ("Neo-Hookean", "neo_hookean")];

/// The meshes: (cells in x, cells in y).
pub const MESHES: [(usize, usize); 2] = [(6, 2), (24, 8)];

/// The model file of a material on an `nx x ny` mesh (written by
/// models/large_deformation/make.sh): the fingertip with scenes case1, x10, x100, x300 and
/// `press`, whose r4 load is an input.
pub fn model_path(root: &Path, stem: &str, (nx, ny): (usize, usize)) -> std::path::PathBuf {
    root.join(format!("models/large_deformation/{stem}_{nx}x{ny}.bg"))
}

/// One load-deflection curve.
#[derive(Clone, Debug)]
pub struct Curve {
    pub material: &'static str,
    pub mesh: (usize, usize),
    /// (load factor, r4's ux, r4's uy) at every converged point.
    pub points: Vec<(f64, f64, f64)>,
    /// Why the path stopped before the last factor, if it did.
    pub stopped: Option<StaticError>,
}

impl Curve {
    /// uy at load factor `s`, when the path reached it.
    pub fn uy_at(&self, s: f64) -> Option<f64> {
        self.points.iter().find(|p| p.0 == s).map(|p| p.2)
    }
}

/// The load factors of a curve: 40 per decade from 1e-3 to 300, with the table's exactly.
pub fn factors() -> Vec<f64> {
    let mut f: Vec<f64> = (0..=220)
        .map(|k| 10f64.powf(-3.0 + k as f64 / 40.0))
        .filter(|&s| s < 300.0)
        .collect();
    f.extend(TABLE_FACTORS);
    f.sort_by(f64::total_cmp);
    f.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    f
}

/// Runs one curve on the twin.
pub fn curve(
    root: &Path,
    material: (&'static str, &str),
    mesh: (usize, usize),
) -> Result<Curve, String> {
    let path = model_path(root, material.1, mesh);
    let model = RuntimeModel::load(&path).map_err(|e| e.to_string())?;
    let scene = model.scene("press").ok_or("no scene `press`")?;
    let find = |name: &str| {
        (0..scene.n_states())
            .find(|&i| scene.state_name(i) == name)
            .ok_or(format!("no state {name}"))
    };
    let (ux, uy) = (find("K[r4.x]")?, find("K[r4.y]")?);
    let (points, stopped) = load_path(
        &scene,
        &[0.0, -CASE1],
        &factors(),
        &StaticOptions::default(),
    );
    Ok(Curve {
        material: material.0,
        mesh,
        points: points
            .iter()
            .map(|p| (p.factor, p.x[ux], p.x[uy]))
            .collect(),
        stopped,
    })
}

/// The smallest load factor at which the two curves' uy differ by `rel` relative to the
/// linear one (linear interpolation in log load between the bracketing points).
pub fn parting(linear: &Curve, hyper: &Curve, rel: f64) -> Option<f64> {
    let mut prev: Option<(f64, f64)> = None;
    for &(s, _, uy) in &hyper.points {
        let lin = linear.uy_at(s)?;
        let d = ((uy - lin) / lin).abs();
        if d >= rel {
            return Some(match prev {
                Some((s0, d0)) if d > d0 => {
                    let w = (rel - d0) / (d - d0);
                    (s0.ln() + w * (s.ln() - s0.ln())).exp()
                }
                _ => s,
            });
        }
        prev = Some((s, d));
    }
    None
}

fn g(v: f64) -> String {
    format!("{v:.4e}")
}

/// The generated block of docs/FEM.md and the figure's series.
pub fn block(curves: &[Curve]) -> String {
    let mut w = String::new();
    let _ = writeln!(
        w,
        "Written by `cargo run --release -p bgdsl-studies --bin large_deformation` (`-- \
         --check` compares); do not edit by hand. r4's vertical displacement uy (m) under a \
         downward load at r4 of `s` times case1's 0.01 N, static equilibrium on the run-time \
         twin.\n"
    );
    let _ = write!(w, "| s | load (N) |");
    for c in curves {
        let _ = write!(w, " {} {}x{} |", c.material, c.mesh.0, c.mesh.1);
    }
    let _ = writeln!(w);
    let _ = writeln!(w, "|{}", " --- |".repeat(2 + curves.len()));
    for s in TABLE_FACTORS {
        let _ = write!(w, "| {s} | {} |", g(s * CASE1));
        for c in curves {
            match c.uy_at(s) {
                Some(uy) => {
                    let _ = write!(w, " {} |", g(uy));
                }
                None => {
                    let _ = write!(w, " (no equilibrium) |");
                }
            }
        }
        let _ = writeln!(w);
    }
    let _ = writeln!(w);
    for pair in curves.chunks(2) {
        let [lin, hyp] = pair else { continue };
        let (nx, ny) = lin.mesh;
        let p1 = parting(lin, hyp, 0.01).map_or("beyond 300".into(), |s| format!("{s:.3}"));
        let p10 = parting(lin, hyp, 0.10).map_or("beyond 300".into(), |s| format!("{s:.3}"));
        let _ = writeln!(
            w,
            "- {nx}x{ny}: the curves part by 1% at s = {p1} and by 10% at s = {p10}."
        );
        if let Some(e) = &hyp.stopped {
            let last = hyp.points.last().map_or(0.0, |p| p.0);
            let why = match e {
                StaticError::Inadmissible { constraint, .. } => format!(
                    "beyond it every Newton step would take `{constraint}` to J <= 0 (an element under the load would invert)"
                ),
                other => other.to_string(),
            };
            let _ = writeln!(w, "  The Neo-Hookean path ends after s = {last:.4}: {why}.");
        }
    }
    w
}

/// The log-log figure of |uy| against the load.
pub fn figure(curves: &[Curve], stem: &Path) -> Result<(), String> {
    LogLog {
        title: "r4's deflection against the load at r4 (fingertip, static)".into(),
        x_label: "load at r4 (N)".into(),
        y_label: "|uy| at r4 (m)".into(),
        series: curves
            .iter()
            .map(|c| Series {
                label: format!("{} {}x{}", c.material, c.mesh.0, c.mesh.1),
                points: c
                    .points
                    .iter()
                    .map(|&(s, _, uy)| (s * CASE1, uy.abs()))
                    .collect(),
                line: true,
            })
            .collect(),
    }
    .save(stem)
}

/// The heading of docs/FEM.md's section this study writes.
pub const SECTION: &str = "## Linear and Neo-Hookean under load";

/// Runs every curve and writes docs/FEM.md's section [`SECTION`] and
/// docs/figures/large_deformation.{png,svg}; with `check`, writes nothing and fails when the
/// section differs from a fresh run.
pub fn write_doc(root: &Path, check: bool) -> Result<(), String> {
    let mut curves = Vec::new();
    for mesh in MESHES {
        for m in MATERIALS {
            let t = std::time::Instant::now();
            let c = curve(root, m, mesh)?;
            eprintln!(
                "{} {}x{}: {} points{} ({:.1} s)",
                m.0,
                mesh.0,
                mesh.1,
                c.points.len(),
                c.stopped
                    .as_ref()
                    .map_or(String::new(), |e| format!(", stopped: {e}")),
                t.elapsed().as_secs_f64()
            );
            curves.push(c);
        }
    }
    let body = format!(
        "{SECTION}\n\n{INTRO}\n{}\n![r4's deflection against the load](figures/large_deformation.svg)\n\n",
        block(&curves)
    );
    println!("{body}");
    if !check {
        figure(&curves, &root.join("docs/figures/large_deformation"))?;
    }
    crate::doc::update(
        &root.join("docs/FEM.md"),
        &crate::doc::Block::Section(SECTION),
        &body,
        crate::doc::Missing::End,
        check,
    )
    .map(|_| ())
}

/// The section's fixed introduction (the figures below it are the run's).
const INTRO: &str = "\
The fingertip of CONVENTIONS §1 (6 x 2, and its 24 x 8 refinement with r4 at the same place) \
as linear CST and as Neo-Hookean CST (plane stress, nu = 0.5: `W = mu/2 (tr C + J^-2 - 3)`), \
models/large_deformation/, loaded at r4 by `s` times case1's 0.01 N downwards. Each curve is a \
path of static equilibria, `f(x) = 0` by Newton on the scene's Jacobian with load stepping \
(`bgdsl_studies::statics`): the linear one is `K^-1 F` at every load, the Neo-Hookean one \
follows the tangent stiffness, with a line search that never lets an element reach `J <= 0`.

Where they part: the two agree while r4's deflection is small against the elements (the \
relative difference grows linearly with the load, the first nonlinear term), and part by 10 % \
once it is a millimetre or so, about a quarter of an element on 6 x 2. Beyond, the Neo-Hookean pad \
stiffens as the material under the load is squeezed (`J^-2` grows without bound as an \
element's area goes to zero) and its deflection saturates below the pad's 10 mm thickness, \
while the linear CST goes on proportionally, through the rigid base (0.66 m at 300 times \
case1): the linear model means nothing there. The finer mesh is softer under a point load (a \
point load's displacement grows without bound as a 2-D mesh is refined), so its curves part \
earlier, and at about 160 times case1 an element under the load cannot carry more without \
inverting: a point load that large is not a physical load; a contact spreading it is \
(docs/CONTACT.md).\n";

#[cfg(test)]
mod tests {
    use super::*;

    /// The linear curve is exactly proportional to the load, and its case1 point is
    /// CONVENTIONS §1's K^-1 F.
    #[test]
    fn linear_curve_is_proportional() {
        let c = curve(&crate::common::workspace_root(), MATERIALS[0], (6, 2)).unwrap();
        assert!(c.stopped.is_none());
        let uy1 = c.uy_at(1.0).unwrap();
        assert!((uy1 - -2.19573e-3).abs() < 1e-5 * 2.19573e-3, "{uy1}");
        for &(s, _, uy) in &c.points {
            assert!(
                (uy - s * uy1).abs() <= 1e-9 * (s * uy1).abs(),
                "s = {s}: {uy}"
            );
        }
    }
}
