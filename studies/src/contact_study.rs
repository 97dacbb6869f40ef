//! `bgsim contact`: the contact study of docs/CONTACT.md ("The contact study"; issue 10).
//!
//! - Force against indentation on the Hertz meshes (models/contact/hertz_NXxNY.bg), by
//!   prescribed indentations: the cylinder's displacement held at each depth
//!   ([`crate::statics::hold_path`]), its push at zero, the force the reaction.
//! - The contact half-width against that force on log-log axes, with the local exponent
//!   `d ln a / d ln F` ([`crate::hertz::local_exponents`]).
//! - The pressure along the surface at three depths beside Hertz's semi-ellipse
//!   ([`crate::hertz::pressure_series`]).
//! - The deformed mesh under the body at four times of the sliding and rolling scenes
//!   (models/contact_slide.bg, models/contact_rolling.bg), rodas4 on the run-time twin.
//!
//! Every file is written whole (temp file, then rename: [`crate::output`]).

use crate::hertz::{self, HertzScene, Point};
use crate::plot::{DeformedMesh, Figure, LinePanel, MeshPanel, Panel, Series, cycle_color};
use crate::statics::{Hold, hold_path};
use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options};
use bgdsl_codegen::sema::model::{Law, Profile};
use bgdsl_runtime::RuntimeModel;
use std::path::{Path, PathBuf};

/// The meshes run by default: those whose whole indentation path takes well under a minute.
pub const DEFAULT_MESHES: [(usize, usize); 2] = [(24, 8), (48, 16)];

/// The prescribed indentations (m): the cylinder's lowest point below the undeformed top.
pub const DEPTHS: [f64; 8] = [
    0.05e-3, 0.1e-3, 0.2e-3, 0.3e-3, 0.5e-3, 0.75e-3, 1.0e-3, 1.5e-3,
];

/// The depths of the pressure profiles (indices into [`DEPTHS`]).
const PRESSURE_AT: [usize; 3] = [2, 4, 6];

/// The dynamic scenes drawn: model file, scene.
pub const SCENES: [(&str, &str); 2] = [
    ("models/contact_slide.bg", "slide"),
    ("models/contact_rolling.bg", "roll"),
];

/// The times of the sliding and rolling figures (s).
pub const FIGURE_TIMES: [f64; 4] = [1.0, 2.0, 3.0, 4.0];

/// One mesh's indentation path.
pub struct Curve {
    pub mesh: (usize, usize),
    /// One per depth of [`DEPTHS`] reached; `force` is minus the hold's reaction.
    pub points: Vec<Point>,
    /// The indentation the force-driven solve ([`hertz::solve`]) reaches under the last
    /// point's force, beside the held one (a check of the two paths).
    pub forced_indentation: f64,
    pub seconds: f64,
}

/// The static equilibria of the Hertz scene of `mesh` at the indentations `depths`.
pub fn indentation_path(
    root: &Path,
    mesh: (usize, usize),
    depths: &[f64],
) -> Result<Vec<Point>, String> {
    let hs = HertzScene::load(root, mesh)?;
    let holds = [Hold {
        state: hs.body_y,
        values: depths.iter().map(|d| -(hertz::START_GAP + d)).collect(),
    }];
    let mut x = vec![0.0; hs.scene.n_states()];
    hs.scene.initial_state(&mut x);
    let (points, err) = hold_path(&hs.scene, &[], &holds, &mut x, &hertz::options());
    if let Some(e) = err {
        return Err(format!(
            "{}: indentation {} of {}: {e}",
            hs.path.display(),
            points.len() + 1,
            depths.len()
        ));
    }
    Ok(points
        .iter()
        .map(|p| hs.point(p, &[0.0], -p.reactions[0]))
        .collect())
}

/// Runs the indentation paths on `meshes` and checks each against the force-driven solve at
/// its last point's force.
pub fn curves(
    root: &Path,
    meshes: &[(usize, usize)],
    depths: &[f64],
) -> Result<Vec<Curve>, String> {
    meshes
        .iter()
        .map(|&mesh| {
            let t0 = std::time::Instant::now();
            let points = indentation_path(root, mesh, depths)?;
            let last = points.last().ok_or("no depths")?;
            let forced = hertz::solve(root, mesh, &[last.force])?;
            Ok(Curve {
                mesh,
                forced_indentation: forced[0].indentation,
                points,
                seconds: t0.elapsed().as_secs_f64(),
            })
        })
        .collect()
}

/// The local exponents `d ln a / d ln F` between consecutive points where both have a
/// width (on a coarse mesh a single node carries the first loads: `a = 0`).
fn exponents(points: &[Point]) -> Vec<Option<(f64, f64)>> {
    points
        .windows(2)
        .zip(hertz::local_exponents(points))
        .map(|(w, e)| (w[0].a > 1e-12 && w[1].a > 1e-12).then_some(e))
        .collect()
}

/// The rows of `contact_force.csv`.
fn csv(curves: &[Curve]) -> String {
    use crate::output::fmt_f64;
    let mut text =
        String::from("nx,ny,indentation,force,a,a_hertz,min_gap,local_exponent,newton\n");
    for c in curves {
        let exps = exponents(&c.points);
        for (k, p) in c.points.iter().enumerate() {
            let e = k
                .checked_sub(1)
                .and_then(|j| exps[j])
                .map_or(String::new(), |e| fmt_f64(e.1));
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{e},{}\n",
                c.mesh.0,
                c.mesh.1,
                fmt_f64(p.indentation),
                fmt_f64(p.force),
                fmt_f64(p.a),
                fmt_f64(p.a_hertz),
                fmt_f64(p.min_gap),
                p.iterations
            ));
        }
    }
    text
}

fn label(mesh: (usize, usize)) -> String {
    format!("{} x {}", mesh.0, mesh.1)
}

/// Force against indentation, the local exponent, the pressure profiles (one figure), and
/// the half-width against force on log-log axes.
fn static_figures(out: &Path, curves: &[Curve]) -> Result<(), String> {
    let line = |k: usize, label: String, points: Vec<(f64, f64)>| Series {
        label,
        points,
        color: cycle_color(k, &[]),
        markers: true,
        dashed: false,
    };
    let force = curves
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let pts = c
                .points
                .iter()
                .map(|p| (p.indentation * 1e3, p.force * 1e3));
            line(k, label(c.mesh), pts.collect())
        })
        .collect();
    let exponent = curves
        .iter()
        .enumerate()
        .map(|(k, c)| {
            line(
                k,
                label(c.mesh),
                exponents(&c.points).into_iter().flatten().collect(),
            )
        })
        .collect();
    let fine = curves.last().ok_or("no meshes")?;
    let picks: Vec<(String, &Point)> = PRESSURE_AT
        .iter()
        .filter_map(|&i| fine.points.get(i))
        .map(|p| (format!("{:.2} mm", p.indentation * 1e3), p))
        .collect();
    Figure {
        title: "Cylinder R = 10 mm pressed into the pad by prescribed indentations".into(),
        columns: 3,
        panels: vec![
            Panel::Lines(LinePanel {
                title: "Force against indentation".into(),
                x_label: ("indentation".into(), "mm".into()),
                y_label: ("F".into(), "mN".into()),
                series: force,
            }),
            Panel::Lines(LinePanel {
                title: "Local exponent d ln a / d ln F (Hertz: 1/2)".into(),
                x_label: ("a_H / h".into(), "1".into()),
                y_label: ("d ln a / d ln F".into(), "1".into()),
                series: exponent,
            }),
            Panel::Lines(LinePanel {
                title: format!("Pressure beside Hertz ({})", label(fine.mesh)),
                x_label: ("x - 15 mm".into(), "mm".into()),
                y_label: ("p".into(), "Pa".into()),
                series: hertz::pressure_series(&picks),
            }),
        ],
        size: (1800, 560),
    }
    .save(&out.join("contact_indentation"))?;
    let labelled: Vec<(String, &[Point])> = curves
        .iter()
        .map(|c| (label(c.mesh), &c.points[..]))
        .collect();
    hertz::width_figure(
        "Half-width (pressure moment) against the indentation's force",
        &labelled,
        &fine.points,
        &out.join("contact_width"),
    )
}

/// A dynamic scene sampled at a few times: the mesh, its deformed nodes, the body.
pub struct Frames {
    pub title: String,
    pub times: Vec<f64>,
    pub triangles: Vec<[usize; 3]>,
    pub undeformed: Vec<[f64; 2]>,
    /// Per time: node positions.
    pub nodes: Vec<Vec<[f64; 2]>>,
    /// Per time: the body's profile (the part near the pad), as a polyline.
    pub profile: Vec<Vec<[f64; 2]>>,
    pub min_gap: f64,
}

/// Runs `scene` of `file` with rodas4 (rtol 1e-6) on the twin and samples it every `dt` up
/// to `dt n`.
pub fn frames(root: &Path, file: &str, scene: &str, dt: f64, n: usize) -> Result<Frames, String> {
    let path = root.join(file);
    let model = RuntimeModel::load(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let sc = model
        .scene(scene)
        .ok_or(format!("{file}: no scene `{scene}`"))?;
    let compiled = model.compiled();
    let mesh = compiled
        .model
        .meshes
        .first()
        .ok_or(format!("{file}: no mesh"))?;
    let contact = compiled
        .scene(scene)
        .and_then(|_| {
            compiled
                .model
                .scenes
                .iter()
                .find(|s| s.name == scene)?
                .laws
                .iter()
                .find_map(|l| match l {
                    Law::Contact(c) => Some(c.clone()),
                    _ => None,
                })
        })
        .ok_or(format!("{file}: scene `{scene}` has no contact"))?;
    let Profile::Circle { radius } = contact.profile else {
        return Err(format!("{file}: the body is not a circle"));
    };
    let state = |name: &str| (0..sc.n_states()).find(|&i| sc.state_name(i).ends_with(name));
    let node_states: Vec<[Option<usize>; 2]> = (0..mesh.mesh.nodes().len())
        .map(|k| {
            // A named node's states are `K[r4.x]`, another's `K[n17.x]`.
            let label = mesh.node_label(k);
            let l = label
                .strip_prefix(&format!("{}.", mesh.name))
                .unwrap_or(&label);
            [state(&format!("[{l}.x]")), state(&format!("[{l}.y]"))]
        })
        .collect();
    let body = |axis: &str| {
        (0..sc.n_states()).find(|&i| {
            let n = sc.state_name(i);
            n.ends_with(&format!(".{axis}]"))
                && !node_states.iter().flatten().flatten().any(|&j| j == i)
        })
    };
    let (bx, by) = (body("x"), body("y"));
    let gap = (0..sc.n_outputs()).find(|&i| sc.output_name(i).ends_with("min_gap"));
    let grid = Grid::new(0.0, dt, n);
    let mut x = vec![0.0; sc.n_states()];
    sc.initial_state(&mut x);
    let opts = Options {
        rtol: 1e-6,
        atol: 1e-12,
        ..Options::DEFAULT
    };
    let mut samples = Vec::new();
    let mut min_gap = f64::INFINITY;
    let mut y = vec![0.0; sc.n_outputs()];
    crate::run::integrate_grid(&sc, Method::Rodas4, &mut x, &grid, &opts, |t, x| {
        if let Some(g) = gap {
            sc.outputs(t, x, &[], &mut y);
            min_gap = min_gap.min(y[g]);
        }
        samples.push((t, x.to_vec()));
    })
    .map_err(|e| format!("{file}: scene `{scene}`: {e}"))?;
    let mut out = Frames {
        title: format!("{file}, scene {scene}"),
        times: Vec::new(),
        triangles: mesh.mesh.triangles().to_vec(),
        undeformed: mesh.mesh.nodes().to_vec(),
        nodes: Vec::new(),
        profile: Vec::new(),
        min_gap,
    };
    let top = mesh
        .mesh
        .nodes()
        .iter()
        .map(|n| n[1])
        .fold(f64::MIN, f64::max);
    for (t, x) in &samples {
        let at = |s: Option<usize>| s.map_or(0.0, |i| x[i]);
        out.nodes.push(
            mesh.mesh
                .nodes()
                .iter()
                .zip(&node_states)
                .map(|(n, s)| [n[0] + at(s[0]), n[1] + at(s[1])])
                .collect(),
        );
        let c = [contact.at[0] + at(bx), contact.at[1] + at(by)];
        // The arc of the circle below 3 mm over the pad's top.
        let arc = (0..=120)
            .map(|i| {
                let a = std::f64::consts::PI * (1.0 + i as f64 / 120.0);
                [c[0] + radius * a.cos(), c[1] + radius * a.sin()]
            })
            .filter(|p| p[1] <= top + 3e-3)
            .collect();
        out.profile.push(arc);
        out.times.push(*t);
    }
    Ok(out)
}

/// The mesh panel of sample `k`.
fn frame_panel(f: &Frames, k: usize) -> Panel {
    Panel::Mesh(MeshPanel {
        title: format!("t = {:.1} s", f.times[k]),
        triangles: f.triangles.clone(),
        undeformed: f.undeformed.clone(),
        deformed: vec![DeformedMesh {
            nodes: f.nodes[k].clone(),
            color: cycle_color(0, &[]),
        }],
        marks: Vec::new(),
        outlines: vec![(f.profile[k].clone(), cycle_color(3, &[]))],
    })
}

/// The samples at `times` of a scene as one figure of mesh panels.
fn frames_figure(f: &Frames, times: &[f64], stem: &Path) -> Result<(), String> {
    let panels = times
        .iter()
        .filter_map(|t| f.times.iter().position(|s| (s - t).abs() < 1e-9))
        .map(|k| frame_panel(f, k))
        .collect();
    Figure {
        title: format!(
            "{}: the deformed mesh (true scale) under the roller",
            f.title
        ),
        columns: 2,
        panels,
        size: (1400, 800),
    }
    .save(stem)
    .map(|_| ())
}

/// Every sample of a scene as one frame of an animated PNG (`delay_ms` a frame).
fn animation(f: &Frames, path: &Path, delay_ms: u16) -> Result<(), String> {
    let size = (640, 300);
    let frames = (0..f.times.len())
        .map(|k| {
            let fig = Figure {
                title: f.title.clone(),
                columns: 1,
                panels: vec![frame_panel(f, k)],
                size,
            };
            crate::plot::render_rgb(&fig, size)
        })
        .collect::<Result<Vec<_>, String>>()?;
    let bytes = crate::plot::apng::encode(size, &frames, delay_ms)?;
    crate::output::write_bytes(path, &bytes).map_err(|e| e.0)
}

/// What a run wrote and measured.
pub struct Summary {
    pub curves: Vec<Curve>,
    pub scenes: Vec<Frames>,
    pub files: Vec<PathBuf>,
}

/// Runs the study into `out` (created when missing): `contact_force.csv`,
/// `contact_indentation.{png,svg}`, `contact_width.{png,svg}` and, with `scenes`,
/// `contact_slide.{png,svg}`, `contact_roll.{png,svg}` and the animated PNG (APNG)
/// `contact_roll_animated.png`.
pub fn run(
    root: &Path,
    out: &Path,
    meshes: &[(usize, usize)],
    scenes: bool,
) -> Result<Summary, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: cannot create: {e}", out.display()))?;
    let curves = curves(root, meshes, &DEPTHS)?;
    crate::output::write_text(&out.join("contact_force.csv"), &csv(&curves)).map_err(|e| e.0)?;
    static_figures(out, &curves)?;
    let mut files = vec![out.join("contact_force.csv")];
    for stem in ["contact_indentation", "contact_width"] {
        files.push(out.join(format!("{stem}.svg")));
        files.push(out.join(format!("{stem}.png")));
    }
    let mut runs = Vec::new();
    if scenes {
        for (file, scene) in SCENES {
            // Samples every 0.2 s for 4 s.
            let f = frames(root, file, scene, 0.2, 20)?;
            let stem = out.join(format!("contact_{scene}"));
            frames_figure(&f, &FIGURE_TIMES, &stem)?;
            files.push(stem.with_extension("svg"));
            files.push(stem.with_extension("png"));
            if scene == "roll" {
                let path = out.join("contact_roll_animated.png");
                animation(&f, &path, 200)?;
                files.push(path);
            }
            runs.push(f);
        }
    }
    Ok(Summary {
        curves,
        scenes: runs,
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The indentation path on the 24 x 8 Hertz mesh: the force grows with the depth, every
    /// gap stays positive, and the force-driven solve at the last force reaches the same
    /// indentation (to 1e-9 relative); the study writes every file.
    #[test]
    fn the_indentation_path_is_monotone_and_matches_the_static_solve() {
        let root = crate::common::workspace_root();
        let depths = [0.1e-3, 0.3e-3, 0.6e-3];
        let c = &curves(&root, &[(24, 8)], &depths).unwrap()[0];
        assert_eq!(c.points.len(), 3);
        for w in c.points.windows(2) {
            assert!(w[1].force > w[0].force && w[1].a >= w[0].a);
        }
        for (p, d) in c.points.iter().zip(depths) {
            assert!((p.indentation - d).abs() <= 1e-15, "{}", p.indentation);
            assert!(
                (p.fy - p.force).abs() <= 1e-9 * p.force,
                "{} vs {}",
                p.fy,
                p.force
            );
            assert!(p.min_gap > 0.0 && p.min_gap < 2e-6);
        }
        let last = c.points.last().unwrap();
        assert!(
            (c.forced_indentation - last.indentation).abs() <= 1e-9 * last.indentation,
            "{} vs {}",
            c.forced_indentation,
            last.indentation
        );
    }

    #[test]
    fn the_study_writes_every_file() {
        let root = crate::common::workspace_root();
        let dir = tempfile::tempdir().unwrap();
        let s = run(&root, dir.path(), &[(6, 2)], true).unwrap();
        if let Ok(keep) = std::env::var("CONTACT_STUDY_KEEP") {
            for f in &s.files {
                std::fs::copy(f, Path::new(&keep).join(f.file_name().unwrap())).unwrap();
            }
        }
        assert_eq!(s.files.len(), 10);
        for f in &s.files {
            let len = std::fs::metadata(f).unwrap().len();
            assert!(len > 500, "{} has {len} bytes", f.display());
        }
        let csv = std::fs::read_to_string(dir.path().join("contact_force.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + DEPTHS.len());
        for f in &s.scenes {
            assert_eq!(f.times.len(), 21);
            assert!(f.min_gap > 0.0, "{}", f.min_gap);
        }
        let anim = std::fs::read(dir.path().join("contact_roll_animated.png")).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(anim))
            .read_info()
            .unwrap();
        assert_eq!(dec.info().animation_control().unwrap().num_frames, 21);
    }
}
