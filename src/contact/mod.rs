//! Wheel/rail normal contact (DESIGN.md section 5): the Hertz solution and (later in this
//! module) the non-Hertzian influence-coefficient solvers on a potential contact area.
//!
//! Both bodies are linear elastic half-spaces; x runs along the rail (rolling direction),
//! y across it, z into the bodies; the origin is the nominal contact point.

pub mod hertz;

pub use hertz::{HertzContact, PrincipalRadii};

/// Why a contact problem could not be set up or solved.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    /// An input value is outside its admissible range.
    #[error("contact input `{name}` = {value}: expected {expected}")]
    InvalidInput {
        /// Which input (a scenario key where there is one).
        name: String,
        /// The value found.
        value: String,
        /// What would have been accepted.
        expected: String,
    },
}

impl ContactError {
    /// An [`ContactError::InvalidInput`] for `name`.
    pub fn invalid(name: &str, value: impl std::fmt::Display, expected: impl Into<String>) -> Self {
        Self::InvalidInput {
            name: name.to_string(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}

/// A linear elastic, isotropic material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E in Pa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio nu (dimensionless).
    pub poisson_ratio: f64,
}

impl Material {
    /// A checked material: E finite and > 0, 0 <= nu < 0.5.
    pub fn new(youngs_modulus_pa: f64, poisson_ratio: f64) -> Result<Self, ContactError> {
        Self::checked(
            youngs_modulus_pa,
            poisson_ratio,
            "youngs_modulus_pa",
            "poisson_ratio",
        )
    }

    /// As [`Material::new`], with the names used in error messages (scenario keys).
    fn checked(e_pa: f64, nu: f64, e_name: &str, nu_name: &str) -> Result<Self, ContactError> {
        if !(e_pa.is_finite() && e_pa > 0.0) {
            return Err(ContactError::invalid(e_name, e_pa, "a finite value > 0"));
        }
        if !(nu.is_finite() && (0.0..0.5).contains(&nu)) {
            return Err(ContactError::invalid(nu_name, nu, "a value in [0, 0.5)"));
        }
        Ok(Self {
            youngs_modulus_pa: e_pa,
            poisson_ratio: nu,
        })
    }

    /// Shear modulus G = E / (2 (1 + nu)) in Pa.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// Contact modulus E* of two bodies, 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2
/// (Johnson, Contact Mechanics, eq. 4.22), in Pa.
pub fn contact_modulus_pa(a: &Material, b: &Material) -> f64 {
    let compliance = (1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus_pa
        + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus_pa;
    1.0 / compliance
}

/// Wheel and rail materials from a scenario (`contact.wheel_*` and `rail.*`).
pub fn scenario_materials(s: &crate::Scenario) -> Result<(Material, Material), ContactError> {
    let wheel = Material::checked(
        s.contact.wheel_youngs_modulus_pa,
        s.contact.wheel_poisson_ratio,
        "contact.wheel_youngs_modulus_pa",
        "contact.wheel_poisson_ratio",
    )?;
    let rail = Material::checked(
        s.rail.youngs_modulus_pa,
        s.rail.poisson_ratio,
        "rail.youngs_modulus_pa",
        "rail.poisson_ratio",
    )?;
    Ok((wheel, rail))
}
