//! The Neo-Hookean CST (issue 11, docs/FEM.md "Neo-Hookean"), each figure against an
//! independent reference: the closed-form uniaxial stress `P11 = mu (lambda - lambda^-2)`, the
//! linear CST in the small-strain limit, zero force under a rigid rotation, central finite
//! differences of the derivative for the tangent, conservation of `H = kinetic + W`, and the
//! constraint names at an inverted state; on the run-time twin and on generated code
//! (`bgdsl::model!` of `tests/models/neo_hookean_patch.bg`).

use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options, Workspace, integrate};
use bgdsl_runtime::RuntimeModel;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

bgdsl::model!(file = "models/neo_hookean_patch.bg");
bgdsl::model!(file = "models/neo_hookean_patch_strain.bg");

const PATCH: &str = "models/neo_hookean_patch.bg";
const PATCH_STRAIN: &str = "models/neo_hookean_patch_strain.bg";
const FINGERTIP_NEO: &str = "../models/fingertip_neo.bg";
const FINGERTIP: &str = "../models/fingertip.bg";

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn twin(text: &str, scene: &str) -> bgdsl_runtime::Scene {
    let m = RuntimeModel::from_text(text).unwrap_or_else(|e| panic!("{e}"));
    m.scene(scene).expect("scene exists")
}

/// The mesh DOF `(node, axis)` of a state named `K[n7.x]` or `M[tl.y].p`; `named` maps the
/// model's node names to grid indices.
fn dof_of(name: &str, named: &[(&str, usize)]) -> (usize, usize) {
    let inner = &name[name.find('[').unwrap() + 1..name.find(']').unwrap()];
    let (node, axis) = inner.rsplit_once('.').unwrap();
    let node = match node.strip_prefix('n').and_then(|k| k.parse().ok()) {
        Some(k) => k,
        None => named.iter().find(|(n, _)| *n == node).unwrap().1,
    };
    (node, usize::from(axis == "y"))
}

/// Per state: its mesh DOF and whether it is a displacement.
fn layout(s: &dyn System, named: &[(&str, usize)]) -> Vec<((usize, usize), bool)> {
    (0..s.n_states())
        .map(|i| {
            let name = s.state_name(i);
            (dof_of(name, named), name.starts_with("K["))
        })
        .collect()
}

/// The state with displacements `u(X)` at every free DOF and zero momenta.
fn displaced(
    s: &dyn System,
    named: &[(&str, usize)],
    node_xy: &dyn Fn(usize) -> [f64; 2],
    u: &dyn Fn([f64; 2]) -> [f64; 2],
) -> Vec<f64> {
    layout(s, named)
        .into_iter()
        .map(|((node, axis), is_q)| if is_q { u(node_xy(node))[axis] } else { 0.0 })
        .collect()
}

/// The internal nodal forces `e = dW/dq` at `x` (zero momenta, no loads, no damping:
/// `dp/dt = -e`), per state that is a momentum: `((node, axis), e)`.
fn internal_forces(
    s: &dyn System,
    named: &[(&str, usize)],
    x: &[f64],
) -> Vec<((usize, usize), f64)> {
    let mut dx = vec![0.0; x.len()];
    s.derivative(0.0, x, &[], &mut dx);
    layout(s, named)
        .into_iter()
        .zip(dx)
        .filter(|((_, is_q), _)| !is_q)
        .map(|((dof, _), d)| (dof, -d))
        .collect()
}

fn grid_xy(nx: usize, w: f64, h: f64, ny: usize) -> impl Fn(usize) -> [f64; 2] {
    move |k| {
        let (i, j) = (k % (nx + 1), k / (nx + 1));
        [w * i as f64 / nx as f64, h * j as f64 / ny as f64]
    }
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// A free strip `[0, 2] x [0, 1]` of `nx x ny` cells, held only against rigid motion: x on
/// the left edge, y at the bottom-left corner (both zero in the homogeneous stretch).
fn uniaxial_model(nx: usize, ny: usize, law: &str) -> String {
    format!(
        "model strip {{
            material m = {law} {{ E: 1000.0, nu: 0.5, plane: stress, thickness: 0.1 }};
            mesh pad = grid {{ x: 0.0..2.0, y: 0.0..1.0, cells: {nx} x {ny}, split: diagonal, material: m }};
            node corner = pad.node(0, 0);
            fix pad.left.x;
            fix corner.y;
            1 v = pad.dofs;
            C K = pad.stiffness;
            I M = pad.point_mass(0.01);
            bond v -> K;
            bond v -> M;
            output energy;
        }}"
    )
}

#[test]
fn uniaxial_stretch_matches_the_closed_form_on_one_cell_and_on_4x4() {
    let mu = 1000.0 / 3.0;
    let (t, h) = (0.1, 1.0);
    let expected = [
        (0.8f64, -254.167),
        (1.1, 91.185),
        (1.5, 351.852),
        (2.0, 583.333),
    ];
    for (nx, ny) in [(1, 1), (4, 4)] {
        let s = twin(&uniaxial_model(nx, ny, "neo_hookean"), "nominal");
        let named = [("corner", 0)];
        let xy = grid_xy(nx, 2.0, h, ny);
        for (stretch, p_paper) in expected {
            let p11 = mu * (stretch - stretch.powi(-2));
            // The issue's figures, to their printed digits.
            assert!((p11 - p_paper).abs() < 5e-4, "{p11} vs {p_paper}");
            let lateral = stretch.powf(-0.5);
            let x = displaced(&s, &named, &xy, &|[x, y]| {
                [(stretch - 1.0) * x, (lateral - 1.0) * y]
            });
            assert_eq!(s.violated_constraint(0.0, &x, &[]), None);
            let forces = internal_forces(&s, &named, &x);
            let right = forces
                .iter()
                .filter(|((node, axis), _)| node % (nx + 1) == nx && *axis == 0)
                .map(|(_, e)| e)
                .sum::<f64>();
            let scale = p11.abs() * t * h;
            assert!(
                ((right - p11 * t * h) / scale).abs() < 1e-9,
                "{nx}x{ny}, stretch {stretch}: right-edge force {right} vs P11 t H = {}",
                p11 * t * h
            );
            // Every other free DOF (interior, top and bottom edges, right-edge y) is in
            // equilibrium.
            let rest = forces
                .iter()
                .filter(|((node, axis), _)| !(node % (nx + 1) == nx && *axis == 0))
                .map(|(_, e)| *e);
            assert!(max_abs(rest) / scale < 1e-9, "{nx}x{ny}, stretch {stretch}");
        }
    }
}

/// The rotation by 90 degrees about the patch's centre: `u = (R - I)(X - c)`.
fn rotation(xy: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (xy[0] - 0.5, xy[1] - 0.5);
    [-dy - dx, dx - dy]
}

const PATCH_NODES: [(&str, usize); 3] = [("centre", 12), ("tl", 20), ("br", 4)];

#[test]
fn a_rigid_rotation_by_90_degrees_stores_no_energy_and_makes_no_force() {
    let xy = grid_xy(4, 1.0, 1.0, 4);
    let neo = read(PATCH);
    let linear = neo.replace("neo_hookean {", "elastic {");
    // The force scale: a unit strain of the patch, mu t L.
    let scale = 1000.0 / 3.0 * 0.1 * 1.0;
    let s = twin(&neo, "incompressible");
    let x = displaced(&s, &PATCH_NODES, &xy, &rotation);
    let f = internal_forces(&s, &PATCH_NODES, &x);
    let worst = max_abs(f.iter().map(|p| p.1));
    assert!(worst / scale < 1e-12, "Neo-Hookean: {worst}");
    let w = s.energy(0.0, &x, &[]);
    println!("rotation: max |force| {worst:e} N, W = {w:e} J");
    assert!(w.abs() / scale < 1e-12, "{w:e}");
    // The same on generated code, and for the compressible law.
    let g = &neo_patch::incompressible::Scene;
    let fg = internal_forces(g, &PATCH_NODES, &x);
    assert!(max_abs(fg.iter().map(|p| p.1)) / scale < 1e-12);
    let c = twin(
        &neo.replace("param nu = 0.5;", "param nu = 0.3;"),
        "incompressible",
    );
    let fc = internal_forces(&c, &PATCH_NODES, &x);
    assert!(max_abs(fc.iter().map(|p| p.1)) / scale < 1e-12);
    // The linear CST is not invariant: a rigid rotation strains it, by order one.
    let l = twin(&linear, "incompressible");
    let fl = internal_forces(&l, &PATCH_NODES, &x);
    let worst_linear = max_abs(fl.iter().map(|p| p.1));
    assert!(worst_linear / scale > 0.1, "linear CST: {worst_linear}");
}

/// Dense `J` from a system's sparse Jacobian at `x`.
fn dense_jacobian(s: &dyn System, x: &[f64]) -> DMatrix<f64> {
    let n = s.n_states();
    let mut v = vec![0.0; s.jacobian_rows().len()];
    s.jacobian(0.0, x, &[], &mut v);
    let mut j = DMatrix::zeros(n, n);
    for ((&r, &c), &v) in s.jacobian_rows().iter().zip(s.jacobian_cols()).zip(&v) {
        j[(r, c)] += v;
    }
    j
}

#[test]
fn the_initial_tangent_is_the_linear_cst_stiffness() {
    for (neo, lin, scene) in [
        (read(FINGERTIP_NEO), read(FINGERTIP), "case1"),
        (
            read(PATCH),
            read(PATCH).replace("neo_hookean {", "elastic {"),
            "incompressible",
        ),
        (
            read(PATCH).replace("param nu = 0.5;", "param nu = 0.3;"),
            read(PATCH)
                .replace("param nu = 0.5;", "param nu = 0.3;")
                .replace("neo_hookean {", "elastic {"),
            "incompressible",
        ),
        (
            read(PATCH)
                .replace("param nu = 0.5;", "param nu = 0.3;")
                .replace("plane: stress", "plane: strain"),
            read(PATCH)
                .replace("param nu = 0.5;", "param nu = 0.3;")
                .replace("plane: stress", "plane: strain")
                .replace("neo_hookean {", "elastic {"),
            "incompressible",
        ),
    ] {
        let (n, l) = (twin(&neo, scene), twin(&lin, scene));
        assert!(!n.is_linear() && l.is_linear());
        let x = vec![0.0; n.n_states()];
        let (jn, jl) = (dense_jacobian(&n, &x), dense_jacobian(&l, &x));
        let err = (&jn - &jl).amax() / jl.amax();
        assert!(err < 1e-10, "{scene}: initial tangent differs by {err:e}");
    }
}

/// The static state `f(x) = 0`: Newton's method on the scene's own Jacobian
/// (`bgdsl_studies::statics`, the workspace's one static solve), from rest.
fn static_state(s: &dyn System) -> DVector<f64> {
    let n = s.n_states();
    let mut x = vec![0.0; n];
    bgdsl_studies::statics::equilibrium(s, &[], &mut x, 1.0, &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let mut f = vec![0.0; n];
    s.derivative(0.0, &x, &[], &mut f);
    assert!(max_abs(f.iter().copied()) < 1e-14, "Newton converged");
    DVector::from_vec(x)
}

/// r4's static deflection `(ux, uy)` under case1's load divided by `div`, Neo-Hookean and
/// linear.
fn r4_static(div: f64) -> ([f64; 2], [f64; 2]) {
    let load = |text: String, scene: &str| {
        text.replace(
            &format!("scene {scene}"),
            &format!("scene divided {{ load.r4 = [0.0, -force / {div:?}]; }}\n    scene {scene}"),
        )
    };
    let neo = twin(&load(read(FINGERTIP_NEO), "case1"), "divided");
    let lin = twin(&load(read(FINGERTIP), "case1"), "divided");
    let r4 = |s: &dyn System| {
        let x = static_state(s);
        assert_eq!(s.violated_constraint(0.0, x.as_slice(), &[]), None);
        let mut y = vec![0.0; s.n_outputs()];
        s.outputs(0.0, x.as_slice(), &[], &mut y);
        [y[0], y[1]]
    };
    (r4(&neo), r4(&lin))
}

#[test]
fn in_the_small_strain_limit_the_deflection_is_the_linear_one() {
    let mut rel = Vec::new();
    for div in [1e3, 1e4, 1e5] {
        let (un, ul) = r4_static(div);
        // CONVENTIONS §1's K^-1 F, divided.
        assert!((ul[0] * div / -3.25201e-4 - 1.0).abs() < 1e-5, "{ul:?}");
        assert!((ul[1] * div / -2.19573e-3 - 1.0).abs() < 1e-5, "{ul:?}");
        let r = (un[0] - ul[0]).abs().max((un[1] - ul[1]).abs()) / ul[1].abs();
        println!("r4 at case1 / {div:e}: Neo-Hookean {un:?}, linear {ul:?}, relative {r:e}");
        rel.push(r);
    }
    // The difference is the first nonlinear term: proportional to the load (strain at r4
    // about 4e-4 at case1 / 1000), so it falls tenfold per decade and is below 1e-5 from
    // case1 / 1e5 (1.6e-4 at case1 / 1000: the issue's 1e-5 there is below what the
    // geometric nonlinearity allows).
    for w in rel.windows(2) {
        let ratio = w[0] / w[1];
        assert!((9.0..11.0).contains(&ratio), "{rel:?}");
    }
    assert!(rel[0] < 3e-4 && rel[2] < 1e-5, "{rel:?}");
}

/// A random deformed state of the patch: displacements up to 0.06 (a quarter of a cell's
/// 0.25) on top of a random homogeneous deformation, random momenta; drawn again until every
/// J > 0.
fn random_state(s: &dyn System, rng: &mut ChaCha8Rng) -> Vec<f64> {
    loop {
        let x = random_draw(s, rng);
        if s.violated_constraint(0.0, &x, &[]).is_none() {
            return x;
        }
    }
}

fn random_draw(s: &dyn System, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let xy = grid_xy(4, 1.0, 1.0, 4);
    let g = [
        rng.random_range(-0.3..0.3),
        rng.random_range(-0.3..0.3),
        rng.random_range(-0.3..0.3),
        rng.random_range(-0.3..0.3),
    ];
    let base = displaced(s, &PATCH_NODES, &xy, &|[x, y]| {
        let (dx, dy) = (x - 0.5, y - 0.5);
        [g[0] * dx + g[1] * dy, g[2] * dx + g[3] * dy]
    });
    let lay = layout(s, &PATCH_NODES);
    base.into_iter()
        .zip(lay)
        .map(|(b, (_, is_q))| {
            if is_q {
                b + rng.random_range(-0.06..0.06)
            } else {
                rng.random_range(-0.01..0.01)
            }
        })
        .collect()
}

/// Max-norm relative error of the Jacobian against central differences of the derivative.
fn fd_error(s: &dyn System, x: &[f64]) -> f64 {
    let n = x.len();
    let j = dense_jacobian(s, x);
    let mut fd = DMatrix::zeros(n, n);
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for c in 0..n {
        let h = 1e-6 * (1.0 + x[c].abs());
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[c] += h;
        xm[c] -= h;
        s.derivative(0.0, &xp, &[], &mut fp);
        s.derivative(0.0, &xm, &[], &mut fm);
        for r in 0..n {
            fd[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    (&j - &fd).amax() / fd.amax()
}

/// The patch's three laws: (what, twin, generated).
fn patch_variants() -> Vec<(&'static str, bgdsl_runtime::Scene, &'static dyn System)> {
    vec![
        (
            "plane stress nu = 0.5",
            twin(&read(PATCH), "incompressible"),
            &neo_patch::incompressible::Scene,
        ),
        (
            "plane stress nu = 0.3",
            twin(&read(PATCH), "compressible"),
            &neo_patch::compressible::Scene,
        ),
        (
            "plane strain nu = 0.3",
            twin(&read(PATCH_STRAIN), "compressible"),
            &neo_patch_strain::compressible::Scene,
        ),
    ]
}

#[test]
fn the_jacobian_is_the_derivative_of_the_forces_on_both_engines() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (what, s, g) in patch_variants() {
        let (mut worst_twin, mut worst_gen): (f64, f64) = (0.0, 0.0);
        for k in 0..100 {
            let x = random_state(&s, &mut rng);
            assert_eq!(s.violated_constraint(0.0, &x, &[]), None, "{what}: {k}");
            worst_twin = worst_twin.max(fd_error(&s, &x));
            worst_gen = worst_gen.max(fd_error(g, &x));
        }
        println!(
            "{what}: Jacobian vs central differences, worst {worst_twin:e} (twin), {worst_gen:e} (generated)"
        );
        assert!(worst_twin < 1e-6 && worst_gen < 1e-6, "{what}");
    }
}

#[test]
fn generated_code_and_the_twin_agree() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let names = |sys: &dyn System| -> Vec<String> {
        (0..sys.n_constraints())
            .map(|k| sys.constraint_name(k).to_string())
            .collect()
    };
    assert_eq!(neo_patch::incompressible::CONSTRAINT_NAMES[17], "pad.e17.J");
    let rel = |a: &[f64], b: &[f64]| {
        max_abs(a.iter().zip(b).map(|(x, y)| x - y)) / max_abs(a.iter().copied())
    };
    for (what, s, g) in patch_variants() {
        assert_eq!(g.n_states(), s.n_states());
        assert_eq!(g.jacobian_rows(), s.jacobian_rows());
        assert_eq!(g.jacobian_cols(), s.jacobian_cols());
        assert_eq!(g.n_constraints(), 32);
        assert_eq!(names(g), names(&s));
        let n = s.n_states();
        let nnz = s.jacobian_rows().len();
        let mut worst: f64 = 0.0;
        for _ in 0..100 {
            let x = random_state(&s, &mut rng);
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            s.derivative(0.0, &x, &[], &mut a);
            g.derivative(0.0, &x, &[], &mut b);
            let (mut ja, mut jb) = (vec![0.0; nnz], vec![0.0; nnz]);
            s.jacobian(0.0, &x, &[], &mut ja);
            g.jacobian(0.0, &x, &[], &mut jb);
            let (ea, eb) = (s.energy(0.0, &x, &[]), g.energy(0.0, &x, &[]));
            worst = worst
                .max(rel(&a, &b))
                .max(rel(&ja, &jb))
                .max((ea - eb).abs() / ea.abs());
        }
        println!("{what}: generated vs twin, worst {worst:e}");
        assert!(worst < 1e-12, "{what}: {worst:e}");
    }
}

/// `H(t)` along a run of `method` from the patch stretched by 20 % along x and sheared,
/// released at rest: `(H(0), max |H(t) - H(0)|` over `t <= 5`, the same over `5 < t <= 10)`.
fn energy_drift(method: Method, opts: &Options, dt_out: f64) -> (f64, f64, f64) {
    let g = &neo_patch::incompressible::Scene;
    let xy = grid_xy(4, 1.0, 1.0, 4);
    let mut x = displaced(g, &PATCH_NODES, &xy, &|[x, y]| {
        let (dx, dy) = (x - 0.5, y - 0.5);
        // Zero on the supports (the centre; x along the anti-diagonal ends, dx = -dy).
        [0.2 * (dx + dy), 0.1 * dx * dx + 0.15 * dy]
    });
    let n = x.len();
    let h0 = g.energy(0.0, &x, &[]);
    let mut work = vec![0.0; method.workspace_len(n, g.jacobian_nnz(), 0)];
    let mut iwork = vec![0; method.index_workspace_len(n)];
    let (mut early, mut late): (f64, f64) = (0.0, 0.0);
    integrate(
        g,
        method,
        &Grid::up_to(0.0, 10.0, dt_out),
        opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |t, x| {
            let d = (g.energy(0.0, x, &[]) - h0).abs();
            if t <= 5.0 {
                early = early.max(d);
            } else {
                late = late.max(d);
            }
            assert_eq!(g.violated_constraint(0.0, x, &[]), None);
        },
    )
    .unwrap();
    (h0, early, late)
}

#[test]
fn an_undamped_pad_keeps_its_energy() {
    let tight = Options {
        rtol: 1e-10,
        atol: 1e-13,
        max_steps: 1_000_000,
        ..Options::default()
    };
    let (h0, early, late) = energy_drift(Method::Radau5, &tight, 0.01);
    let drift = early.max(late);
    println!(
        "radau5 rtol 1e-10: H(0) = {h0} J, max |H - H(0)| / H(0) = {:e}",
        drift / h0
    );
    assert!(h0 > 1.0, "a deformed state stores energy: {h0}");
    assert!(drift / h0 < 1e-6, "{:e}", drift / h0);
    // Verlet (symplectic) at a fixed step of 1e-3 s: the energy error oscillates without
    // drift. Bounds: 1e-2 relative, and the second half of the run no worse than 1.5 times
    // the first.
    let fixed = Options {
        h: Some(1e-3),
        ..Options::default()
    };
    let (_, early_v, late_v) = energy_drift(Method::Verlet, &fixed, 0.01);
    println!(
        "verlet h = 1e-3: max |H - H(0)| / H(0) = {:e} (t <= 5 s), {:e} (5 s < t <= 10 s)",
        early_v / h0,
        late_v / h0
    );
    assert!(early_v.max(late_v) / h0 < 1e-2);
    assert!(late_v <= 1.5 * early_v, "{early_v:e} then {late_v:e}");
}

#[test]
fn an_inverted_element_is_named_on_both_engines() {
    let s = twin(&read(PATCH), "incompressible");
    let g = &neo_patch::incompressible::Scene;
    let xy = grid_xy(4, 1.0, 1.0, 4);
    // Node 6 = (0.25, 0.25) pushed through its neighbours to (0.65, 0.6).
    let x = displaced(&s, &PATCH_NODES, &xy, &|p| {
        if p == [0.25, 0.25] {
            [0.4, 0.35]
        } else {
            [0.0, 0.0]
        }
    });
    // The expected first inverted triangle, from the grid's triangle order (docs/FEM.md:
    // squares row by row, (bl, br, tr) then (bl, tr, tl)) and the signed areas.
    let mesh = bgdsl_codegen::fem::Mesh::grid(
        (0.0, 1.0),
        (0.0, 1.0),
        (4, 4),
        bgdsl_codegen::fem::Split::Diagonal,
    )
    .unwrap();
    let moved = |k: usize| {
        let p = mesh.nodes()[k];
        if k == 6 { [p[0] + 0.4, p[1] + 0.35] } else { p }
    };
    let first = mesh
        .triangles()
        .iter()
        .position(|t| {
            let [a, b, c] = t.map(moved);
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= 0.0
        })
        .expect("the push inverts a triangle");
    for sys in [&s as &dyn System, g] {
        let k = sys
            .violated_constraint(0.0, &x, &[])
            .expect("an inverted state");
        assert_eq!(k, first);
        assert_eq!(sys.constraint_name(k), format!("pad.e{first}.J"));
        // NaN is never admissible.
        let nan = vec![f64::NAN; x.len()];
        assert_eq!(sys.violated_constraint(0.0, &nan, &[]), Some(0));
        // The rest state is.
        assert_eq!(sys.violated_constraint(0.0, &vec![0.0; x.len()], &[]), None);
    }
    // A linear scene has no constraints.
    let lin = twin(&read(FINGERTIP), "case1");
    assert_eq!(lin.n_constraints(), 0);
    assert_eq!(
        lin.violated_constraint(0.0, &nan_state(lin.n_states()), &[]),
        None
    );
}

fn nan_state(n: usize) -> Vec<f64> {
    vec![f64::NAN; n]
}
