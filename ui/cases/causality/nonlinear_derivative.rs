// An effort source fixes the effort of a nonlinear capacitor: derivative causality on
// nonlinear storage cannot be eliminated.
bgdsl::model! {
    model m {
        Se src = 1.0;
        0 j;
        C cap { H: 0.5 * q^2 + 0.25 * q^4 };
        bond src -> j;
        bond j -> cap;
    }
}

fn main() {}
