// A mass must be positive.
bgdsl::model! {
    model m {
        Se force = 1.0;
        1 v;
        I mass = -2.0;
        bond force -> v;
        bond v -> mass;
    }
}

fn main() {}
