// Options are `file`, `precision` and `table_threshold`.
bgdsl::model! {
    precison = f32,
    model m {
        1 v;  I mass = 1.0;  C spring { stiffness: 1.0 };
        bond v -> mass;  bond v -> spring;
        output spring.q;
    }
}

fn main() {}
