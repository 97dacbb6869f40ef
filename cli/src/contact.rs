//! `bgsim contact`: the contact study (`bgdsl_studies::contact_study`, docs/CONTACT.md "The
//! contact study") into a directory: force against prescribed indentations on the Hertz
//! meshes, the half-width on log-log axes with its local exponent, the pressure beside Hertz,
//! and the deformed mesh of the sliding and rolling scenes.

use std::path::PathBuf;
use std::time::Instant;

use bgdsl_studies::contact_study;

use crate::{CliResult, Failure};

#[derive(clap::Args, Debug)]
#[command(
    about = "Contact study: force against indentation, contact width, pressure, sliding and rolling",
    long_about = "The contact study of docs/CONTACT.md: on the Hertz meshes \
        (models/contact/hertz_NXxNY.bg) the cylinder is pressed by prescribed indentations \
        (the static solve holds its displacement; the force is the reaction), giving force \
        against indentation, the pressure-moment half-width against force with its local \
        exponent d ln a / d ln F, and the pressure along the surface beside Hertz's \
        semi-ellipse; then the sliding and rolling scenes (models/contact_slide.bg, \
        models/contact_rolling.bg) run with rodas4 on the run-time twin and are drawn at four \
        times. Writes DIR/contact_force.csv and DIR/contact_{indentation,width,slide,roll}.\
        {png,svg}, each file whole."
)]
pub struct Args {
    /// Directory for the CSV and the figures (created when missing).
    #[arg(long)]
    pub out: PathBuf,
    /// A Hertz mesh NXxNY to run (repeatable; one of models/contact/hertz_*.bg); default
    /// 24x8 and 48x16.
    #[arg(long, value_name = "NXxNY")]
    pub mesh: Vec<String>,
    /// Leave out the sliding and rolling scenes.
    #[arg(long)]
    pub no_scenes: bool,
}

/// Parses `NXxNY` into the mesh's cells, naming the files that exist when there is none.
fn parse_mesh(root: &std::path::Path, arg: &str) -> Result<(usize, usize), Failure> {
    let known = || {
        let mut names: Vec<String> = std::fs::read_dir(root.join("models/contact"))
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                Some(n.strip_prefix("hertz_")?.strip_suffix(".bg")?.to_string())
            })
            .collect();
        names.sort();
        names.join(", ")
    };
    let mesh = arg
        .split_once('x')
        .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)));
    match mesh {
        Some(m) if bgdsl_studies::hertz::model_path(root, m).is_file() => Ok(m),
        _ => Err(Failure(format!(
            "--mesh {arg}: error: no Hertz mesh `{arg}`; the meshes of models/contact/: {}",
            known()
        ))),
    }
}

pub fn run(args: &Args) -> CliResult {
    let start = Instant::now();
    let root = bgdsl_studies::common::workspace_root();
    let meshes = if args.mesh.is_empty() {
        contact_study::DEFAULT_MESHES.to_vec()
    } else {
        args.mesh
            .iter()
            .map(|m| parse_mesh(&root, m))
            .collect::<Result<_, _>>()?
    };
    let s = contact_study::run(&root, &args.out, &meshes, !args.no_scenes).map_err(Failure)?;
    for f in &s.files {
        println!("{}", f.display());
    }
    for c in &s.curves {
        let last = c.points.last().expect("a curve has points");
        println!(
            "hertz {}x{}: {} indentations in {:.1} s; at {:.3e} m F = {:.6e} N, a = {:.4e} m \
             (Hertz {:.4e}); the force-driven solve at that F: indentation {:.6e} m",
            c.mesh.0,
            c.mesh.1,
            c.points.len(),
            c.seconds,
            last.indentation,
            last.force,
            last.a,
            last.a_hertz,
            c.forced_indentation
        );
    }
    for f in &s.scenes {
        println!("{}: smallest sampled gap {:.3e} m", f.title, f.min_gap);
    }
    println!(
        "bgsim contact: {} files in {:.1} s",
        s.files.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
