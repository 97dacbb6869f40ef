// Two effort sources on one 0-junction: both set its effort.
bgdsl::model! {
    model m {
        Se a = 1.0;
        Se b = 2.0;
        0 j;
        C cap = 0.5;
        bond a -> j;
        bond b -> j;
        bond j -> cap;
    }
}

fn main() {}
