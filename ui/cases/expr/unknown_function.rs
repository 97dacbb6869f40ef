// `foo` is not a function of the language.
bgdsl::model! {
    model m {
        Se force = foo(1.0);
        1 v;
        I mass = 2.0;
        bond force -> v;
        bond v -> mass;
    }
}

fn main() {}
