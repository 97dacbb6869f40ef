//! Isotropic elastic materials in two dimensions: linear elastic (small strain) or
//! Neo-Hookean (hyperelastic, large deformation; [`Constitutive`]).
//!
//! A [`Material`] is validated once, in [`Material::new`]; afterwards its D matrix always
//! exists. The strain vector is `[eps_xx, eps_yy, gamma_xy]` with the *engineering* shear
//! strain `gamma_xy = du/dy + dv/dx` (twice the tensor shear strain), so the shear entry of D
//! is the shear modulus `G = E / (2 (1 + nu))` itself.

use super::error::FemError;
pub use super::plane::Plane;

/// The constitutive law of a [`Material`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Constitutive {
    /// Linear elasticity, `sigma = D eps` (small strain): `material m = elastic { .. }`.
    #[default]
    LinearElastic,
    /// Compressible Neo-Hookean hyperelasticity (large deformation), with the same E and nu
    /// as its small-strain limit: `material m = neo_hookean { .. }` (docs/FEM.md).
    NeoHookean,
}

/// A validated elastic material with its out-of-plane thickness.
///
/// The fields are private so that an invalid material (for which `D` would not exist) cannot
/// be built; read them with the accessors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    e: f64,
    nu: f64,
    thickness: f64,
    plane: Plane,
    density: Option<f64>,
    law: Constitutive,
}

impl Material {
    /// Validates and builds a material.
    ///
    /// Requires `E > 0`, `thickness > 0`, `density > 0` when given (all finite), and
    /// `-1 < nu <= 0.5` in plane stress, `-1 < nu < 0.5` in plane strain. Plane strain at
    /// `nu = 0.5` gets its own error ([`FemError::IncompressiblePlaneStrain`]) because the
    /// remedy differs: switch to plane stress or back off from incompressibility.
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_codegen::fem::{Material, Plane};
    ///
    /// // The paper's silicone: E = 1000 N/m^2, nu = 0.5, plane stress, t = 5 mm.
    /// let m = Material::new(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap();
    /// let d = m.d_matrix();
    /// assert!((d[0][0] - 4000.0 / 3.0).abs() < 1e-9);
    /// assert!(Material::new(1000.0, 0.5, 0.005, Plane::Strain, None).is_err());
    /// ```
    pub fn new(
        e: f64,
        nu: f64,
        thickness: f64,
        plane: Plane,
        density: Option<f64>,
    ) -> Result<Material, FemError> {
        // Written as `!(x > 0)` so that NaN is rejected too.
        if !(e.is_finite() && e > 0.0) {
            return Err(FemError::NonPositiveModulus { e });
        }
        if plane == Plane::Strain && nu == 0.5 {
            return Err(FemError::IncompressiblePlaneStrain { nu });
        }
        let nu_ok = match plane {
            Plane::Stress => nu > -1.0 && nu <= 0.5,
            Plane::Strain => nu > -1.0 && nu < 0.5,
        };
        if !nu_ok {
            return Err(FemError::PoissonOutOfRange { nu, plane });
        }
        if !(thickness.is_finite() && thickness > 0.0) {
            return Err(FemError::NonPositiveThickness { thickness });
        }
        if let Some(density) = density
            && !(density.is_finite() && density > 0.0)
        {
            return Err(FemError::NonPositiveDensity { density });
        }
        Ok(Material {
            e,
            nu,
            thickness,
            plane,
            density,
            law: Constitutive::LinearElastic,
        })
    }

    /// Validates and builds a Neo-Hookean material: the checks of [`Material::new`], except
    /// that plane strain at `nu = 0.5` is [`FemError::InfiniteLameLambda`] (the bulk term
    /// `lambda = E nu / ((1 + nu)(1 - 2 nu))` is infinite). Its linearization at the
    /// reference state is the linear elastic material with the same E, nu and plane, so
    /// [`Material::d_matrix`] is its initial tangent.
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl_codegen::fem::{Constitutive, Material, Plane};
    ///
    /// let m = Material::neo_hookean(1000.0, 0.5, 0.005, Plane::Stress, None).unwrap();
    /// assert_eq!(m.law(), Constitutive::NeoHookean);
    /// assert_eq!(m.lame(), (1000.0 / 3.0, None)); // incompressible: lambda infinite
    /// assert!(Material::neo_hookean(1000.0, 0.5, 0.005, Plane::Strain, None).is_err());
    /// ```
    pub fn neo_hookean(
        e: f64,
        nu: f64,
        thickness: f64,
        plane: Plane,
        density: Option<f64>,
    ) -> Result<Material, FemError> {
        if plane == Plane::Strain && nu == 0.5 {
            return Err(FemError::InfiniteLameLambda { nu });
        }
        let m = Material::new(e, nu, thickness, plane, density)?;
        Ok(Material {
            law: Constitutive::NeoHookean,
            ..m
        })
    }

    /// The constitutive law.
    pub fn law(&self) -> Constitutive {
        self.law
    }

    /// The Lame constants `(mu, lambda)`: `mu = E / (2 (1 + nu))` and
    /// `lambda = E nu / ((1 + nu)(1 - 2 nu))`, `None` at `nu = 0.5` (incompressible: only
    /// plane stress admits it).
    pub fn lame(&self) -> (f64, Option<f64>) {
        let (e, nu) = (self.e, self.nu);
        let lambda = (nu < 0.5).then(|| e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)));
        (self.shear_modulus(), lambda)
    }

    /// Young's modulus E (N/m^2).
    pub fn e(&self) -> f64 {
        self.e
    }

    /// Poisson's ratio nu.
    pub fn nu(&self) -> f64 {
        self.nu
    }

    /// Out-of-plane thickness t (m).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    /// The plane assumption.
    pub fn plane(&self) -> Plane {
        self.plane
    }

    /// Mass density rho (kg/m^3), if given.
    pub fn density(&self) -> Option<f64> {
        self.density
    }

    /// Shear modulus `G = E / (2 (1 + nu))`, the same in plane stress and plane strain.
    pub fn shear_modulus(&self) -> f64 {
        self.e / (2.0 * (1.0 + self.nu))
    }

    /// The constitutive matrix D with `sigma = D eps`, `eps = [eps_xx, eps_yy, gamma_xy]`.
    ///
    /// Plane stress: `D = E / (1 - nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]]`.
    ///
    /// Plane strain: `D = E / ((1 + nu)(1 - 2 nu)) [[1 - nu, nu, 0], [nu, 1 - nu, 0],
    /// [0, 0, (1 - 2 nu) / 2]]`.
    ///
    /// In both the shear entry equals G, which is the check on the engineering-shear
    /// convention: at nu = 0.5 in plane stress `D = (E / 3) [[4, 2, 0], [2, 4, 0], [0, 0, 1]]`.
    pub fn d_matrix(&self) -> [[f64; 3]; 3] {
        let (e, nu) = (self.e, self.nu);
        match self.plane {
            Plane::Stress => {
                let c = e / (1.0 - nu * nu);
                [
                    [c, c * nu, 0.0],
                    [c * nu, c, 0.0],
                    [0.0, 0.0, c * (1.0 - nu) / 2.0],
                ]
            }
            Plane::Strain => {
                let c = e / ((1.0 + nu) * (1.0 - 2.0 * nu));
                [
                    [c * (1.0 - nu), c * nu, 0.0],
                    [c * nu, c * (1.0 - nu), 0.0],
                    [0.0, 0.0, c * (1.0 - 2.0 * nu) / 2.0],
                ]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shear_entry_is_g_in_both_planes() {
        for plane in [Plane::Stress, Plane::Strain] {
            let m = Material::new(210.0, 0.3, 1.0, plane, None).unwrap();
            assert!((m.d_matrix()[2][2] - m.shear_modulus()).abs() < 1e-12);
        }
    }

    #[test]
    fn neo_hookean_lame_constants() {
        let m = Material::neo_hookean(210.0, 0.3, 1.0, Plane::Strain, None).unwrap();
        let (mu, lambda) = m.lame();
        assert!((mu - 210.0 / 2.6).abs() < 1e-12);
        assert!((lambda.unwrap() - 210.0 * 0.3 / (1.3 * 0.4)).abs() < 1e-12);
        assert_eq!(
            Material::neo_hookean(1.0, 0.5, 1.0, Plane::Strain, None),
            Err(FemError::InfiniteLameLambda { nu: 0.5 })
        );
        assert!(Material::neo_hookean(1.0, 0.6, 1.0, Plane::Stress, None).is_err());
        assert_eq!(
            Material::new(1.0, 0.3, 1.0, Plane::Stress, None)
                .unwrap()
                .law(),
            Constitutive::LinearElastic
        );
    }

    #[test]
    fn nan_is_rejected() {
        assert!(Material::new(f64::NAN, 0.3, 1.0, Plane::Stress, None).is_err());
        assert!(Material::new(1.0, f64::NAN, 1.0, Plane::Stress, None).is_err());
        assert!(Material::new(1.0, 0.3, f64::NAN, Plane::Stress, None).is_err());
        assert!(Material::new(1.0, 0.3, 1.0, Plane::Stress, Some(f64::NAN)).is_err());
    }
}
