//! Every derivative form (`form = straight | dense | tables | blocks`, and the default `auto` that the
//! cost model chooses) against the run-time twin, on every scene of the paper's fingertip, of
//! the driven fingertip (inputs: `B u` terms) and of `two_mass_loads` (time functions: a `c(t)`
//! computed per call); and the dense and table forms against each other and against `c + A x`
//! rebuilt from the module's own `JAC_ROWS`, `JAC_COLS` and `A_VALUES`; the block form (summed
//! in another order) against the same to rounding.

use bgdsl::System;
use bgdsl_runtime::RuntimeModel;
use bgdsl_tests::{compare_systems, rel_err};

mod straight {
    bgdsl::model!(form = straight, file = "../models/fingertip.bg");
    bgdsl::model!(form = straight, file = "../models/fingertip_driven.bg");
    bgdsl::model!(form = straight, file = "../models/two_mass_loads.bg");
}
mod dense {
    bgdsl::model!(form = dense, file = "../models/fingertip.bg");
    bgdsl::model!(form = dense, file = "../models/fingertip_driven.bg");
    bgdsl::model!(form = dense, file = "../models/two_mass_loads.bg");
}
mod tables {
    bgdsl::model!(form = tables, file = "../models/fingertip.bg");
    bgdsl::model!(form = tables, file = "../models/fingertip_driven.bg");
    bgdsl::model!(form = tables, file = "../models/two_mass_loads.bg");
}
mod blocks {
    bgdsl::model!(form = blocks, file = "../models/fingertip.bg");
    bgdsl::model!(form = blocks, file = "../models/fingertip_driven.bg");
    bgdsl::model!(form = blocks, file = "../models/two_mass_loads.bg");
    bgdsl::model!(form = blocks, file = "../models/mass_spring_damper.bg");
}

type Lookup = fn(&str) -> Option<&'static dyn System>;
/// A model file, its scenes, and `(form, lookup)` for each form under test.
type Case = (
    &'static str,
    &'static [&'static str],
    Vec<(&'static str, Lookup)>,
);

/// Every model and form under test; `auto` is the checked-in default emission where there is
/// one.
fn cases() -> Vec<Case> {
    vec![
        (
            "fingertip.bg",
            straight::fingertip::SCENES,
            vec![
                ("auto", bgdsl_generated::fingertip::scene as Lookup),
                ("straight", straight::fingertip::scene),
                ("dense", dense::fingertip::scene),
                ("tables", tables::fingertip::scene),
                ("blocks", blocks::fingertip::scene),
            ],
        ),
        (
            "fingertip_driven.bg",
            straight::fingertip_driven::SCENES,
            vec![
                ("straight", straight::fingertip_driven::scene as Lookup),
                ("dense", dense::fingertip_driven::scene),
                ("tables", tables::fingertip_driven::scene),
                ("blocks", blocks::fingertip_driven::scene),
            ],
        ),
        (
            "two_mass_loads.bg",
            straight::two_mass_loads::SCENES,
            vec![
                ("auto", bgdsl_generated::two_mass_loads::scene as Lookup),
                ("straight", straight::two_mass_loads::scene),
                ("dense", dense::two_mass_loads::scene),
                ("tables", tables::two_mass_loads::scene),
                ("blocks", blocks::two_mass_loads::scene),
            ],
        ),
    ]
}

fn twin(file: &str) -> RuntimeModel {
    let path = format!("{}/../models/{file}", env!("CARGO_MANIFEST_DIR"));
    RuntimeModel::load(std::path::Path::new(&path)).expect("the model loads")
}

/// Displacements of a millimetre, momenta of 1e-5 (the fingertip's scale), inputs of 0.01.
fn scales(sys: &dyn System) -> (Vec<f64>, Vec<f64>) {
    let x = (0..sys.n_states())
        .map(|i| match sys.state_kind(i) {
            bgdsl::StateKind::Displacement => 1e-3,
            bgdsl::StateKind::Momentum => 1e-5,
        })
        .collect();
    (x, vec![0.01; sys.n_inputs()])
}

#[test]
fn every_form_matches_the_twin_on_every_scene() {
    for (file, scenes, forms) in cases() {
        let model = twin(file);
        for &name in scenes {
            let t = model.scene(name).expect("the twin has the scene");
            for &(form, lookup) in &forms {
                let g = lookup(name).expect("the generated model has the scene");
                assert_eq!(g.jacobian_rows(), t.jacobian_rows(), "{file} {name} {form}");
                assert_eq!(g.jacobian_cols(), t.jacobian_cols(), "{file} {name} {form}");
                let (xs, us) = scales(g);
                let a = compare_systems(g, &t, &xs, &us, 10.0, 25, 13);
                assert!(a.worst() <= 1e-12, "{file} {name}, form {form}: {a:?}");
            }
        }
    }
}

/// `c + A x + B u` from the scene's own pattern and values, with `c` the derivative at zero.
fn affine_reference(g: &dyn System, t: f64, x: &[f64], u: &[f64], a_values: &[f64]) -> Vec<f64> {
    let n = g.n_states();
    let mut c = vec![0.0; n];
    g.derivative(t, &vec![0.0; n], u, &mut c);
    for ((&i, &j), &v) in g
        .jacobian_rows()
        .iter()
        .zip(g.jacobian_cols())
        .zip(a_values)
    {
        c[i] += v * x[j];
    }
    c
}

#[test]
fn dense_and_table_forms_are_the_same_product() {
    use dense::fingertip as d;
    use tables::fingertip as tb;
    // The dense form holds A column-major, zeros included; same values as A_VALUES.
    let a: [[f64; d::case1::N]; d::case1::N] = bgdsl::dense(
        &d::case1::JAC_ROWS,
        &d::case1::JAC_COLS,
        &d::case1::A_VALUES,
    );
    for (j, col) in d::case1::A_COLS.iter().enumerate() {
        for (i, &v) in col.iter().enumerate() {
            assert_eq!(v.to_bits(), a[i][j].to_bits(), "A[{i}][{j}]");
        }
    }
    let mut r = bgdsl_tests::rng(5);
    for name in d::SCENES {
        let (gd, gt) = (d::scene(name).unwrap(), tb::scene(name).unwrap());
        let n = gd.n_states();
        let mut jac = vec![0.0; gd.jacobian_nnz()];
        gd.jacobian(0.0, &vec![0.0; n], &[], &mut jac);
        for _ in 0..20 {
            let x = bgdsl_tests::random_vec(&mut r, n, 1e-3);
            let (mut yd, mut yt) = (vec![0.0; n], vec![0.0; n]);
            gd.derivative(0.0, &x, &[], &mut yd);
            gt.derivative(0.0, &x, &[], &mut yt);
            // Both sum each row in column order from c: the same bits.
            assert!(
                yd.iter().zip(&yt).all(|(p, q)| p.to_bits() == q.to_bits()),
                "{name}: dense and tables differ"
            );
            let want = affine_reference(gd, 0.0, &x, &[], &jac);
            assert!(
                rel_err(&yd, &want) <= 1e-14,
                "{name}: {}",
                rel_err(&yd, &want)
            );
        }
    }
}

#[test]
fn the_block_form_is_the_affine_product_to_rounding() {
    // Every scene of four models: the fingertip (pairs of a node's x and y), the driven one
    // (`B u`), the loads (a `c(t)` computed per call) and the mass-spring-damper (one pair,
    // q and p, a block with both parts).
    let models: [(&[&str], Lookup); 4] = [
        (blocks::fingertip::SCENES, blocks::fingertip::scene),
        (
            blocks::fingertip_driven::SCENES,
            blocks::fingertip_driven::scene,
        ),
        (
            blocks::two_mass_loads::SCENES,
            blocks::two_mass_loads::scene,
        ),
        (
            blocks::mass_spring_damper::SCENES,
            blocks::mass_spring_damper::scene,
        ),
    ];
    let mut r = bgdsl_tests::rng(11);
    for (scenes, lookup) in models {
        for &name in scenes {
            let g = lookup(name).unwrap();
            let n = g.n_states();
            let mut jac = vec![0.0; g.jacobian_nnz()];
            g.jacobian(0.0, &vec![0.0; n], &vec![0.0; g.n_inputs()], &mut jac);
            for k in 0..20 {
                let t = 0.37 * k as f64;
                let x = bgdsl_tests::random_vec(&mut r, n, 1e-3);
                let u = bgdsl_tests::random_vec(&mut r, g.n_inputs(), 1e-2);
                let mut y = vec![0.0; n];
                g.derivative(t, &x, &u, &mut y);
                // `c + B u` from the derivative at x = 0 (checked against the twin in
                // `every_form_matches_the_twin_on_every_scene`), `A x` from `A_VALUES`.
                let want = affine_reference(g, t, &x, &u, &jac);
                let e = rel_err(&y, &want);
                assert!(e <= 1e-14, "{name} at t = {t}: {e:e}");
            }
        }
    }
}
