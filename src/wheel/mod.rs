//! The flexible wheel: an axisymmetric finite-element model of the wheel built from its
//! half cross-section, its modes by circumferential order (nodal diameters), its point
//! receptance at the contact and the boundary mode shapes for sound radiation
//! (docs/wheel.md).
//!
//! - [`section`]: the cross-section polygon (CSV or built in) and its surface parts;
//! - [`mesh`]: 6-node triangles by refined constrained Delaunay triangulation;
//! - [`element`]: the axisymmetric solid element of harmonic n;
//! - [`assembly`]: the harmonic stiffness and mass, the bore condition, sparse LDL^T;
//! - [`eigen`]: shift-invert Lanczos with a Sturm-sequence completeness check;
//! - [`modal`]: the modal basis, classification, receptance, boundary shapes;
//! - [`harmonic`]: the direct harmonic response (the receptance's independent check);
//! - [`cache`]: the on-disk cache of the basis;
//! - [`radiation`]: the modes' radiated power matrices by the boundary-element method.

pub mod assembly;
pub mod cache;
pub mod eigen;
pub mod element;
pub mod harmonic;
pub mod mesh;
pub mod modal;
pub mod radiation;
pub mod section;

pub use assembly::BoreCondition;
pub use element::Material;
pub use modal::{
    BoundaryNode, HarmonicSummary, ModalDamping, ModeFamily, WheelBoundary, WheelModalBasis,
    WheelMode, WheelSpec,
};
pub use section::{BoundaryPart, WheelSection};

/// Why a wheel computation failed.
#[derive(Debug, thiserror::Error)]
pub enum WheelError {
    /// The cross-section is invalid (names the file, line and column where it can).
    #[error("wheel cross-section: {0}")]
    Section(String),
    /// The contact point is not on the tread.
    #[error("wheel contact point: {0}")]
    Contact(String),
    /// Meshing failed.
    #[error("wheel mesh: {0}")]
    Mesh(String),
    /// The sparse matrices could not be built.
    #[error("wheel assembly: {0}")]
    Assembly(String),
    /// The eigen-solution failed or is incomplete.
    #[error("wheel modes: {0}")]
    Eigen(String),
    /// The modal cache could not be used.
    #[error("wheel modal cache: {0}")]
    Cache(String),
    /// The modes' sound radiation could not be computed.
    #[error("wheel radiation: {0}")]
    Radiation(String),
}

impl WheelSpec {
    /// The spec of a scenario's `[wheel]` section: the cross-section read (a CSV path is
    /// resolved against the scenario's directory) and, for the flexible model, the radius
    /// of the running circle at `wheel.contact_z_m` checked against
    /// `vehicle.wheel_radius_m` (within [`crate::scenario::CONTACT_RADIUS_TOLERANCE_M`]).
    pub fn from_scenario(s: &crate::Scenario) -> Result<Self, WheelError> {
        use crate::scenario::{CONTACT_RADIUS_TOLERANCE_M, MaxNodalDiameters, WheelModelKind};
        let w = &s.wheel;
        let section = WheelSection::from_spec(&w.cross_section, &s.resolve_path(&w.cross_section))
            .map_err(|e| match e {
                WheelError::Section(m) => WheelError::Section(format!(
                    "wheel.cross_section = \"{}\": {m}",
                    w.cross_section
                )),
                other => other,
            })?;
        let (_, contact) =
            modal::contact_section(&section, w.contact_z_m).map_err(|e| match e {
                WheelError::Contact(m) => WheelError::Contact(format!("wheel.contact_z_m: {m}")),
                other => other,
            })?;
        if w.model == WheelModelKind::Flexible
            && (contact[0] - s.vehicle.wheel_radius_m).abs() > CONTACT_RADIUS_TOLERANCE_M
        {
            return Err(WheelError::Contact(format!(
                "wheel.contact_z_m = {} m meets the tread at r = {:.5} m, but \
                 vehicle.wheel_radius_m = {} m: they must agree within {} m (move the \
                 running circle or set the radius)",
                w.contact_z_m, contact[0], s.vehicle.wheel_radius_m, CONTACT_RADIUS_TOLERANCE_M
            )));
        }
        Ok(Self {
            section,
            material: Material {
                youngs_modulus_pa: w.youngs_modulus_pa,
                poisson_ratio: w.poisson_ratio,
                density_kg_m3: w.density_kg_m3,
            },
            bore: w.bore,
            contact_z_m: w.contact_z_m,
            max_frequency_hz: w.max_frequency_hz,
            max_nodal_diameters: match w.max_nodal_diameters {
                MaxNodalDiameters::Auto => None,
                MaxNodalDiameters::Order(n) => Some(n),
            },
            element_size_m: w.element_size_m,
            damping: ModalDamping {
                n0: w.damping_ratio_n0,
                n1: w.damping_ratio_n1,
                n_ge2: w.damping_ratio_n_ge2,
            },
        })
    }
}
