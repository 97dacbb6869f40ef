use bgdsl::System;

bgdsl::model!(file = "../models/mass_spring_damper.bg");

#[test]
fn generated_and_runtime_agree_on_msd() {
    let rt =
        bgdsl_runtime::RuntimeModel::load(std::path::Path::new("../models/mass_spring_damper.bg"))
            .unwrap();
    let twin = rt.scene("nominal").unwrap();
    let generated = mass_spring_damper::nominal::Model;
    let mut rng = bgdsl_tests::rng(1);
    for _ in 0..100 {
        let x = bgdsl_tests::random_vec(&mut rng, 2, 1.0);
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        generated.derivative(0.0, &x, &[], &mut a);
        twin.derivative(0.0, &x, &[], &mut b);
        assert!(bgdsl_tests::rel_err(&a, &b) <= 1e-12);
    }
}
