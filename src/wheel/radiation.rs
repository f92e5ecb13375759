//! Sound radiation of the wheel's modes (docs/wheel-noise.md, section 1): for each
//! circumferential order n, the Hermitian matrix of radiated power cross terms among that
//! order's modes, at a list of frequencies, from the axisymmetric boundary-element solver
//! ([`crate::bem`]) with the modes' boundary velocities.
//!
//! A mode j of order n with modal velocity q' (sqrt(kg) m/s) moves the surface with the
//! velocity q' (U_r, U_z)(s) cos(n theta) (mass-normalised shape in 1/sqrt(kg), the
//! circumferential component tangent to the surface): the BEM's `NormalVelocity::Vector` of
//! (U_r, U_z) at the cross-section's boundary nodes. For complex modal velocity amplitudes
//! a_j of the modes of one order (time dependence e^{+i omega t}) the radiated power is
//!
//! ```text
//! W = sum_ij conj(a_i) W_ij(f) a_j,   W_ij = c_n / (2 rho0 c0) ∫ conj(F_i) F_j d(cos phi),
//! ```
//!
//! (F_j the far-field amplitude of mode j's unit velocity; docs/radiation-bem.md). The sin(n
//! theta) twin of a mode radiates with the same matrix, and cos and sin members do not
//! interfere (their far fields are orthogonal over theta), nor do modes of different orders.
//!
//! The axle is left out: the generator is the wheel's section alone, bore included (its
//! surface has zero velocity on the clamped bore). docs/wheel-noise.md gives the reasons.
//!
//! Cache: the matrices are stored beside the wheel's modal basis, in
//! `wheel-radiation-<key>.bin`, key = SHA-256 of a format version, the basis's
//! [`super::cache::cache_key`], the frequencies, the air and the BEM options (exact f64 bits),
//! closed by the checksum of `crate::cache_bytes`; an unusable file is recomputed, never
//! trusted.

use super::WheelError;
use super::modal::WheelModalBasis;
use crate::bem::{Air, BemOptions, Generator, HarmonicLoad, NormalVelocity, RadiationSolver};
use crate::cache_bytes::{Reader, Writer, decode_stream};
use crate::disk_cache::{CacheKind, CacheStatus, load_or_compute};
use faer::c64;
use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::path::Path;

/// Version of the cache layout and of the computation, bumped on any change in
/// [`CacheKind::format_version`] (3: the XXH3-128 checksum of `crate::cache_bytes` and the
/// ring kernels' four-lane sums).
pub const RADIATION_FORMAT_VERSION: u32 = CacheKind::WheelRadiation.format_version();

/// The power matrices of the modes of one circumferential order.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderRadiation {
    /// Circumferential order n.
    pub order: usize,
    /// Indices of its modes in [`WheelModalBasis::modes`], ascending.
    pub modes: Vec<usize>,
    /// Per frequency, W_ij (row-major, m x m for m modes) in W per (sqrt(kg) m/s)^2:
    /// the power of the cos members' modal velocity amplitudes a is a^H W a.
    pub power_w: Vec<Vec<c64>>,
    /// Per frequency, each mode's time- and surface-averaged mean square normal velocity
    /// <|v_n|^2> = (c_n / 2S) ∫ |V|^2 r ds for unit modal velocity, (m/s)^2 per
    /// (sqrt(kg) m/s)^2 (the denominator of its radiation efficiency, as the BEM samples it).
    pub mean_square_velocity: Vec<Vec<f64>>,
}

impl OrderRadiation {
    /// W_ij at frequency index `f` (i, j positions in [`Self::modes`]).
    pub fn power(&self, f: usize, i: usize, j: usize) -> c64 {
        let m = self.modes.len();
        self.power_w[f][i * m + j]
    }
}

/// The radiation of every mode of a wheel at a list of frequencies.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelRadiation {
    /// The frequencies, Hz, ascending.
    pub frequencies_hz: Vec<f64>,
    /// One entry per order that has modes, ascending n.
    pub orders: Vec<OrderRadiation>,
    /// rho0 c0 S, S the wheel's whole surface (the generator's surface of revolution), kg/s.
    pub rho_c_area_kg_s: f64,
    /// For each mode of the basis, (index into `orders`, position in its `modes`).
    slot: Vec<(usize, usize)>,
}

/// The BEM generator of a wheel: its boundary nodes (r, z), counter-clockwise.
pub fn wheel_generator(basis: &WheelModalBasis) -> Result<Generator, WheelError> {
    let pts = basis
        .boundary()
        .nodes
        .iter()
        .map(|b| [b.r_m, b.z_m])
        .collect();
    Generator::closed(pts).map_err(|e| WheelError::Radiation(format!("wheel generator: {e}")))
}

impl WheelRadiation {
    /// Solve the BEM at every frequency for every order's modes. Cost: one BEM mesh and
    /// assembly per frequency for all orders, one QR per order (docs/radiation-bem.md).
    pub fn compute(
        basis: &WheelModalBasis,
        air: Air,
        options: BemOptions,
        frequencies_hz: &[f64],
    ) -> Result<Self, WheelError> {
        if frequencies_hz.is_empty() || frequencies_hz.windows(2).any(|w| w[1] <= w[0]) {
            return Err(WheelError::Radiation(
                "frequencies must be a non-empty ascending list".into(),
            ));
        }
        let generator = wheel_generator(basis)?;
        let rho_c_area_kg_s =
            air.density_kg_m3 * air.speed_of_sound_m_s * generator.surface_area_m2();
        let solver = RadiationSolver::new(generator, air, options)
            .map_err(|e| WheelError::Radiation(format!("BEM solver: {e}")))?;
        let (orders_modes, slot) = group_by_order(basis);
        let velocities: Vec<Vec<NormalVelocity>> = orders_modes
            .iter()
            .map(|(_, modes)| {
                modes
                    .iter()
                    .map(|&j| {
                        let s = basis.boundary_shape(j);
                        NormalVelocity::Vector {
                            radial: s.iter().map(|u| c64::new(u[0], 0.0)).collect(),
                            axial: s.iter().map(|u| c64::new(u[2], 0.0)).collect(),
                        }
                    })
                    .collect()
            })
            .collect();
        let loads: Vec<HarmonicLoad> = orders_modes
            .iter()
            .zip(velocities)
            .map(|((n, _), v)| HarmonicLoad {
                order: *n,
                velocities: v,
            })
            .collect();
        let mut orders: Vec<OrderRadiation> = orders_modes
            .into_iter()
            .map(|(order, modes)| OrderRadiation {
                order,
                modes,
                power_w: Vec::with_capacity(frequencies_hz.len()),
                mean_square_velocity: Vec::with_capacity(frequencies_hz.len()),
            })
            .collect();
        // The frequencies in parallel (each solve is itself parallel over rows and orders):
        // no serial stretch between frequencies, and each solve's arithmetic does not depend
        // on the thread it runs on. Per frequency, per order: W_ij row-major and <|v_n|^2>.
        type OrderPowers = (Vec<c64>, Vec<f64>);
        let solved: Vec<Vec<OrderPowers>> = frequencies_hz
            .par_iter()
            .map(|&f| {
                let r = solver
                    .solve(f, &loads)
                    .map_err(|e| WheelError::Radiation(format!("BEM at {f} Hz: {e}")))?;
                Ok(r.harmonics
                    .into_iter()
                    .map(|h| {
                        let m = h.power_w.nrows();
                        let w = (0..m)
                            .flat_map(|i| (0..m).map(move |j| (i, j)))
                            .map(|(i, j)| h.power_w[(i, j)])
                            .collect();
                        (w, h.mean_square_velocity_m2_s2)
                    })
                    .collect())
            })
            .collect::<Result<_, WheelError>>()?;
        for per_order in solved {
            for (o, (w, msv)) in orders.iter_mut().zip(per_order) {
                o.power_w.push(w);
                o.mean_square_velocity.push(msv);
            }
        }
        Ok(Self {
            frequencies_hz: frequencies_hz.to_vec(),
            orders,
            rho_c_area_kg_s,
            slot,
        })
    }

    /// (index into [`Self::orders`], position in its modes) of basis mode `j`.
    pub fn slot(&self, j: usize) -> (usize, usize) {
        self.slot[j]
    }

    /// Number of modes covered (all of the basis's).
    pub fn mode_count(&self) -> usize {
        self.slot.len()
    }

    /// Radiated power W_jj of basis mode `j` (cos member) at frequency index `f` for a unit
    /// modal velocity amplitude, W per (sqrt(kg) m/s)^2.
    pub fn mode_power_w(&self, j: usize, f: usize) -> f64 {
        let (o, p) = self.slot[j];
        self.orders[o].power(f, p, p).re
    }

    /// Radiation efficiency of basis mode `j` at frequency index `f`:
    /// sigma = W_jj / (rho0 c0 S <|v_n|^2>).
    pub fn efficiency(&self, j: usize, f: usize) -> f64 {
        let (o, p) = self.slot[j];
        self.mode_power_w(j, f) / (self.rho_c_area_kg_s * self.orders[o].mean_square_velocity[f][p])
    }
}

/// Per order n (ascending), the indices of its modes (ascending).
type OrderGroups = Vec<(usize, Vec<usize>)>;

/// The basis's modes grouped by order, and each mode's (order index, position).
fn group_by_order(basis: &WheelModalBasis) -> (OrderGroups, Vec<(usize, usize)>) {
    let modes = basis.modes();
    let mut orders: Vec<usize> = modes.iter().map(|m| m.nodal_diameters).collect();
    orders.sort_unstable();
    orders.dedup();
    let mut groups: Vec<(usize, Vec<usize>)> = orders.iter().map(|&n| (n, vec![])).collect();
    let mut slot = vec![(0, 0); modes.len()];
    for (j, m) in modes.iter().enumerate() {
        let o = orders.partition_point(|&n| n < m.nodal_diameters);
        slot[j] = (o, groups[o].1.len());
        groups[o].1.push(j);
    }
    (groups, slot)
}

/// The cache key (hex SHA-256) of the radiation of `basis` at `frequencies_hz`.
pub fn radiation_cache_key(
    basis: &WheelModalBasis,
    air: &Air,
    options: &BemOptions,
    frequencies_hz: &[f64],
) -> String {
    let mut h = Sha256::new();
    h.update(format!("railimpact-wheel-radiation-v{RADIATION_FORMAT_VERSION}\n").as_bytes());
    h.update(super::cache::cache_key(basis.spec()).as_bytes());
    h.update(b"|");
    for f in frequencies_hz {
        h.update(f.to_bits().to_le_bytes());
    }
    h.update(b"|");
    for x in [
        air.density_kg_m3,
        air.speed_of_sound_m_s,
        options.elements_per_wavelength,
        options.max_element_length_m.unwrap_or(-1.0),
        options.corner_angle_deg,
        options.min_singular_value,
    ] {
        h.update(x.to_bits().to_le_bytes());
    }
    h.update((options.max_chief_points as u64).to_le_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn encode(r: &WheelRadiation, key: &str) -> Vec<u8> {
    let mut b = Writer::new(&CacheKind::WheelRadiation.header(key), 0);
    b.usize(r.frequencies_hz.len());
    for &f in &r.frequencies_hz {
        b.f64(f);
    }
    b.f64(r.rho_c_area_kg_s);
    b.usize(r.orders.len());
    for o in &r.orders {
        b.usize(o.order);
        b.usize(o.modes.len());
        for &j in &o.modes {
            b.usize(j);
        }
        for (w, ms) in o.power_w.iter().zip(&o.mean_square_velocity) {
            for z in w {
                b.f64(z.re);
                b.f64(z.im);
            }
            for &v in ms {
                b.f64(v);
            }
        }
    }
    b.finish()
}

fn decode_body(r: &mut Reader, basis: &WheelModalBasis) -> Result<WheelRadiation, String> {
    let nf = r.usize()?;
    if nf > r.len() / 8 {
        return Err("inconsistent size".into());
    }
    let frequencies_hz = (0..nf).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?;
    let rho_c_area_kg_s = r.f64()?;
    let (groups, slot) = group_by_order(basis);
    if r.usize()? != groups.len() {
        return Err("orders do not match the modal basis".into());
    }
    let mut orders = Vec::with_capacity(groups.len());
    for (n, modes) in groups {
        if r.usize()? != n || r.usize()? != modes.len() {
            return Err("orders do not match the modal basis".into());
        }
        for &j in &modes {
            if r.usize()? != j {
                return Err("modes do not match the modal basis".into());
            }
        }
        let m = modes.len();
        let mut power_w = Vec::with_capacity(nf);
        let mut msv = Vec::with_capacity(nf);
        for _ in 0..nf {
            let w = (0..m * m)
                .map(|_| Ok(c64::new(r.f64()?, r.f64()?)))
                .collect::<Result<Vec<_>, String>>()?;
            let ms = (0..m).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?;
            power_w.push(w);
            msv.push(ms);
        }
        orders.push(OrderRadiation {
            order: n,
            modes,
            power_w,
            mean_square_velocity: msv,
        });
    }
    if r.position() != r.len() {
        return Err("inconsistent size".into());
    }
    Ok(WheelRadiation {
        frequencies_hz,
        orders,
        rho_c_area_kg_s,
        slot,
    })
}

impl WheelRadiation {
    /// The radiation from the cache directory `dir` when one is given and holds a valid file
    /// for this basis, air, options and frequencies; otherwise computed (and stored there when
    /// given; the caller chooses the directory as for the modal bases).
    pub fn load_or_compute(
        basis: &WheelModalBasis,
        air: Air,
        options: BemOptions,
        frequencies_hz: &[f64],
        dir: Option<&Path>,
    ) -> Result<(Self, CacheStatus), WheelError> {
        let key = radiation_cache_key(basis, &air, &options, frequencies_hz);
        load_or_compute(
            dir.map(|d| CacheKind::WheelRadiation.file(d, &key)),
            |src, len| {
                let header = CacheKind::WheelRadiation.header(&key);
                decode_stream(src, len, &header, |r| decode_body(r, basis))
            },
            || Self::compute(basis, air, options, frequencies_hz),
            |r| encode(r, &key),
        )
    }
}
