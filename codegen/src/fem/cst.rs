//! The constant-strain triangle (CST), the paper's element.
//!
//! Displacements are linear over the triangle, so the strain is constant and the element
//! stiffness is the closed form `k_e = t A B^T D B` (paper eq. 4) with no quadrature. The
//! element DOFs are ordered `[u1, v1, u2, v2, u3, v3]` (node by node, x before y), matching the
//! global numbering `2 node + {0: x, 1: y}`.

use super::material::Material;
use super::mesh::twice_signed_area;

/// The geometry of one CST: its signed area and strain-displacement matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cst {
    area: f64,
    b: [[f64; 6]; 3],
}

impl Cst {
    /// The CST with corners `p = [(x1, y1), (x2, y2), (x3, y3)]`, counter-clockwise; `None`
    /// when the signed area is not positive (clockwise or degenerate corners).
    ///
    /// With `b_i = y_j - y_k`, `c_i = x_k - x_j` for the cyclic triples `(i, j, k)` = (1, 2, 3),
    /// (2, 3, 1), (3, 1, 2), the strain `[eps_xx, eps_yy, gamma_xy] = B u` has
    ///
    /// ```text
    /// B = 1/(2A) [[b1, 0,  b2, 0,  b3, 0 ],
    ///             [0,  c1, 0,  c2, 0,  c3],
    ///             [c1, b1, c2, b2, c3, b3]]
    /// ```
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_codegen::fem::{Cst, Material, Plane};
    ///
    /// let cst = Cst::new([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).unwrap();
    /// assert_eq!(cst.area(), 0.5);
    /// let m = Material::new(1.0, 0.25, 1.0, Plane::Stress, None).unwrap();
    /// let k = cst.stiffness(&m);
    /// // A rigid translation in x stores no energy: every row sums to zero over x DOFs.
    /// for row in &k {
    ///     assert!((row[0] + row[2] + row[4]).abs() < 1e-15);
    /// }
    /// ```
    pub fn new(p: [[f64; 2]; 3]) -> Option<Cst> {
        let two_a = twice_signed_area(&p);
        if two_a.is_nan() || two_a <= 0.0 {
            return None;
        }
        let [[x1, y1], [x2, y2], [x3, y3]] = p;
        let (b1, b2, b3) = (y2 - y3, y3 - y1, y1 - y2);
        let (c1, c2, c3) = (x3 - x2, x1 - x3, x2 - x1);
        let s = 1.0 / two_a;
        let b = [
            [b1 * s, 0.0, b2 * s, 0.0, b3 * s, 0.0],
            [0.0, c1 * s, 0.0, c2 * s, 0.0, c3 * s],
            [c1 * s, b1 * s, c2 * s, b2 * s, c3 * s, b3 * s],
        ];
        Some(Cst {
            area: 0.5 * two_a,
            b,
        })
    }

    /// The area A (positive).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// The 3 x 6 strain-displacement matrix B (strain = B u, engineering shear).
    pub fn b_matrix(&self) -> [[f64; 6]; 3] {
        self.b
    }

    /// The 6 x 6 element stiffness `k_e = t A B^T D B`, symmetric positive semi-definite with
    /// exactly three zero modes (two translations and the infinitesimal rotation).
    pub fn stiffness(&self, material: &Material) -> [[f64; 6]; 6] {
        let d = material.d_matrix();
        let ta = material.thickness() * self.area;
        // DB first (3 x 6), then B^T (DB): 18 + 36 short dot products, no temporaries on the heap.
        let mut db = [[0.0; 6]; 3];
        for r in 0..3 {
            for c in 0..6 {
                db[r][c] = (0..3).map(|k| d[r][k] * self.b[k][c]).sum();
            }
        }
        let mut k = [[0.0; 6]; 6];
        for r in 0..6 {
            for c in r..6 {
                let v = ta * (0..3).map(|s| self.b[s][r] * db[s][c]).sum::<f64>();
                // Filling both triangles from one product keeps k_e exactly symmetric.
                k[r][c] = v;
                k[c][r] = v;
            }
        }
        k
    }

    /// The lumped mass per node and direction, `rho t A / 3`, when the material has a density:
    /// the element's mass shared equally by its three corners (the row-sum lumping of the
    /// consistent CST mass matrix).
    pub fn lumped_mass(&self, material: &Material) -> Option<f64> {
        material
            .density()
            .map(|rho| rho * material.thickness() * self.area / 3.0)
    }
}
