//! Young's modulus must be positive.
bgdsl::model! {
    model pad_nonpositive_modulus {
        material m = elastic { E: 0.0, nu: 0.3, plane: stress, thickness: 0.005 };
        mesh pad = grid { x: 0.0..0.02, y: 0.0..0.01, cells: 2 x 1, split: diagonal, material: m };
        fix pad.bottom;
        node tip = pad.top[1];
        node corner = pad.bottom[0];
        1 v = pad.dofs;
        C K = pad.stiffness;
        I M = pad.point_mass(0.01);
        Se load = pad.dofs;
        bond load -> v; bond v -> K; bond v -> M;
        output tip.uy;
        scene s { load.tip = [0.0, -0.01]; }
    }
}

fn main() {}
