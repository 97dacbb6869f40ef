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
}
