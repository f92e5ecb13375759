//! Sound radiation of a vibrating body of revolution: the exterior Helmholtz problem for a
//! surface normal velocity of circumferential harmonic n, v_n(s, theta) = V(s) cos(n theta),
//! solved by an axisymmetric collocation boundary-element method (docs/radiation-bem.md).
//!
//! Generic acoustics, nothing about wheels: a [`Generator`] (the body's meridian polyline),
//! the air ([`Air`]), and per frequency a list of [`HarmonicLoad`]s (an order n and any
//! number of velocity distributions) give, per load, the surface pressures, the Hermitian
//! matrix of power cross terms W_ij and the radiation efficiencies ([`HarmonicRadiation`]).
//!
//! Method (Seybert, Soenarko, Rizzo & Shippy, JASA 80 (1986) 1241; Juhl, PhD thesis DTU
//! 1993): the Kirchhoff–Helmholtz integral equation with the free-space Green's function
//! integrated round the ring for all harmonics at once (`ring`), regularised by the
//! static constant-potential identity (`assembly`), discretised with continuous
//! quadratic elements whose length follows the wavelength (`mesh`), made unique at the
//! fictitious (interior Dirichlet) frequencies by CHIEF points (Schenck, JASA 44 (1968) 41)
//! chosen inside the section (`interior`) and solved by least squares (`solve`).
//!
//! Conventions: SI units; time dependence e^{+i omega t} (as in the rest of the crate), so
//! G = e^{−ikR}/(4 pi R) and dp/dn = −i omega rho0 v_n; v_n > 0 points out of the body into
//! the air; theta is measured from the plane where cos(n theta) = 1.

mod assembly;
mod farfield;
mod generator;
mod interior;
mod mesh;
mod quadrature;
mod ring;
mod solve;

use std::f64::consts::PI;
use std::sync::Arc;

use faer::{Mat, c64};
use rayon::prelude::*;

pub use generator::Generator;

/// Errors of the boundary-element solver.
#[derive(Debug, thiserror::Error)]
pub enum BemError {
    /// Too few generator points.
    #[error("generator: {count} points, at least {minimum} needed")]
    TooFewPoints {
        /// Points given.
        count: usize,
        /// Points needed.
        minimum: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("generator point {index}: coordinate not finite")]
    NotFinite {
        /// Point index.
        index: usize,
    },
    /// r < 0.
    #[error("generator point {index}: r = {r_m} m < 0 (the meridian lies in r >= 0)")]
    NegativeRadius {
        /// Point index.
        index: usize,
        /// Its radius, m.
        r_m: f64,
    },
    /// A closed generator touches the axis.
    #[error(
        "closed generator point {index}: r = {r_m} m is on the axis (a closed generator must \
         keep r > 0; use an open generator with both ends on the axis)"
    )]
    ClosedTouchesAxis {
        /// Point index.
        index: usize,
        /// Its radius, m.
        r_m: f64,
    },
    /// An open generator does not start or end on the axis.
    #[error("open generator: the {which} point has r = {r_m} m, expected 0 (on the axis)")]
    OpenEndOffAxis {
        /// "first" or "last".
        which: &'static str,
        /// Its radius, m.
        r_m: f64,
    },
    /// An interior point of an open generator lies on the axis.
    #[error("open generator point {index}: r = {r_m} m, only the end points may be on the axis")]
    InteriorPointOnAxis {
        /// Point index.
        index: usize,
        /// Its radius, m.
        r_m: f64,
    },
    /// Two consecutive points coincide.
    #[error("generator segment {index}: zero length (repeated point)")]
    RepeatedPoint {
        /// Segment index.
        index: usize,
    },
    /// The polyline crosses or touches itself.
    #[error("generator segments {first_segment} and {second_segment} intersect")]
    SelfIntersection {
        /// First segment index.
        first_segment: usize,
        /// Second segment index.
        second_segment: usize,
    },
    /// The section encloses no area.
    #[error("generator encloses no area")]
    ZeroArea,
    /// A frequency <= 0 or not finite.
    #[error("frequency {frequency_hz} Hz: expected a finite value > 0")]
    InvalidFrequency {
        /// The frequency given, Hz.
        frequency_hz: f64,
    },
    /// A parameter out of range.
    #[error("{name} = {value}: {expected}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is expected.
        expected: &'static str,
    },
    /// A velocity distribution of the wrong length or with non-finite values.
    #[error(
        "harmonic load {load}, velocity {velocity}: {found} values, expected one finite value \
         per generator point ({expected})"
    )]
    BadVelocity {
        /// Load index.
        load: usize,
        /// Velocity index within the load.
        velocity: usize,
        /// Values expected.
        expected: usize,
        /// Values found (or expected if the values are not finite).
        found: usize,
    },
    /// No CHIEF point could be placed inside the section.
    #[error("no CHIEF point fits inside the generator's section")]
    NoInteriorPoints,
    /// The system is (nearly) singular: a fictitious frequency that the CHIEF points do not
    /// suppress, or a degenerate mesh.
    #[error(
        "harmonic {order} at {frequency_hz} Hz: system nearly singular (smallest singular value \
         {sigma_min:.2e} < {threshold:.2e}); the CHIEF points fail to remove an interior \
         resonance: give more CHIEF points or shift the frequency slightly"
    )]
    Singular {
        /// Harmonic order.
        order: usize,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Estimated smallest singular value.
        sigma_min: f64,
        /// The threshold it fell below.
        threshold: f64,
    },
    /// The solution holds NaN or infinite values.
    #[error("harmonic {order} at {frequency_hz} Hz: non-finite solution")]
    NonFinite {
        /// Harmonic order.
        order: usize,
        /// Frequency, Hz.
        frequency_hz: f64,
    },
}

/// The fluid: density rho0 in kg/m³ and speed of sound c0 in m/s.
#[derive(Debug, Clone, Copy)]
pub struct Air {
    /// rho0, kg/m³.
    pub density_kg_m3: f64,
    /// c0, m/s.
    pub speed_of_sound_m_s: f64,
}

/// Discretisation and CHIEF settings.
#[derive(Debug, Clone, Copy)]
pub struct BemOptions {
    /// Target quadratic elements per acoustic wavelength (element length lambda / this);
    /// at least 2.
    pub elements_per_wavelength: f64,
    /// Longest element allowed whatever the frequency, m (the floor on the geometry's
    /// resolution at low frequency; also what resolves a velocity distribution that varies
    /// faster than the acoustic wavelength). None: the generator's length / 40.
    pub max_element_length_m: Option<f64>,
    /// A generator vertex where the direction turns by more than this (degrees) is a corner:
    /// elements end there and the normal may jump.
    pub corner_angle_deg: f64,
    /// Most CHIEF points used at any frequency (a frequency with N nodes uses
    /// clamp(N / 8, 12, this)); 0 switches CHIEF off (then only the singular-value check
    /// guards against the fictitious frequencies).
    pub max_chief_points: usize,
    /// The solve fails with [`BemError::Singular`] when the system's estimated smallest
    /// singular value falls below this (the diagonal of the system is ~1/2).
    pub min_singular_value: f64,
}

impl Default for BemOptions {
    fn default() -> Self {
        Self {
            elements_per_wavelength: 3.0,
            max_element_length_m: None,
            corner_angle_deg: 10.0,
            max_chief_points: 48,
            min_singular_value: 1e-3,
        }
    }
}

/// A surface normal velocity amplitude distribution V(s) over the generator (m/s), for
/// v_n = V(s) cos(n theta), interpolated linearly along each generator segment.
#[derive(Debug, Clone)]
pub enum NormalVelocity {
    /// The outward normal velocity at each generator point.
    Normal(Vec<c64>),
    /// The radial and axial velocity components at each generator point (the amplitudes of
    /// v_r cos(n theta), v_z cos(n theta); the circumferential component is tangent to the
    /// surface and does not radiate). The normal velocity is taken with each element's own
    /// normal, so it jumps at a corner as the normal does: the form for a structural mode
    /// shape.
    Vector {
        /// v_r at each point, m/s.
        radial: Vec<c64>,
        /// v_z at each point, m/s.
        axial: Vec<c64>,
    },
}

/// The velocity distributions of one circumferential order n, solved with one
/// factorisation.
#[derive(Debug, Clone)]
pub struct HarmonicLoad {
    /// Circumferential order n >= 0.
    pub order: usize,
    /// The distributions V_1..V_m.
    pub velocities: Vec<NormalVelocity>,
}

/// The radiation of one [`HarmonicLoad`] at one frequency.
#[derive(Debug, Clone)]
pub struct HarmonicRadiation {
    /// Circumferential order n.
    pub order: usize,
    /// Surface pressure amplitude P(s) (p = P(s) cos(n theta)) at each mesh node (rows, see
    /// [`Radiation::nodes_rz_m`]) for each velocity distribution (columns), Pa.
    pub pressure_pa: Mat<c64>,
    /// Power cross terms, W (Hermitian, positive semi-definite by construction): the sound
    /// power of the combination sum_j a_j V_j is sum_ij conj(a_i) W_ij a_j. Computed from
    /// the far field, W_ij = c_n / (2 rho0 c0) ∫ conj(F_i) F_j d(cos phi) (c_n = 2 pi for
    /// n = 0, pi for n >= 1; see docs/radiation-bem.md), equal by energy conservation to the
    /// surface form [`Self::surface_power_w`] and accurate also where that one is not (strongly
    /// evanescent harmonics).
    pub power_w: Mat<c64>,
    /// The surface form of the power cross terms, W_ij = (c_n / 4) (M_ij + conj(M_ji)) with
    /// M_ij = ∫ P_j conj(V_i) r ds, so W_ii = (1/2) Re ∫_S p_i conj(v_i) dS. Hermitian, but
    /// its smallest eigenvalues carry the discretisation error of the reactive pressure.
    pub surface_power_w: Mat<c64>,
    /// Raw cross integrals (c_n / 2) M_ij (the surface W is their Hermitian part), for
    /// reciprocity checks: for real V_i, V_j reciprocity makes them symmetric.
    pub cross_impedance_w: Mat<c64>,
    /// Time- and surface-averaged mean square normal velocity of each distribution,
    /// <|v_n|^2> = (1/S) ∫_S (1/2)|V(s)|^2 cos^2(n theta) dS = c_n / (2 S) ∫ |V|^2 r ds, m²/s².
    pub mean_square_velocity_m2_s2: Vec<f64>,
    /// rho0 c0 S, the denominator of the radiation efficiency (S the whole surface), kg/s.
    pub rho_c_area_kg_s: f64,
    /// Estimated smallest singular value of the least-squares system (dimensionless; 0.3–0.4
    /// on a sphere, 0.015–0.06 on a thin wheel-like body, falling towards 0 at an unsuppressed
    /// fictitious frequency: 1.8e-5 on the sphere at ka = pi without CHIEF).
    pub min_singular_value: f64,
}

impl HarmonicRadiation {
    /// Radiation efficiency of distribution i: sigma = W_ii / (rho0 c0 S <|v_n|^2>).
    pub fn radiation_efficiency(&self, i: usize) -> f64 {
        self.power_w[(i, i)].re / (self.rho_c_area_kg_s * self.mean_square_velocity_m2_s2[i])
    }

    /// Sound power of the combination sum_j a_j V_j, W: a^H W a.
    pub fn power_of(&self, a: &[c64]) -> f64 {
        let mut s = c64::new(0.0, 0.0);
        for (i, ai) in a.iter().enumerate() {
            for (j, aj) in a.iter().enumerate() {
                s += ai.conj() * self.power_w[(i, j)] * aj;
            }
        }
        s.re
    }
}

/// The results of one frequency.
#[derive(Debug, Clone)]
pub struct Radiation {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// The mesh nodes' (r, z), m, at which the pressures are given.
    pub nodes_rz_m: Vec<[f64; 2]>,
    /// Quadratic elements used.
    pub element_count: usize,
    /// CHIEF points used.
    pub chief_point_count: usize,
    /// One entry per [`HarmonicLoad`], in order.
    pub harmonics: Vec<HarmonicRadiation>,
}

/// What one frequency's loads share: the mesh, the assembled rows (surface nodes, then
/// CHIEF points), the far-field operator and the right-hand side's factor i omega rho0.
struct FrequencySystem<'a> {
    frequency_hz: f64,
    mesh: &'a mesh::Mesh,
    surface_rows: &'a [assembly::Row],
    chief_rows: &'a [assembly::Row],
    far: farfield::FarField,
    rhs_scale: c64,
}

/// The solver of one body in one fluid: meshes, assembles and solves per frequency.
#[derive(Debug, Clone)]
pub struct RadiationSolver {
    generator: Generator,
    air: Air,
    options: BemOptions,
    max_element_length_m: f64,
    chief: Vec<[f64; 2]>,
    /// The ring kernels' theta rules, built once for all frequencies (a rule depends on a
    /// few integers and the harmonic range, not on the frequency or the thread).
    rules: Arc<ring::RuleStore>,
}

impl RadiationSolver {
    /// A solver for `generator` in `air`. Fails on bad parameters or when no CHIEF point fits
    /// in the section.
    pub fn new(generator: Generator, air: Air, options: BemOptions) -> Result<Self, BemError> {
        let check = |name, value: f64, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(BemError::InvalidParameter {
                    name,
                    value,
                    expected,
                })
            }
        };
        check(
            "density_kg_m3",
            air.density_kg_m3,
            air.density_kg_m3 > 0.0,
            "> 0",
        )?;
        check(
            "speed_of_sound_m_s",
            air.speed_of_sound_m_s,
            air.speed_of_sound_m_s > 0.0,
            "> 0",
        )?;
        check(
            "elements_per_wavelength",
            options.elements_per_wavelength,
            options.elements_per_wavelength >= 2.0,
            ">= 2",
        )?;
        let h_max = options
            .max_element_length_m
            .unwrap_or(generator.length_m() / 40.0);
        check("max_element_length_m", h_max, h_max > 0.0, "> 0")?;
        check(
            "corner_angle_deg",
            options.corner_angle_deg,
            (0.0..180.0).contains(&options.corner_angle_deg),
            "in [0, 180)",
        )?;
        check(
            "min_singular_value",
            options.min_singular_value,
            options.min_singular_value >= 0.0,
            ">= 0",
        )?;
        let chief = interior::chief_points(&generator, options.max_chief_points);
        if chief.is_empty() && options.max_chief_points > 0 {
            return Err(BemError::NoInteriorPoints);
        }
        Ok(Self {
            generator,
            air,
            options,
            max_element_length_m: h_max,
            chief,
            rules: Arc::default(),
        })
    }

    /// The generator.
    pub fn generator(&self) -> &Generator {
        &self.generator
    }

    /// All CHIEF points (r, z) in m, in the order they are taken.
    pub fn chief_points(&self) -> &[[f64; 2]] {
        &self.chief
    }

    /// Element length at `frequency_hz`: min(c0 / (f · elements per wavelength), maximum).
    pub fn element_length_m(&self, frequency_hz: f64) -> f64 {
        (self.air.speed_of_sound_m_s / (frequency_hz * self.options.elements_per_wavelength))
            .min(self.max_element_length_m)
    }

    /// Solve every load at `frequency_hz`: one mesh and one assembly for all harmonics
    /// (`Self::assemble`), one QR factorisation per load (`Self::radiate`).
    pub fn solve(&self, frequency_hz: f64, loads: &[HarmonicLoad]) -> Result<Radiation, BemError> {
        if !(frequency_hz.is_finite() && frequency_hz > 0.0) {
            return Err(BemError::InvalidFrequency { frequency_hz });
        }
        self.check_loads(loads)?;
        let omega = 2.0 * PI * frequency_hz;
        let k = omega / self.air.speed_of_sound_m_s;
        let h = self.element_length_m(frequency_hz);
        let mesh = mesh::Mesh::new(
            &self.generator,
            h,
            self.options.corner_angle_deg.to_radians(),
        );
        let n_max = loads.iter().map(|l| l.order).max().unwrap_or(0);
        let (rows, chief_count) = self.assemble(&mesh, k, n_max);
        let (surface_rows, chief_rows) = rows.split_at(mesh.nodes.len());
        let system = FrequencySystem {
            frequency_hz,
            surface_rows,
            chief_rows,
            far: farfield::FarField::new(&mesh, k, n_max),
            rhs_scale: c64::new(0.0, omega * self.air.density_kg_m3),
            mesh: &mesh,
        };
        let harmonics: Vec<Result<HarmonicRadiation, BemError>> = loads
            .par_iter()
            .map(|load| self.radiate(&system, load))
            .collect();
        Ok(Radiation {
            frequency_hz,
            nodes_rz_m: mesh.nodes.clone(),
            element_count: mesh.elements.len(),
            chief_point_count: chief_count,
            harmonics: harmonics.into_iter().collect::<Result<_, _>>()?,
        })
    }

    /// Every velocity distribution of every load has one finite value per generator point
    /// (both components of a vector velocity); else [`BemError::BadVelocity`] names the load,
    /// the distribution and the length found.
    fn check_loads(&self, loads: &[HarmonicLoad]) -> Result<(), BemError> {
        let npts = self.generator.points().len();
        let finite = |x: &[c64]| x.iter().all(|z| z.re.is_finite() && z.im.is_finite());
        for (l, load) in loads.iter().enumerate() {
            for (v, vel) in load.velocities.iter().enumerate() {
                let components: Vec<&[c64]> = match vel {
                    NormalVelocity::Normal(x) => vec![x],
                    NormalVelocity::Vector { radial, axial } => vec![radial, axial],
                };
                if let Some(x) = components
                    .into_iter()
                    .find(|x| x.len() != npts || !finite(x))
                {
                    return Err(BemError::BadVelocity {
                        load: l,
                        velocity: v,
                        expected: npts,
                        found: x.len(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The rows of the collocation system (the Helmholtz integral equation, with CHIEF
    /// points against non-uniqueness) at wavenumber `k` for the harmonics 0..=`n_max`: one per
    /// surface node, then one per CHIEF point used (nodes / 8,
    /// between min(12, max) and the maximum), each computed independently (bit-identical
    /// whatever the thread count). Returns the rows and the number of CHIEF points.
    fn assemble(&self, mesh: &mesh::Mesh, k: f64, n_max: usize) -> (Vec<assembly::Row>, usize) {
        let nn = mesh.nodes.len();
        let max_chief = self.options.max_chief_points;
        let n_chief = (nn / 8).clamp(12.min(max_chief), max_chief);
        let chief = &self.chief[..n_chief.min(self.chief.len())];
        let rows = (0..nn + chief.len())
            .into_par_iter()
            .map_init(
                || ring::RingAcc::with_store(n_max, self.rules.clone()),
                |acc, i| {
                    if i < nn {
                        assembly::assemble_row(mesh, mesh.nodes[i], Some(i), k, acc)
                    } else {
                        assembly::assemble_row(mesh, chief[i - nn], None, k, acc)
                    }
                },
            )
            .collect();
        (rows, chief.len())
    }

    /// One load at one frequency: the surface pressure of its harmonic (least squares over
    /// the surface and CHIEF rows), refused when the smallest singular value is below
    /// `min_singular_value` or the pressure is not finite; then the surface power, the
    /// far-field power, the cross impedance and the mean square velocities, each with the
    /// circumferential factor c_n = 2 pi (n = 0) or pi (docs/radiation-bem.md).
    fn radiate(
        &self,
        system: &FrequencySystem,
        load: &HarmonicLoad,
    ) -> Result<HarmonicRadiation, BemError> {
        let mesh = system.mesh;
        let frequency_hz = system.frequency_hz;
        let area = self.generator.surface_area_m2();
        let rho_c = self.air.density_kg_m3 * self.air.speed_of_sound_m_s;
        let velocities = self.sample_velocities(mesh, &load.velocities);
        let solved = solve::solve_harmonic(
            mesh,
            system.surface_rows,
            system.chief_rows,
            load.order,
            &velocities,
            system.rhs_scale,
        );
        if solved.sigma_min < self.options.min_singular_value {
            return Err(BemError::Singular {
                order: load.order,
                frequency_hz,
                sigma_min: solved.sigma_min,
                threshold: self.options.min_singular_value,
            });
        }
        if solved
            .pressure
            .col_iter()
            .any(|c| c.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())))
        {
            return Err(BemError::NonFinite {
                order: load.order,
                frequency_hz,
            });
        }
        let cn = if load.order == 0 { 2.0 * PI } else { PI };
        let m = solve::pressure_velocity_products(mesh, &solved.pressure, &velocities);
        let nvel = velocities.ncols();
        let surface_power = Mat::<c64>::from_fn(nvel, nvel, |i, j| {
            (m[(i, j)] + m[(j, i)].conj()) * (0.25 * cn)
        });
        let amplitudes = system.far.amplitudes(
            mesh,
            load.order,
            &solved.pressure,
            &velocities,
            -system.rhs_scale,
        );
        let power = system.far.power(&amplitudes, cn, rho_c);
        let cross = Mat::<c64>::from_fn(nvel, nvel, |i, j| m[(i, j)] * (0.5 * cn));
        let msv = (0..nvel)
            .map(|i| 0.5 * cn * m_velocity_square(mesh, &velocities, i) / area)
            .collect();
        Ok(HarmonicRadiation {
            order: load.order,
            pressure_pa: solved.pressure,
            power_w: power,
            surface_power_w: surface_power,
            cross_impedance_w: cross,
            mean_square_velocity_m2_s2: msv,
            rho_c_area_kg_s: rho_c * area,
            min_singular_value: solved.sigma_min,
        })
    }

    /// The velocity samples of the mesh (rows: element e, local node a at 3e + a) for each
    /// distribution (columns).
    fn sample_velocities(&self, mesh: &mesh::Mesh, velocities: &[NormalVelocity]) -> Mat<c64> {
        let npts = self.generator.points().len();
        Mat::<c64>::from_fn(mesh.velocity_count(), velocities.len(), |q, c| {
            let sample = mesh.elements[q / 3].samples[q % 3];
            let (i0, i1) = (sample.segment, (sample.segment + 1) % npts);
            let t = sample.t;
            let lerp = |x: &[c64]| x[i0] * (1.0 - t) + x[i1] * t;
            match &velocities[c] {
                NormalVelocity::Normal(v) => lerp(v),
                NormalVelocity::Vector { radial, axial } => {
                    lerp(radial) * sample.normal[0] + lerp(axial) * sample.normal[1]
                }
            }
        })
    }
}

/// ∫ |V_i|^2 r ds over the mesh (8-point Gauss per element, quadratic interpolation).
fn m_velocity_square(mesh: &mesh::Mesh, velocities: &Mat<c64>, i: usize) -> f64 {
    let g8 = &quadrature::rules().g8;
    let mut s = 0.0;
    for (e, el) in mesh.elements.iter().enumerate() {
        for &(xi, w) in g8 {
            let pt = el.point(xi, mesh.orientation);
            let nsh = mesh::shape(xi);
            let v: c64 = (0..3).map(|a| velocities[(3 * e + a, i)] * nsh[a]).sum();
            s += w * pt.jacobian * pt.position[0] * v.norm_sqr();
        }
    }
    s
}
