// 1e40 N/m does not fit f32: an error at the scene, not a literal rustc rejects.
bgdsl::model! {
    precision = f32,
    model m {
        1 v;  I mass = 1.0;  C spring { stiffness: 1e40 };
        bond v -> mass;  bond v -> spring;
        output spring.q;
        scene stiff { }
    }
}

fn main() {}
