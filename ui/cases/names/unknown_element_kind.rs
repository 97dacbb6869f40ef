// `Q` is not an element kind.
bgdsl::model! {
    model m {
        Se force = 1.0;
        Q x = 2.0;
        1 v;
        bond force -> v;
    }
}

fn main() {}
