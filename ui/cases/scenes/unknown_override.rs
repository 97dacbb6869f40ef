// A scene overrides a name the model does not have.
bgdsl::model! {
    model m {
        param k = 2.0;
        Se force = 1.0;
        1 v;
        C spring { stiffness: k };
        bond force -> v;
        bond v -> spring;
        scene stiff { kk = 4.0; }
    }
}

fn main() {}
