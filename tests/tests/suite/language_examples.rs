//! Every example model in `docs/LANGUAGE.md` is a test: each block fenced as ```` ```bg ````
//! must compile (with the compiler and with the run-time twin), each ```` ```bg,error ````
//! block must be rejected, and the causal dump printed in the reference must be the
//! compiler's. The tutorial's final model is simulated and compared with the closed-form
//! solution of `m x'' + c x' + k x = F`, and the tutorial's Rust code runs here.

use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options, Workspace, integrate};
use bgdsl_codegen::diagnostic::SourceFile;

const DOC: &str = "../docs/LANGUAGE.md";

/// A fenced block of the document: its info string (`bg`, `bg,error`, `text`...), its first
/// line number (1-based, the line after the fence) and its text.
struct Block {
    info: String,
    line: usize,
    text: String,
}

fn blocks() -> Vec<Block> {
    let doc = std::fs::read_to_string(DOC).expect("docs/LANGUAGE.md exists");
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in doc.lines().enumerate() {
        let trimmed = line.trim_start();
        match open.take() {
            None => {
                if let Some(info) = trimmed.strip_prefix("```") {
                    open = Some(Block {
                        info: info.trim().to_string(),
                        line: i + 2,
                        text: String::new(),
                    });
                }
            }
            Some(mut b) => {
                if trimmed == "```" {
                    out.push(b);
                } else {
                    b.text.push_str(line);
                    b.text.push('\n');
                    open = Some(b);
                }
            }
        }
    }
    assert!(open.is_none(), "an unclosed code block in {DOC}");
    out
}

fn model_blocks(info: &str) -> Vec<Block> {
    blocks().into_iter().filter(|b| b.info == info).collect()
}

#[test]
fn every_bg_block_compiles() {
    let ok = model_blocks("bg");
    assert!(ok.len() >= 6, "only {} bg blocks found", ok.len());
    for b in &ok {
        let label = format!("{DOC}:{}", b.line);
        if let Err(d) = bgdsl_codegen::compile_text(&b.text) {
            panic!("{}", SourceFile::new(label, b.text.clone()).render(&d));
        }
        if let Err(d) = bgdsl_runtime::RuntimeModel::from_text(&b.text) {
            panic!(
                "twin: {}",
                SourceFile::new(label, b.text.clone()).render(&d)
            );
        }
        if let Err(d) = bgdsl_codegen::generate_source(&label, &b.text, "language_examples") {
            panic!(
                "emit: {}",
                SourceFile::new(label, b.text.clone()).render(&d)
            );
        }
    }
}

#[test]
fn every_bg_error_block_is_rejected_with_a_located_error() {
    let bad = model_blocks("bg,error");
    assert!(bad.len() >= 5, "only {} bg,error blocks found", bad.len());
    let mut rendered = String::new();
    for (k, b) in bad.iter().enumerate() {
        let label = format!("example{}.bg", k + 1);
        let Err(d) = bgdsl_codegen::compile_text(&b.text) else {
            panic!("the bg,error block at {DOC}:{} compiles", b.line);
        };
        let r = SourceFile::new(label.clone(), b.text.clone()).render(&d);
        assert!(
            r.lines()
                .any(|l| l.starts_with(&format!("{label}:")) && l.contains(": error: ")),
            "{DOC}:{}: no FILE:LINE:COL error in\n{r}",
            b.line
        );
        rendered.push_str(&r);
        rendered.push('\n');
    }
    // The messages, for review: each should name the problem at the right place.
    insta::assert_snapshot!("language_error_examples", rendered);
}

/// The reference's RC causal dump is the compiler's, character for character.
#[test]
fn the_documented_causal_dump_is_the_compilers() {
    let all = blocks();
    let rc = all
        .iter()
        .find(|b| b.info == "bg" && b.text.contains("model rc {"))
        .expect("the rc example");
    let dump = all
        .iter()
        .find(|b| b.info == "text" && b.text.starts_with("model rc\n"))
        .expect("the rc causal dump");
    let compiled = bgdsl_codegen::compile_text(&rc.text).unwrap();
    assert_eq!(compiled.causal_dump(), dump.text);
}

/// The breakpoints and `∂f/∂t` the reference states for its `rc_switched` example (section
/// 1.11), in the twin: `dq/dt = V(t) - q`, so `∂f/∂t = V'(t)`.
#[test]
fn the_documented_breakpoints_and_time_derivative_are_the_compilers() {
    let block = blocks()
        .into_iter()
        .find(|b| b.info == "bg" && b.text.contains("model rc_switched {"))
        .expect("the rc_switched example");
    let model = bgdsl_runtime::RuntimeModel::from_text(&block.text).unwrap();
    let scene = model.scene("nominal").unwrap();
    assert_eq!(scene.breakpoints(), [0.5, 1.0, 1.3, 2.0, 2.5]);
    for k in 0..=400 {
        let t = k as f64 * 0.01;
        let ramp = if (2.0..2.5).contains(&t) { 0.2 } else { 0.0 };
        let want = ramp + 0.5 * (5.0 * t).cos();
        let mut d = [0.0];
        assert!(scene.time_derivative(t, &[0.3], &[], &mut d));
        assert!((d[0] - want).abs() < 1e-15, "t = {t}: {} vs {want}", d[0]);
    }
}

/// The tutorial's last model, run in the twin with the library's RK4, against the closed form
/// of the underdamped oscillator `m x'' + c x' + k x = F`, `x(0) = 0.05`, `x'(0) = 0`.
#[test]
fn the_tutorial_model_oscillates_as_the_textbook_says() {
    let text = model_blocks("bg")
        .into_iter()
        .rfind(|b| b.text.contains("model msd {"))
        .expect("the tutorial model")
        .text;
    let rt = bgdsl_runtime::RuntimeModel::from_text(&text).unwrap();
    assert_eq!(rt.scene_names(), ["nominal", "undamped", "driven"]);
    let sc = rt.scene("nominal").unwrap();
    let (m, k, c, f) = (2.0f64, 50.0f64, 3.0f64, 1.0f64);
    let (w0, zeta) = ((k / m).sqrt(), c / (2.0 * (k * m).sqrt()));
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let x_eq = f / k;
    let exact = |t: f64| {
        // x = x_eq + e^{-zeta w0 t} (A cos wd t + B sin wd t), A = x0 - x_eq, B from x'(0) = 0.
        let a = 0.05 - x_eq;
        let b = zeta * w0 * a / wd;
        x_eq + (-zeta * w0 * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin())
    };
    let mut x = vec![0.0; sc.n_states()];
    sc.initial_state(&mut x);
    let method = Method::Rk4;
    let mut work = vec![0.0; method.workspace_len(sc.n_states(), sc.jacobian_nnz(), sc.n_inputs())];
    let mut iwork = vec![0; method.index_workspace_len(sc.n_states())];
    let opts = Options {
        h: Some(1e-3),
        ..Options::default()
    };
    let mut err = bgdsl_tests::ColumnErr::new(1);
    integrate(
        &sc,
        method,
        &Grid::up_to(0.0, 10.0, 0.01),
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |t, x| err.push(&[x[1]], &[exact(t)]),
    )
    .unwrap();
    assert!(err.worst() <= 1e-9, "spring.q off by {:e}", err.worst());
}

bgdsl::model!(file = "../models/mass_spring_damper.bg");

/// The tutorial's Rust code, on the textbook file of the same model.
#[test]
fn the_tutorial_rust_code_runs() {
    use mass_spring_damper::nominal as msd;
    let sys = msd::Scene;
    let mut x = msd::X0;
    let method = Method::Rk4;
    let grid = Grid::up_to(0.0, 10.0, 0.01);
    let mut work = vec![0.0; method.workspace_len(msd::N, msd::JAC_NNZ, 0)];
    let mut iwork = vec![0; method.index_workspace_len(msd::N)];
    let mut y = [0.0; msd::NY];
    let mut energies = Vec::new();
    let k_energy = msd::OUTPUT_NAMES
        .iter()
        .position(|n| *n == "energy")
        .unwrap();
    integrate(
        &sys,
        method,
        &grid,
        &Options::default(),
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |t, x| {
            msd::outputs(t, x.try_into().unwrap(), &[], &mut y);
            energies.push(y[k_energy]);
        },
    )
    .expect("integration succeeds");
    assert_eq!(energies.len(), 1001);
    // Damped and pushed by a constant 1 N: it settles at q = F/k = 0.02 m with energy
    // k q^2 / 2 = 0.01 J.
    assert!((x[1] - 0.02).abs() < 1e-4, "q(10) = {}", x[1]);
    assert!((energies[1000] - 0.01).abs() < 1e-4);
    assert!((energies[0] - 0.5 * 50.0 * 0.05 * 0.05).abs() < 1e-15);
}

/// The oscillator's complex pair as a 2 x 2 modal block: 1000 modal steps of 0.01 s follow the
/// damped oscillator solved by hand, and the undamped one is a rotation that keeps the energy.
#[test]
fn modal_blocks_follow_the_oscillator_by_hand() {
    use mass_spring_damper::{nominal, undamped};
    assert_eq!((nominal::MODAL_PAIRS, undamped::MODAL_PAIRS), (1, 1));
    // m q'' + c q' + k q = F, q(0) = 0.05, q'(0) = 0: w0 = 5, zeta = 0.15, q_ss = F / k.
    let (w0, zeta, qss, q0) = (5.0_f64, 0.15_f64, 0.02, 0.05);
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let damped = |t: f64| {
        let a = q0 - qss;
        qss + (-zeta * w0 * t).exp() * (a * (wd * t).cos() + zeta * w0 * a / wd * (wd * t).sin())
    };
    type Modal = (
        fn(&[f64; 2], &mut [f64; 2]),
        fn(&mut [f64; 2], &[f64; 0]),
        fn(usize, &[f64; 2]) -> Option<f64>,
    );
    type Scene<'a> = (&'a str, [f64; 2], Modal, &'a dyn Fn(f64) -> f64);
    let scenes: [Scene; 2] = [
        (
            "nominal",
            nominal::X0,
            (nominal::to_modal, nominal::modal_step, nominal::modal_state),
            &damped,
        ),
        (
            "undamped",
            undamped::X0,
            (
                undamped::to_modal,
                undamped::modal_step,
                undamped::modal_state,
            ),
            &|t: f64| q0 * (w0 * t).cos(),
        ),
    ];
    for (name, x0, (to_modal, step, state), q_by_hand) in scenes {
        let mut z = [0.0; 2];
        to_modal(&x0, &mut z);
        let mut worst = 0.0_f64;
        for k in 1..=1000 {
            step(&mut z, &[]);
            let q = state(1, &z).unwrap();
            worst = worst.max((q - q_by_hand(0.01 * k as f64)).abs() / q0);
        }
        assert!(
            worst <= 1e-12,
            "{name}: spring.q off the hand solution by {worst:e}"
        );
    }
}
