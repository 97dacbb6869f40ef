// A nonlinear series resistor in front of linear ones, with no storage element that fixes the
// flow or effort between them: SCAP leaves an algebraic loop through the nonlinear `r1`.
bgdsl::model! {
    model m {
        Se src = 1.0;
        1 j;
        R r1 { e: f^3 };
        0 k;
        R r2 = 1.0;
        1 n;
        R r3 = 2.0;
        C cap = 0.5;
        bond src -> j;
        bond j -> r1;
        bond j -> k;
        bond k -> r2;
        bond k -> n;
        bond n -> r3;
        bond n -> cap;
    }
}

fn main() {}
