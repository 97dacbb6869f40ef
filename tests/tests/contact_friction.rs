//! Friction on the contact (issue 10, docs/CONTACT.md): the regularized Coulomb R-field on
//! the slip velocity of each candidate of a contact field, checked against independent
//! references on `models/contact_slide.bg`.

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use bgdsl_runtime::RuntimeModel;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

bgdsl::model!(file = "../models/contact_slide.bg");

const SLIDE: &str = include_str!("../../models/contact_slide.bg");
const ROLLING: &str = include_str!("../../models/contact_rolling.bg");

const MU: f64 = 0.5;
const EPS_V: f64 = 1e-5;

fn twin(text: &str, scene: &str) -> bgdsl_runtime::Scene {
    RuntimeModel::from_text(text)
        .unwrap_or_else(|e| panic!("contact model loads: {e}"))
        .scene(scene)
        .expect("scene")
}

fn output_index(s: &dyn System<f64>, name: &str) -> usize {
    (0..s.n_outputs())
        .find(|&i| s.output_name(i) == name)
        .unwrap_or_else(|| panic!("output {name}"))
}

/// Every sample of a run: (t, outputs, state).
type Samples = Vec<(f64, Vec<f64>, Vec<f64>)>;

fn run(s: &dyn System<f64>, method: Method, grid: &Grid, rtol: f64) -> Result<Samples, Error> {
    let n = s.n_states();
    let opts = Options {
        rtol,
        atol: 1e-14,
        max_steps: 2_000_000,
        ..Options::DEFAULT
    };
    let mut x = vec![0.0; n];
    s.initial_state(&mut x);
    let (mut real, mut index) = (
        vec![0.0; method.workspace_len(n, s.jacobian_nnz(), 0)],
        vec![0; method.index_workspace_len(n)],
    );
    let mut out = Vec::new();
    integrate(
        s,
        method,
        grid,
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut real, &mut index),
        |t, x| {
            let mut y = vec![0.0; s.n_outputs()];
            s.outputs(t, x, &[], &mut y);
            out.push((t, y, x.to_vec()));
        },
    )?;
    Ok(out)
}

#[test]
fn explore() {
    let s = contact_slide::slide::Scene;
    let grid = Grid::new(0.0, 0.01, 400);
    let samples = run(&s, Method::Rodas4, &grid, 1e-8).expect("runs");
    let names: Vec<String> = (0..s.n_outputs())
        .map(|i| s.output_name(i).to_string())
        .collect();
    for (t, y, _) in samples.iter().step_by(20) {
        let line: Vec<String> = names
            .iter()
            .zip(y)
            .filter(|(n, _)| !n.contains(".n"))
            .map(|(n, v)| format!("{n}={v:.4e}"))
            .collect();
        eprintln!("t={t:.2} {}", line.join(" "));
    }
}

#[test]
fn explore_rolling() {
    let s = twin(ROLLING, "roll");
    let grid = Grid::new(0.0, 0.01, 400);
    let samples = run(&s, Method::Rodas4, &grid, 1e-8).expect("runs");
    let names: Vec<String> = (0..s.n_outputs())
        .map(|i| s.output_name(i).to_string())
        .collect();
    for (t, y, _) in samples.iter().step_by(20) {
        let line: Vec<String> = names
            .iter()
            .zip(y)
            .filter(|(n, _)| !n.contains(".n"))
            .map(|(n, v)| format!("{n}={v:.4e}"))
            .collect();
        eprintln!("t={t:.2} {}", line.join(" "));
    }
}
