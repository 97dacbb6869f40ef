//! Triangles are listed counter-clockwise.
bgdsl::model! {
    model pad_clockwise_triangle {
        material m = elastic { E: 1000.0, nu: 0.3, plane: stress, thickness: 0.005 };
        mesh pad = triangles { nodes: [[0.0, 0.0], [0.02, 0.0], [0.0, 0.01], [0.02, 0.01]], triangles: [[0, 1, 3], [0, 2, 3]], material: m };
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
