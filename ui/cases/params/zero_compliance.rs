// A compliance must be positive.
bgdsl::model! {
    model m {
        Se force = 1.0;
        1 v;
        C spring { compliance: 0.0 };
        bond force -> v;
        bond v -> spring;
    }
}

fn main() {}
