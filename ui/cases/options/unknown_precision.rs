// `precision` takes `f64` or `f32`.
bgdsl::model! {
    precision = f16,
    model m {
        1 v;  I mass = 1.0;  C spring { stiffness: 1.0 };
        bond v -> mass;  bond v -> spring;
        output spring.q;
    }
}

fn main() {}
