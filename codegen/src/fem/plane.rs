//! The two-dimensional idealisation of a body: plane stress or plane strain.

use std::fmt;

/// The two-dimensional idealisation of a thin or a long body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Plane {
    /// Thin plate, free faces: `sigma_zz = 0`. Finite for every `nu` up to 0.5.
    Stress,
    /// Long body, constrained faces: `eps_zz = 0`. D grows like `1 / (1 - 2 nu)`.
    Strain,
}

impl fmt::Display for Plane {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Plane::Stress => "stress",
            Plane::Strain => "strain",
        })
    }
}
