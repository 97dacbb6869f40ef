// Every bad option is reported, not only the first.
bgdsl::model! {
    precision = f16,
    table_threshold = many,
    colour = blue,
    model m {
        1 v;  I mass = 1.0;  C spring { stiffness: 1.0 };
        bond v -> mass;  bond v -> spring;
        output spring.q;
    }
}

fn main() {}
