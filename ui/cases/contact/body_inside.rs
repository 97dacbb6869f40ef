//! A body that starts inside the mesh is an error naming the nodes it overlaps.
bgdsl::model! {
    model body_inside {
        material m = elastic { E: 1000.0, nu: 0.5, plane: stress, thickness: 0.005 };
        mesh pad = grid { x: 0.0..0.03, y: 0.0..0.01, cells: 6 x 2, split: diagonal, material: m };
        fix pad.bottom;
        body roller = circle { radius: 0.01, at: [0.015, 0.019] };
        1 v = pad.dofs;
        C K = pad.stiffness;
        I M = pad.point_mass(0.01);
        1 w = roller.dofs;
        Sf drive = roller.dofs;
        I Mr = roller.inertia(0.05, 2.5e-6);
        C touch = contact(roller, pad.top) { dhat: 2e-4, kappa: 1e5 };
        bond v -> K; bond v -> M; bond v -> touch; bond w -> touch; bond drive -> w; bond w -> Mr;
        output touch.fy;
    }
}

fn main() {}
