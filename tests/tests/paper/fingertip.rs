//! The paper's fingertip through the whole pipeline: FEM at compile time, SCAP over
//! multibonds, one specialized simulator per scene; checked against the independent figures
//! of CONVENTIONS §1, the run-time twin (interpreted, dense and CSR), and exact solutions.

use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options, Workspace, integrate};
use bgdsl_runtime::{LinearScene, RuntimeModel, Scene};
use bgdsl_tests::{random_vec, rel_err, rng};
use nalgebra::DVector;
use std::path::Path;

use crate::models::fingertip;

const SCENES: [&str; 5] = ["case1", "case3_undamped", "case3_damped", "case4", "case5"];

fn twin() -> RuntimeModel {
    RuntimeModel::load(Path::new("../models/fingertip.bg")).expect("fingertip.bg loads")
}

fn generated(name: &str) -> &'static dyn System {
    fingertip::scene(name).unwrap_or_else(|| panic!("unknown scene {name}"))
}

fn output(sys: &dyn System, x: &[f64], name: &str) -> f64 {
    let mut y = vec![0.0; sys.n_outputs()];
    sys.outputs(0.0, x, &[], &mut y);
    let k = (0..sys.n_outputs())
        .find(|&k| sys.output_name(k) == name)
        .expect("output exists");
    y[k]
}

/// The static solution of a linear scene: A x = -c.
fn static_state(lin: &LinearScene) -> DVector<f64> {
    lin.a_dense()
        .lu()
        .solve(&(-lin.c()))
        .expect("A is invertible for a supported pad")
}

#[test]
fn state_has_the_free_dofs_only() {
    assert_eq!(
        fingertip::case1::N,
        56,
        "28 free displacements and 28 free momenta"
    );
    assert_eq!(
        fingertip::case1::NU,
        0,
        "the paper's loads are constants folded in"
    );
    assert_eq!(fingertip::SCENES, SCENES);
    // Kf has 230 nonzeros (CONVENTIONS §1); dq/dp adds 28 and the dashpots another 28.
    assert_eq!(fingertip::case1::JAC_NNZ, 230 + 28 + 28);
    assert_eq!(fingertip::case3_undamped::JAC_NNZ, 230 + 28);
}

#[test]
fn case1_static_deflection_matches_design() {
    let lin = LinearScene::dense(twin().scene("case1").unwrap()).unwrap();
    let x = static_state(&lin);
    let ux = output(&lin, x.as_slice(), "r4.ux");
    let uy = output(&lin, x.as_slice(), "r4.uy");
    assert!((ux / -3.25201e-4 - 1.0).abs() < 1e-5, "ux = {ux}");
    assert!((uy / -2.19573e-3 - 1.0).abs() < 1e-5, "uy = {uy}");
}

#[test]
fn damped_eigenvalues_match_design() {
    let lin = LinearScene::dense(twin().scene("case3_damped").unwrap()).unwrap();
    let ev = lin.a_dense().complex_eigenvalues();
    let max_im = ev.iter().fold(0.0f64, |m, z| m.max(z.im.abs()));
    let (lo, hi) = ev
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), z| {
            (lo.min(z.re), hi.max(z.re))
        });
    assert!(
        max_im < 1e-6,
        "overdamped: all real, largest imaginary part {max_im}"
    );
    assert!((lo / -999.957 - 1.0).abs() < 1e-5, "fastest {lo}");
    assert!((hi / -0.0432629 - 1.0).abs() < 1e-5, "slowest {hi}");
}

#[test]
fn undamped_frequencies_match_design() {
    let lin = LinearScene::dense(twin().scene("case3_undamped").unwrap()).unwrap();
    let ev = lin.a_dense().complex_eigenvalues();
    let max_re = ev.iter().fold(0.0f64, |m, z| m.max(z.re.abs()));
    let (lo, hi) = ev.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), z| {
        (lo.min(z.im.abs()), hi.max(z.im.abs()))
    });
    assert!(
        max_re < 1e-9,
        "undamped: purely imaginary, largest real part {max_re}"
    );
    assert!((lo / 6.577 - 1.0).abs() < 1e-4, "lowest {lo}");
    assert!((hi / 61.630 - 1.0).abs() < 1e-4, "highest {hi}");
}

#[test]
fn generated_twin_dense_and_csr_agree_at_random_states() {
    let model = twin();
    let mut r = rng(7);
    for name in SCENES {
        let g = generated(name);
        let t = model.scene(name).unwrap();
        let dense = LinearScene::dense(model.scene(name).unwrap()).unwrap();
        let csr = LinearScene::csr(model.scene(name).unwrap()).unwrap();
        assert_eq!(
            g.jacobian_rows(),
            t.jacobian_rows(),
            "{name}: Jacobian pattern"
        );
        assert_eq!(
            g.jacobian_cols(),
            t.jacobian_cols(),
            "{name}: Jacobian pattern"
        );
        let n = g.n_states();
        let engines: [&dyn System; 3] = [&t, &dense, &csr];
        for _ in 0..100 {
            let x = random_vec(&mut r, n, 1e-3);
            let (mut dg, mut jg, mut yg) = (
                vec![0.0; n],
                vec![0.0; g.jacobian_nnz()],
                vec![0.0; g.n_outputs()],
            );
            g.derivative(0.0, &x, &[], &mut dg);
            g.jacobian(0.0, &x, &[], &mut jg);
            g.outputs(0.0, &x, &[], &mut yg);
            for e in engines {
                let (mut d, mut j, mut y) = (
                    vec![0.0; n],
                    vec![0.0; g.jacobian_nnz()],
                    vec![0.0; g.n_outputs()],
                );
                e.derivative(0.0, &x, &[], &mut d);
                e.jacobian(0.0, &x, &[], &mut j);
                e.outputs(0.0, &x, &[], &mut y);
                assert!(
                    rel_err(&dg, &d) <= 1e-12,
                    "{name}: derivative {}",
                    rel_err(&dg, &d)
                );
                assert!(rel_err(&jg, &j) <= 1e-12, "{name}: Jacobian");
                assert!(rel_err(&yg, &y) <= 1e-12, "{name}: outputs");
                let (eg, et) = (g.energy(0.0, &x, &[]), e.energy(0.0, &x, &[]));
                assert!((eg - et).abs() <= 1e-12 * eg.abs(), "{name}: energy");
            }
        }
    }
}

#[test]
fn exact_solution_at_1000_s_is_the_static_deflection() {
    let model = twin();
    for name in ["case1", "case3_damped", "case4", "case5"] {
        let lin = LinearScene::dense(model.scene(name).unwrap()).unwrap();
        let xs = static_state(&lin);
        let g = generated(name);
        let n = g.n_states();
        let mut x = vec![0.0; n];
        g.initial_state(&mut x);
        let m = Method::Exact;
        let mut work = vec![0.0; m.workspace_len(n, g.jacobian_nnz(), 0)];
        let mut iwork = vec![0; m.index_workspace_len(n)];
        integrate(
            g,
            m,
            &Grid::new(0.0, 1000.0, 1),
            &Options::default(),
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |_, _| {},
        )
        .unwrap();
        assert!(
            rel_err(&x, xs.as_slice()) <= 1e-9,
            "{name}: {}",
            rel_err(&x, xs.as_slice())
        );
    }
}

fn r4_trajectory(sys: &dyn System) -> Vec<f64> {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let m = Method::Rodas4;
    let mut work = vec![0.0; m.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; m.index_workspace_len(n)];
    let opts = Options {
        rtol: 1e-10,
        atol: 1e-14,
        ..Options::default()
    };
    let mut out = Vec::new();
    let mut y = vec![0.0; sys.n_outputs()];
    integrate(
        sys,
        m,
        &Grid::new(0.0, 0.1, 100),
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |t, x| {
            sys.outputs(t, x, &[], &mut y);
            out.extend_from_slice(&y[..2]);
        },
    )
    .unwrap();
    out
}

#[test]
fn r4_trajectories_agree_between_engines() {
    let model = twin();
    for name in SCENES {
        let t: Scene = model.scene(name).unwrap();
        let a = r4_trajectory(generated(name));
        let b = r4_trajectory(&t);
        assert!(rel_err(&a, &b) <= 1e-10, "{name}: {}", rel_err(&a, &b));
    }
}

#[test]
fn undamped_scene_leaves_out_the_damping() {
    let c =
        bgdsl_codegen::compile_text(&std::fs::read_to_string("../models/fingertip.bg").unwrap())
            .unwrap();
    let ops = |s: &str| {
        let eq = c.scene(s).unwrap();
        bgdsl_codegen::emit::count_ops(&eq.dag, &eq.derivative).flops()
    };
    let (damped, undamped) = (ops("case3_damped"), ops("case3_undamped"));
    assert!(
        undamped + 28 <= damped,
        "undamped {undamped} vs damped {damped}"
    );
}

#[test]
fn causal_dump_shows_supports_as_zero_flow_sources() {
    let c =
        bgdsl_codegen::compile_text(&std::fs::read_to_string("../models/fingertip.bg").unwrap())
            .unwrap();
    let dump = c.causal_dump();
    assert!(
        dump.contains("Sf pad.support[n0.x] |-> 1 v[n0.x]"),
        "{dump}"
    );
    assert!(
        dump.contains("14 ports held by zero-flow sources (Sf = 0), their states eliminated"),
        "{dump}"
    );
    assert!(
        dump.contains("I M[n0.x]: derivative causality (eliminated)"),
        "{dump}"
    );
}

/// The same pipeline on other meshes: the static deflection through the bond graph equals the
/// one from the FEM library directly.
fn static_check(model_text: &str, (ex, ey): (f64, f64)) {
    let rt = RuntimeModel::from_text(model_text).unwrap();
    let lin = LinearScene::dense(rt.scene("loaded").unwrap()).unwrap();
    let x = static_state(&lin);
    let (ux, uy) = (
        output(&lin, x.as_slice(), "tip.ux"),
        output(&lin, x.as_slice(), "tip.uy"),
    );
    let scale = ex.abs().max(ey.abs());
    assert!(
        (ux - ex).abs() <= 1e-10 * scale && (uy - ey).abs() <= 1e-10 * scale,
        "({ux}, {uy}) vs ({ex}, {ey})"
    );
}

#[test]
fn alternating_3x1_mesh_and_explicit_mesh_go_through_the_same_pipeline() {
    use bgdsl_codegen::fem::{
        Axis, Body, Fix, FreeSystem, Material, Mesh, Plane, Split, Supports, dof,
    };
    let reference = |mesh: Mesh, tip: usize, load: [f64; 2]| {
        let body = Body::new(
            mesh,
            Material::new(200.0, 0.3, 0.01, Plane::Strain, None).unwrap(),
        );
        let mut s = Supports::new(body.mesh());
        s.fix(&body.mesh().left(), Fix::Both).unwrap();
        let free = FreeSystem::new(&body, &s).unwrap();
        let f = free.load_vector(&[(tip, load)]).unwrap();
        let u = free.solve(&f).unwrap();
        (
            u[free.free_index(dof(tip, Axis::X)).unwrap()],
            u[free.free_index(dof(tip, Axis::Y)).unwrap()],
        )
    };
    let common = "
        material rubber = elastic { E: 200.0, nu: 0.3, plane: strain, thickness: 0.01 };
        fix pad.left;
        1 v = pad.dofs; C K = pad.stiffness; I M = pad.point_mass(0.002); R D = pad.dashpot(0.5);
        Se load = pad.dofs;
        bond load -> v; bond v -> K; bond v -> M; bond v -> D;
        output tip.ux, tip.uy, energy;
        scene loaded { load.tip = [0.001, -0.002]; }
    ";
    let grid = format!(
        "model beam {{ mesh pad = grid {{ x: 0.0..0.03, y: 0.0..0.01, cells: 3 x 1, split: alternating, material: rubber }}; node tip = pad.node(3, 1); {common} }}"
    );
    let mesh = Mesh::grid((0.0, 0.03), (0.0, 0.01), (3, 1), Split::Alternating).unwrap();
    let tip = mesh.grid_node(3, 1).unwrap();
    let want = reference(mesh, tip, [0.001, -0.002]);
    static_check(&grid, want);

    let explicit = format!(
        "model wedge {{ mesh pad = triangles {{ nodes: [[0.0, 0.0], [0.02, 0.0], [0.0, 0.01], [0.02, 0.012], [0.035, 0.006]], triangles: [[0, 1, 3], [0, 3, 2], [1, 4, 3]], material: rubber }}; node tip = pad.at(0.035, 0.006); {common} }}"
    );
    let mesh = Mesh::explicit(
        vec![
            [0.0, 0.0],
            [0.02, 0.0],
            [0.0, 0.01],
            [0.02, 0.012],
            [0.035, 0.006],
        ],
        vec![[0, 1, 3], [0, 3, 2], [1, 4, 3]],
    )
    .unwrap();
    let want = reference(mesh, 4, [0.001, -0.002]);
    static_check(&explicit, want);
}

#[test]
fn checked_in_simulators_equal_the_macro_output() {
    use bgdsl_generated::fingertip as checked_in;
    assert_eq!(
        checked_in::CONTENT_HASH,
        fingertip::CONTENT_HASH,
        "generated/ is stale: regenerate it"
    );
    let mut r = rng(11);
    for _ in 0..100 {
        let x: [f64; 56] = random_vec(&mut r, 56, 1e-3).try_into().unwrap();
        let (mut a, mut b) = ([0.0; 56], [0.0; 56]);
        checked_in::case1::derivative(0.0, &x, &[], &mut a);
        fingertip::case1::derivative(0.0, &x, &[], &mut b);
        assert_eq!(a, b, "the same code gives the same bits");
        checked_in::case3_undamped::derivative(0.0, &x, &[], &mut a);
        fingertip::case3_undamped::derivative(0.0, &x, &[], &mut b);
        assert_eq!(a, b);
    }
}

#[test]
fn compile_time_step_map_equals_the_run_time_exponential() {
    let model = twin();
    for name in ["case1", "case3_undamped", "case5"] {
        let g = generated(name);
        let map = g
            .exact_map()
            .expect("a linear scene with `sample` carries its step map");
        assert_eq!(map.h, 0.1);
        // The twin has no compiled map: its `exact` computes e^{A h} at run time.
        let t = model.scene(name).unwrap();
        assert!(t.exact_map().is_none());
        let run = |sys: &dyn System| {
            let n = sys.n_states();
            let mut x = vec![0.0; n];
            sys.initial_state(&mut x);
            let m = Method::Exact;
            let mut work = vec![0.0; m.workspace_len(n, sys.jacobian_nnz(), 0)];
            let mut iwork = vec![0; m.index_workspace_len(n)];
            let mut out = Vec::new();
            let stats = integrate(
                sys,
                m,
                &Grid::new(0.0, 0.1, 100),
                &Options::default(),
                &[],
                &mut x,
                Workspace::new(&mut work, &mut iwork),
                |_, x| out.extend_from_slice(x),
            )
            .unwrap();
            (out, stats.lu_decomps)
        };
        let ((a, lu_a), (b, lu_b)) = (run(g), run(&t));
        assert_eq!(lu_a, 0, "{name}: the compiled map needs no factorization");
        assert!(lu_b > 0);
        assert!(rel_err(&a, &b) <= 1e-12, "{name}: {}", rel_err(&a, &b));
    }
}

#[test]
fn explicit_steps_beyond_the_stability_limit_are_refused() {
    use bgdsl::integrate::Error;
    let run = |name: &str, method: Method, h: f64| {
        let g = generated(name);
        let n = g.n_states();
        let mut x = vec![0.0; n];
        g.initial_state(&mut x);
        let mut work = vec![0.0; method.workspace_len(n, g.jacobian_nnz(), 0)];
        let mut iwork = vec![0; method.index_workspace_len(n)];
        let opts = Options {
            h: Some(h),
            ..Options::default()
        };
        integrate(
            g,
            method,
            &Grid::new(0.0, 0.1, 10),
            &opts,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |_, _| {},
        )
    };
    // rk4: stable below 2.785 / 1000 s on the damped pad; verlet below 2 / 61.63 s undamped.
    match run("case1", Method::Rk4, 0.01) {
        Err(Error::UnstableStep { limit, .. }) => {
            assert!((limit / 2.785e-3 - 1.0).abs() < 0.01, "limit {limit}")
        }
        other => panic!("rk4 at h = 0.01 should be refused: {other:?}"),
    }
    assert!(run("case1", Method::Rk4, 0.002).is_ok());
    match run("case3_undamped", Method::Verlet, 0.1) {
        Err(Error::UnstableStep { limit, .. }) => {
            assert!((limit / (2.0 / 61.630) - 1.0).abs() < 0.01, "limit {limit}")
        }
        other => panic!("verlet at h = 0.1 should be refused: {other:?}"),
    }
    assert!(run("case3_undamped", Method::Verlet, 0.01).is_ok());
}

/// The twin's step map (its own e^{A h} at run time, `discretize_system`) applied row by row
/// 100 times from rest: every state at every sample.
fn twin_exact_run(name: &str) -> Vec<f64> {
    let t = twin().scene(name).unwrap();
    let n = t.n_states();
    let (mut phi, mut gamma) = (vec![0.0; n * n], vec![0.0; n]);
    let m = Method::Exact;
    let mut work = vec![0.0; m.workspace_len(n, t.jacobian_nnz(), t.n_inputs())];
    let mut iwork = vec![0; m.index_workspace_len(n)];
    bgdsl::integrate::discretize_system(&t, &[], 0.1, &mut phi, &mut gamma, &mut work, &mut iwork)
        .unwrap();
    let mut x = vec![0.0; n];
    t.initial_state(&mut x);
    let mut out = x.clone();
    for _ in 0..100 {
        x = (0..n)
            .map(|i| gamma[i] + (0..n).map(|j| phi[i * n + j] * x[j]).sum::<f64>())
            .collect();
        out.extend_from_slice(&x);
    }
    out
}

/// Steps an emitted `exact_step` 100 times from rest, recording every state at every sample.
macro_rules! emitted_exact_run {
    ($($m:ident)::+) => {{
        use $($m)::+ as s;
        let mut x = [0.0; s::N];
        <s::Scene as System>::initial_state(&s::Scene, &mut x);
        let mut out = x.to_vec();
        for _ in 0..100 {
            s::exact_step(&mut x, &[]);
            out.extend_from_slice(&x);
        }
        out
    }};
}

#[test]
fn emitted_exact_step_forms_match_the_twin_on_every_scene() {
    // Every emitted form of `exact_step` (the macro's, the checked-in default and table
    // variants) against the twin's run-time exponential, on all five scenes.
    let runs = [
        (
            "case1",
            emitted_exact_run!(fingertip::case1),
            emitted_exact_run!(bgdsl_generated::fingertip::case1),
            emitted_exact_run!(bgdsl_generated::tables::fingertip::case1),
        ),
        (
            "case3_undamped",
            emitted_exact_run!(fingertip::case3_undamped),
            emitted_exact_run!(bgdsl_generated::fingertip::case3_undamped),
            emitted_exact_run!(bgdsl_generated::tables::fingertip::case3_undamped),
        ),
        (
            "case3_damped",
            emitted_exact_run!(fingertip::case3_damped),
            emitted_exact_run!(bgdsl_generated::fingertip::case3_damped),
            emitted_exact_run!(bgdsl_generated::tables::fingertip::case3_damped),
        ),
        (
            "case4",
            emitted_exact_run!(fingertip::case4),
            emitted_exact_run!(bgdsl_generated::fingertip::case4),
            emitted_exact_run!(bgdsl_generated::tables::fingertip::case4),
        ),
        (
            "case5",
            emitted_exact_run!(fingertip::case5),
            emitted_exact_run!(bgdsl_generated::fingertip::case5),
            emitted_exact_run!(bgdsl_generated::tables::fingertip::case5),
        ),
    ];
    for (name, macro_run, checked_in, tables) in &runs {
        let want = twin_exact_run(name);
        for (form, got) in [
            ("macro", macro_run),
            ("checked in", checked_in),
            ("tables", tables),
        ] {
            let e = rel_err(got, &want);
            assert!(e <= 1e-12, "{name}, {form}: exact_step vs twin {e:e}");
        }
    }
}

/// Steps an emitted modal form 100 times from rest (`to_modal`, `modal_step`, `from_modal`),
/// recording every state at every sample; and r4's two states through `modal_state` alone.
macro_rules! emitted_modal_run {
    ($($m:ident)::+) => {{
        use $($m)::+ as s;
        let mut x = [0.0; s::N];
        <s::Scene as System>::initial_state(&s::Scene, &mut x);
        let mut z = [0.0; s::N];
        s::to_modal(&x, &mut z);
        let mut out = x.to_vec();
        let mut rows = Vec::new();
        for _ in 0..100 {
            s::modal_step(&mut z, &[]);
            s::from_modal(&z, &mut x);
            out.extend_from_slice(&x);
            rows.extend((0..s::N).map(|i| s::modal_state(i, &z).unwrap()));
        }
        assert!(s::modal_state(s::N, &z).is_none());
        (out, rows)
    }};
}

#[test]
fn emitted_modal_forms_match_the_twin_on_every_scene() {
    // The damped scenes have real eigenvalues and a well-conditioned basis, so the compiler
    // emits the diagonal modal form; the undamped one's complex pairs become 2 x 2 rotation
    // blocks (`MODAL_PAIRS`, `MODAL_E`).
    assert_eq!(
        bgdsl_generated::fingertip::case3_undamped::MODAL_PAIRS,
        bgdsl_generated::fingertip::case3_undamped::N / 2
    );
    let runs = [
        (
            "case3_undamped",
            emitted_modal_run!(fingertip::case3_undamped),
            emitted_modal_run!(bgdsl_generated::fingertip::case3_undamped),
        ),
        (
            "case1",
            emitted_modal_run!(fingertip::case1),
            emitted_modal_run!(bgdsl_generated::fingertip::case1),
        ),
        (
            "case3_damped",
            emitted_modal_run!(fingertip::case3_damped),
            emitted_modal_run!(bgdsl_generated::fingertip::case3_damped),
        ),
        (
            "case4",
            emitted_modal_run!(fingertip::case4),
            emitted_modal_run!(bgdsl_generated::fingertip::case4),
        ),
        (
            "case5",
            emitted_modal_run!(fingertip::case5),
            emitted_modal_run!(bgdsl_generated::fingertip::case5),
        ),
    ];
    for (name, macro_run, checked_in) in &runs {
        let want = twin_exact_run(name);
        for (form, (all, rows)) in [("macro", macro_run), ("checked in", checked_in)] {
            let e = rel_err(all, &want);
            assert!(e <= 1e-12, "{name}, {form}: modal form vs twin {e:e}");
            let e = rel_err(rows, &want[want.len() / 101..]);
            assert!(e <= 1e-12, "{name}, {form}: modal_state vs twin {e:e}");
        }
    }
}
