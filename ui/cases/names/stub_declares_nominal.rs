// A model without scenes has the one scene `nominal`; after an error its module is still
// declared, so `m::nominal::N` adds no second error.
bgdsl::model! {
    model m {
        Se force = 1.0;
        1 v;
        I mass = 2.0;
        bond force -> v;
        bond v -> mas;
    }
}

fn main() {
    let _ = m::nominal::N;
}
