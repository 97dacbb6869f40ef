// A transformer needs exactly two bonds.
bgdsl::model! {
    model m {
        Se src = 1.0;
        TF lever = 2.0;
        bond src -> lever;
    }
}

fn main() {}
