// A bond to a name that is not declared.
bgdsl::model! {
    model m {
        Se force = 1.0;
        1 v;
        I mass = 2.0;
        bond force -> v;
        bond v -> mas;
    }
}

fn main() {}
