//! A scene's own parameter values reach everything it evaluates: its laws, its horizon and its
//! output step; and a parameter that fixes a mesh's geometry cannot be changed by a scene
//! (more such cases, with their locations, are in tests/cases/err/).

const MODEL: &str = "
model decay {
    param tau = 2.0;
    param T = 5.0 * tau;
    C c { compliance: 1.0 };
    R r { resistance: tau };
    bond c -> r;
    horizon T;
    sample tau / 10.0;
    init c.q = 1.0;
    output c.q;
    scene base { }
    scene fast { tau = 0.5; horizon T; sample tau / 10.0; }
}
";

#[test]
fn scene_horizon_and_sample_use_the_scene_parameters() {
    let c = bgdsl_codegen::compile_text(MODEL).unwrap();
    let base = &c.model.scenes[0];
    let fast = &c.model.scenes[1];
    assert_eq!((base.horizon, base.sample), (Some(10.0), Some(0.2)));
    // Evaluated with tau = 0.5 (T = 2.5): before, these took the declared tau.
    assert_eq!(fast.horizon, Some(2.5));
    assert_eq!(fast.sample, Some(0.05));
}

#[test]
fn a_scene_cannot_change_a_mesh_dimension_but_may_set_it_to_its_value() {
    let text = "
model strip {
    param len = 0.02;
    material rubber = elastic { E: 200.0, nu: 0.3, plane: strain, thickness: 0.01 };
    mesh pad = grid { x: 0.0..len, y: 0.0..0.01, cells: 2 x 1, split: diagonal, material: rubber };
    fix pad.left;
    1 v = pad.dofs;
    C K = pad.stiffness;
    I M = pad.point_mass(0.002);
    bond v -> K; bond v -> M;
    scene long { len = 0.04; }
    scene same { len = 0.02; }
}
";
    let e = bgdsl_codegen::compile_text(text).unwrap_err();
    assert_eq!(e.errors.len(), 1, "{e}");
    assert!(
        e.errors[0].message.contains(
            "scene `long` sets `len` = 0.04 (declared 0.02), which fixes the geometry of mesh `pad`"
        ),
        "{e}"
    );
}
