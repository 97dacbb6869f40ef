// A missing `;` after an element declaration.
bgdsl::model! {
    model m {
        Se force = 1.0
        1 v;
        bond force -> v;
    }
}

fn main() {}
