// Two elements with the same name.
bgdsl::model! {
    model m {
        Se force = 1.0;
        1 v;
        I mass = 2.0;
        C mass = 0.5;
        bond force -> v;
        bond v -> mass;
    }
}

fn main() {}
