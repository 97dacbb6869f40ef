//! Property test (issue 15, fuzzing acceptance): random valid bond graphs agree between the
//! compiler's own evaluation of its equations (the expression DAG, `Dag::eval`) and the
//! run-time twin (`bgdsl_runtime`, a tape interpreter behind `bgdsl::System`), on the
//! derivative and the sparse Jacobian, to 1e-12 relative to the max-norm of the reference.
//!
//! The models are chains of alternating `1` and `0` junctions, joined by a bond or a `TF`
//! (between a 1 and a 0) or a `GY` (between two of a kind). Every `1` has one `I` that sets
//! its flow and every `0` one `C` that sets its effort, so causality is always integral;
//! each junction also gets extras that take its variable: `C`, `R` (linear or a cubic law)
//! and `Se` (constant or `sin(t)`) on a `1`; `I`, `R` and `Sf` on a `0`. Storage is linear or
//! has a quartic energy, so Jacobians depend on the state. Seeded, so a failure reproduces.

use bgdsl::System;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

#[derive(Clone, Debug)]
enum Extra {
    Storage(bool, f64),
    Resistor(bool, f64),
    Source(bool, f64),
}

#[derive(Clone, Debug)]
struct Junction {
    one: bool,
    /// The storage element that sets the junction's variable: nonlinear?, modulus.
    main: (bool, f64),
    extras: Vec<Extra>,
}

#[derive(Clone, Debug)]
struct Link {
    /// A TF (kinds differ) or a GY (same kind) rather than a plain bond.
    two_port: bool,
    modulus: f64,
    forward: bool,
}

fn coefficient() -> impl Strategy<Value = f64> {
    0.2f64..5.0
}

fn extra() -> impl Strategy<Value = Extra> {
    prop_oneof![
        (any::<bool>(), coefficient()).prop_map(|(n, v)| Extra::Storage(n, v)),
        (any::<bool>(), coefficient()).prop_map(|(n, v)| Extra::Resistor(n, v)),
        (any::<bool>(), coefficient()).prop_map(|(n, v)| Extra::Source(n, v)),
    ]
}

fn graph() -> impl Strategy<Value = (Vec<Junction>, Vec<Link>)> {
    let junction = (
        any::<bool>(),
        (any::<bool>(), coefficient()),
        prop::collection::vec(extra(), 1..3),
    )
        .prop_map(|(one, main, extras)| Junction { one, main, extras });
    prop::collection::vec(junction, 1..6).prop_flat_map(|js| {
        let n = js.len();
        let link = (any::<bool>(), coefficient(), any::<bool>()).prop_map(
            |(two_port, modulus, forward)| Link {
                two_port,
                modulus,
                forward,
            },
        );
        (Just(js), prop::collection::vec(link, n - 1))
    })
}

/// The model text of a generated graph.
fn model_text(js: &[Junction], links: &[Link]) -> String {
    let mut items = Vec::new();
    let mut bonds = Vec::new();
    for (k, j) in js.iter().enumerate() {
        let jn = format!("j{k}");
        items.push(format!("{} {jn};", if j.one { "1" } else { "0" }));
        // The storage element that sets the junction's variable.
        let (kind, var) = if j.one { ("I", "p") } else { ("C", "q") };
        let (nonlinear, m) = j.main;
        items.push(storage(kind, &format!("s{k}"), var, nonlinear, m));
        bonds.push(format!("bond {jn} -> s{k};"));
        for (e, x) in j.extras.iter().enumerate() {
            let name = format!("x{k}_{e}");
            match *x {
                Extra::Storage(nl, v) => {
                    // The other kind of storage takes the junction's variable.
                    let (kind, var) = if j.one { ("C", "q") } else { ("I", "p") };
                    items.push(storage(kind, &name, var, nl, v));
                    bonds.push(format!("bond {jn} -> {name};"));
                }
                Extra::Resistor(nl, v) => {
                    // A 1 gives its R the flow, a 0 the effort.
                    let law = match (nl, j.one) {
                        (false, _) => format!("R {name} = {v};"),
                        (true, true) => format!("R {name} {{ e: {v} * f + 0.1 * f^3 }};"),
                        (true, false) => format!("R {name} {{ f: e / {v} + 0.1 * e^3 }};"),
                    };
                    items.push(law);
                    bonds.push(format!("bond {jn} -> {name};"));
                }
                Extra::Source(timed, v) => {
                    let kind = if j.one { "Se" } else { "Sf" };
                    let value = if timed {
                        format!("{v} * sin(3 * t)")
                    } else {
                        format!("{v}")
                    };
                    items.push(format!("{kind} {name} = {value};"));
                    bonds.push(format!("bond {name} -> {jn};"));
                }
            }
        }
    }
    for (k, l) in links.iter().enumerate() {
        let (a, b) = if l.forward {
            (format!("j{k}"), format!("j{}", k + 1))
        } else {
            (format!("j{}", k + 1), format!("j{k}"))
        };
        let same = js[k].one == js[k + 1].one;
        if same || l.two_port {
            // A GY between two of a kind (a TF would let both set one variable).
            let kind = if same { "GY" } else { "TF" };
            let name = format!("t{k}");
            items.push(format!("{kind} {name} = {};", l.modulus));
            bonds.push(format!("bond {a} -> {name};"));
            bonds.push(format!("bond {name} -> {b};"));
        } else {
            bonds.push(format!("bond {a} -> {b};"));
        }
    }
    format!(
        "model random {{\n    {}\n    {}\n    output energy, power, dissipation;\n}}\n",
        items.join("\n    "),
        bonds.join("\n    ")
    )
}

fn storage(kind: &str, name: &str, var: &str, nonlinear: bool, modulus: f64) -> String {
    if nonlinear {
        format!("{kind} {name} {{ H: {var}^2 / (2 * {modulus}) + 0.05 * {var}^4 }};")
    } else {
        format!("{kind} {name} = {modulus};")
    }
}

/// max |a - b| over max |b|, the docs/CONVENTIONS.md relative comparison of vectors.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn config() -> Config {
    Config {
        cases: 300,
        rng_seed: RngSeed::Fixed(0xb9d5_0005),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_bond_graphs_agree_between_equations_and_twin(
        (js, links) in graph(),
        point in prop::collection::vec(-1.0f64..1.0, 64),
        t in 0.0f64..2.0,
    ) {
        let text = model_text(&js, &links);
        let compiled = match bgdsl_codegen::compile_text(&text) {
            Ok(c) => c,
            Err(d) => {
                let r = bgdsl_codegen::diagnostic::SourceFile::new("random.bg", text.as_str())
                    .render(&d);
                return Err(TestCaseError::fail(format!("a valid model was refused:\n{r}\n{text}")));
            }
        };
        let eq = &compiled.scenes[0];
        let n = eq.states.len();
        prop_assert!(n >= js.len(), "every junction's storage is a state:\n{text}");
        let x = &point[..n];
        let leaf = |node: &bgdsl_codegen::equations::dag::Node| match *node {
            bgdsl_codegen::equations::dag::Node::State(i) => x[i as usize],
            bgdsl_codegen::equations::dag::Node::Time => t,
            _ => 0.0,
        };
        let dx_dag = eq.dag.eval(&eq.derivative, leaf);
        let jac_ids: Vec<_> = eq.jacobian.iter().map(|e| e.value).collect();
        let jac_dag = eq.dag.eval(&jac_ids, leaf);

        let twin = bgdsl_runtime::RuntimeModel::from_text(&text).expect("loads");
        let scene = twin.scene("nominal").expect("one scene");
        let mut dx_twin = vec![0.0; n];
        scene.derivative(t, x, &[], &mut dx_twin);
        prop_assert!(dx_dag.iter().all(|v| v.is_finite()), "{dx_dag:?}\n{text}");
        prop_assert!(rel_err(&dx_twin, &dx_dag) <= 1e-12, "{dx_twin:?} vs {dx_dag:?}\n{text}");

        let pattern: Vec<(usize, usize)> = eq.jacobian.iter().map(|e| (e.row, e.col)).collect();
        let twin_pattern: Vec<(usize, usize)> = scene
            .jacobian_rows()
            .iter()
            .copied()
            .zip(scene.jacobian_cols().iter().copied())
            .collect();
        prop_assert_eq!(&twin_pattern, &pattern);
        let mut jac_twin = vec![0.0; pattern.len()];
        scene.jacobian(t, x, &[], &mut jac_twin);
        prop_assert!(rel_err(&jac_twin, &jac_dag) <= 1e-12, "{jac_twin:?} vs {jac_dag:?}\n{text}");

        // The symbolic Jacobian is the derivative's: central differences agree to truncation.
        let h = 1e-6;
        for (k, &(i, j)) in pattern.iter().enumerate() {
            let mut xp = x.to_vec();
            let mut xm = x.to_vec();
            xp[j] += h;
            xm[j] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            scene.derivative(t, &xp, &[], &mut fp);
            scene.derivative(t, &xm, &[], &mut fm);
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let scale = jac_dag.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            prop_assert!((fd - jac_dag[k]).abs() <= 1e-6 * scale, "J[{i},{j}] = {} vs {fd}\n{text}", jac_dag[k]);
        }
    }
}
