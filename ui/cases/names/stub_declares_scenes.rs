// After an error, the model's module still declares its scene modules (with their sizes), so
// code that names them adds no second error.
bgdsl::model! {
    model m {
        Se force = 1.0;
        1 v;
        I mass = 2.0;
        bond force -> v;
        bond v -> mas;
        scene heavy { mass = 4.0; }
        scene light { mass = 1.0; }
    }
}

fn main() {
    let x: [m::heavy::Scalar; m::heavy::N] = [0.0; m::heavy::N];
    let _ = (x, m::light::N, m::light::NU, m::light::NY);
    // The rest of a scene's items, and its `Scene` as a `bgdsl::System`.
    let mut dx = m::heavy::X0;
    m::heavy::derivative(0.0, &m::heavy::X0, &[], &mut dx);
    let _ = (m::heavy::STATE_NAMES, m::heavy::OUTPUT_NAMES, m::heavy::JAC_ROWS, m::SCENES);
    let _: &dyn bgdsl::System = &m::light::Scene;
    let _ = m::scene("heavy");
}
