//! The vibration field of the track under the moving wheel, in the frequency domain
//! (docs/noise.md, section 1).
//!
//! A time-invariant linear track loaded by g(t) = F(t) - mean(F) at the wheel position x_w(t)
//! responds at x with
//!
//! ```text
//! V(x, omega) = integral H(x, x_w(tau), omega) g(tau) e^{-i omega tau} dtau
//! ```
//!
//! (H the velocity transfer of a fixed unit force). The transfer is interpolated in the source
//! position between load nodes x_p = x0 + p h (h = bay / [`LOAD_NODES_PER_BAY`], x0 the impact
//! position) by local cubic Lagrange polynomials phi_p, a partition of unity:
//! H(x, x_w) ~ sum_p phi_p(x_w) H(x, x_p), relative error <= (9/384) (k_b h)^4 for a wave of
//! wavenumber k_b. Then
//!
//! ```text
//! V(x, omega) = sum_p H(x, x_p, omega) G_p(omega),   G_p = FFT of phi_p(x_w(t)) g(t),
//! ```
//!
//! and a band mean square is sum over bins k of G_k^H Q(f_k) G_k with Q_pq = conj(H_p) H_q
//! (or its radiation-weighted sum over the rail). Q varies smoothly with frequency (the
//! propagation phase from the load region to x cancels in conj(H_p) H_q; only the phase
//! across the load nodes remains), so it is interpolated linearly between the FE solve
//! frequencies like |H|^2 of a fixed load: with W_bj = sum_k alpha_bjk G_k G_k^H (the force's
//! cross-spectral weights) the band value is sum_j tr(W_bj Q_j).
//!
//! Outside the load region the FE field has two degrees of freedom per side: left of a node
//! n_L that carries no pad, every DOF solves homogeneous equations driven by the deflection
//! and rotation at n_L. [`condensed_responses`] condenses both sides onto their boundary
//! nodes (static condensation, exact) and solves the small zone system for the P load nodes;
//! the field beside the path is kept as two basis values per point.
//!
//! Cost per solve frequency: one banded LU of the whole track with five substitutions, one of
//! the zone (472 DOFs on the default) with P substitutions, nine DFTs of the rail samples and P short FFT
//! convolutions (the wavenumber form of the zone fields as a Toeplitz form); per model P real
//! FFTs of the window and the cross-spectral weights.

use super::NoiseError;
use super::radiation::cylinder_sigma_2d;
use super::radiators::{FIELD_STRIDE, Radiators, SAMPLE_SPACING_M};
use crate::error::InvalidValue;
use crate::track::TrackModel;
use crate::track::assembly::RailPoint;
use crate::track::banded_lu::BandProfile;
use crate::track::receptance::solve_in_place;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::lu::{LuSymbolicParams, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Mat, c64};
use rayon::prelude::*;
use rustfft::Fft;
use std::sync::Arc;

/// Load nodes per sleeper bay (h = 0.0825 m on the default track). Halving h changes the
/// default run's band powers by less than 0.1 dB from 100 Hz to 5 kHz (tests/noise_field.rs).
pub const LOAD_NODES_PER_BAY: usize = 8;

/// Source positions of the moving load: x_p = x_first + p h, p = 0..n-1.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadNodes {
    /// Node positions in m.
    pub x_m: Vec<f64>,
    /// Spacing h in m.
    pub spacing_m: f64,
    /// Index of the node at the anchor (the impact position).
    pub anchor_index: usize,
}

impl LoadNodes {
    /// Nodes at `anchor_m + m h` covering the wheel's path `[start_m, end_m]` with one node to
    /// spare at each end (the cubic stencil needs two nodes either side of every position).
    pub fn new(
        anchor_m: f64,
        spacing_m: f64,
        start_m: f64,
        end_m: f64,
    ) -> Result<Self, NoiseError> {
        let valid = spacing_m.is_finite()
            && spacing_m > 0.0
            && start_m.is_finite()
            && end_m.is_finite()
            && start_m <= end_m
            && anchor_m.is_finite()
            && (end_m - start_m) / spacing_m <= 1000.0;
        if !valid {
            return Err(NoiseError::Invalid(InvalidValue::new(
                "load nodes",
                format!("spacing {spacing_m} m over [{start_m}, {end_m}] m"),
                "a spacing > 0, a finite path and at most 1000 nodes along it",
            )));
        }
        let m_lo = (((start_m - anchor_m) / spacing_m).floor() as i64 - 1).min(-1);
        let m_hi = (((end_m - anchor_m) / spacing_m).ceil() as i64 + 1).max(1);
        let x_m = (m_lo..=m_hi)
            .map(|m| anchor_m + m as f64 * spacing_m)
            .collect();
        Ok(Self {
            x_m,
            spacing_m,
            anchor_index: (-m_lo) as usize,
        })
    }

    /// First node and the four cubic Lagrange weights phi of `x_m` on nodes i-1 .. i+2,
    /// x_i <= x < x_{i+1}; `None` outside [x_1, x_{n-2}].
    pub fn weights(&self, x_m: f64) -> Option<(usize, [f64; 4])> {
        let n = self.x_m.len();
        let h = self.spacing_m;
        let tol = 1e-9 * h;
        if !(x_m >= self.x_m[1] - tol && x_m <= self.x_m[n - 2] + tol) {
            return None;
        }
        let i = (((x_m - self.x_m[0]) / h).floor() as usize).clamp(1, n - 3);
        let xi = (x_m - self.x_m[i]) / h;
        let w = [
            -xi * (xi - 1.0) * (xi - 2.0) / 6.0,
            (xi + 1.0) * (xi - 1.0) * (xi - 2.0) / 2.0,
            -(xi + 1.0) * xi * (xi - 2.0) / 2.0,
            (xi + 1.0) * xi * (xi - 1.0) / 6.0,
        ];
        Some((i - 1, w))
    }
}

/// Where each observation point lies: left of the load region (two basis values), inside it
/// (one value per load node) or right of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// x <= x(n_L).
    Left,
    /// Between n_L and n_R.
    Zone,
    /// x >= x(n_R).
    Right,
}

/// Observation values at one solve frequency: per point either the two basis values of its
/// side or one value per load node (velocity per unit force, m/s/N).
#[derive(Debug, Clone)]
pub struct Observations {
    /// Left points: the two left basis fields.
    pub left: Vec<[c64; 2]>,
    /// Points in the load region, `zone_points x P`.
    pub zone: Mat<c64>,
    /// Right points: the two right basis fields.
    pub right: Vec<[c64; 2]>,
}

/// What one FE solve leaves for the moving load.
#[derive(Debug, Clone)]
pub struct MovingSolve {
    /// Rail power quadratic form (wavenumber form), W/N^2, P x P Hermitian.
    pub rail_wavenumber: Mat<c64>,
    /// Rail power quadratic form ("2d" form).
    pub rail_2d: Mat<c64>,
    /// Sleeper power quadratic form.
    pub sleeper: Mat<c64>,
    /// Left field of load node p = c_left(0, p) basis(0) + c_left(1, p) basis(1), 2 x P.
    pub c_left: Mat<c64>,
    /// The same on the right.
    pub c_right: Mat<c64>,
    /// Rail velocity at the stored field positions.
    pub rail: Observations,
    /// Sleeper velocities.
    pub sleepers: Observations,
    /// Rail displacement at load node q per unit force at load node p, m/N, `(q, p)`: the
    /// rail receptance seen by the moving contact ([`super::equivalent_roughness`]).
    pub receptance: Mat<c64>,
}

/// The geometry of the moving-load reduction on one track (frequency independent).
///
/// The DOFs are numbered along the rail (each node's deflection and rotation, then the
/// sleepers anchored at it), so with boundary nodes n_L, n_R that carry no pad the DOFs split
/// into contiguous ranges: left `..i0`, zone `i0..=i1` (from n_L's deflection to n_R's
/// rotation), right `i1+1..`.
#[derive(Debug, Clone)]
pub struct MovingGeometry {
    /// The load nodes.
    pub nodes: LoadNodes,
    /// Rail samples for the radiation sums ([`SAMPLE_SPACING_M`] apart).
    pub(super) points: Vec<RailPoint>,
    /// Sample index ranges: left `..zone.0`, zone `zone.0..zone.1`, right `zone.1..`.
    pub(super) zone: (usize, usize),
    /// First and last zone DOF (n_L's deflection, n_R's rotation).
    pub(super) i0: usize,
    pub(super) i1: usize,
    /// Region of every stored field position (every [`FIELD_STRIDE`]-th sample).
    pub rail_region: Vec<Region>,
    /// Region of every sleeper.
    pub sleeper_region: Vec<Region>,
    /// The sleepers' DOFs.
    pub(super) sleeper_dofs: Vec<usize>,
    /// The load nodes' unit forces on the zone DOFs (local index, weight) per node.
    pub(super) zone_forces: Vec<Vec<(usize, f64)>>,
}

impl MovingGeometry {
    /// Boundary nodes and regions of `track` for loads at `nodes`; `sample_x` are the rail
    /// samples of the field (ascending).
    pub fn new(track: &TrackModel, nodes: LoadNodes, sample_x: &[f64]) -> Result<Self, NoiseError> {
        let mesh = track.mesh();
        let nx = mesh.node_x_m.len();
        let (e_first, _) = mesh.locate(nodes.x_m[0]);
        let (e_last, _) = mesh.locate(nodes.x_m[nodes.x_m.len() - 1]);
        // A node no pad touches (neither inside nor at the edge of a pad, no sleeper anchor).
        let free = |n: usize| {
            mesh.anchor_node.iter().all(|&a| a != n)
                && mesh
                    .pad_elements
                    .iter()
                    .all(|els| match (els.first(), els.last()) {
                        (Some(&l), Some(&r)) => n < l || n > r + 1,
                        _ => true,
                    })
        };
        let n_left = (1..=e_first).rev().find(|&n| free(n));
        let n_right = (e_last + 1..nx.saturating_sub(1)).find(|&n| free(n));
        let path_error = || NoiseError::NoFreeRail {
            from_m: nodes.x_m[0],
            to_m: nodes.x_m[nodes.x_m.len() - 1],
        };
        let (Some(n_left), Some(n_right)) = (n_left, n_right) else {
            return Err(path_error());
        };
        let (i0, i1) = match (track.node_dofs(n_left), track.node_dofs(n_right)) {
            ([Some(w0), Some(p0)], [Some(w1), Some(p1)]) if p0 == w0 + 1 && p1 == w1 + 1 => {
                (w0, p1)
            }
            _ => return Err(path_error()),
        };
        let (xl, xr) = (mesh.node_x_m[n_left], mesh.node_x_m[n_right]);
        let region = |x: f64| {
            if x <= xl {
                Region::Left
            } else if x >= xr {
                Region::Right
            } else {
                Region::Zone
            }
        };
        let zone = (
            sample_x.partition_point(|&x| x <= xl),
            sample_x.partition_point(|&x| x < xr),
        );
        let rail_region = sample_x
            .iter()
            .step_by(FIELD_STRIDE)
            .map(|&x| region(x))
            .collect();
        let sleeper_region = track
            .sleeper_dofs()
            .iter()
            .map(|&d| {
                if d < i0 {
                    Region::Left
                } else if d > i1 {
                    Region::Right
                } else {
                    Region::Zone
                }
            })
            .collect();
        let zone_forces = nodes
            .x_m
            .iter()
            .map(|&x| {
                let p = track.rail_point(x);
                (0..4)
                    .filter(|&i| p.weights[i] != 0.0)
                    .map(|i| (p.dofs[i] - i0, p.weights[i]))
                    .collect()
            })
            .collect();
        Ok(Self {
            points: sample_x.iter().map(|&x| track.rail_point(x)).collect(),
            zone,
            i0,
            i1,
            rail_region,
            sleeper_region,
            sleeper_dofs: track.sleeper_dofs().to_vec(),
            zone_forces,
            nodes,
        })
    }

    /// Number of load nodes P.
    pub fn n_loads(&self) -> usize {
        self.nodes.x_m.len()
    }

    /// Length of the FFT convolution over the zone samples (at least twice their number).
    pub fn convolution_len(&self) -> usize {
        (2 * (self.zone.1 - self.zone.0)).max(2).next_power_of_two()
    }

    /// The zone DOF range `i0..=i1`.
    pub fn zone_dofs(&self) -> (usize, usize) {
        (self.i0, self.i1)
    }

    /// Reduce one frequency's solutions to the quadratic forms and observations: `basis`
    /// (n_dof x 4) the full responses to unit forces on n_L's deflection and rotation and on
    /// n_R's, `zone` (zone DOFs x P) the responses to the load nodes' unit forces on the zone
    /// DOFs. `fft` transforms the rail samples (zero-padded), `conv` are the forward and
    /// inverse transforms of length [`MovingGeometry::convolution_len`].
    pub fn reduce(
        &self,
        basis: faer::MatRef<'_, c64>,
        zone: &Mat<c64>,
        f_hz: f64,
        radiators: &Radiators,
        fft: &Arc<dyn Fft<f64>>,
        conv: (&Arc<dyn Fft<f64>>, &Arc<dyn Fft<f64>>),
    ) -> Result<MovingSolve, NoiseError> {
        let v = Velocities::new(basis, zone, f_hz, self.i0);
        let (c_left, c_right) = self.boundary_coefficients(&v, f_hz)?;
        let mut samples = self.sample_fields(&v, fft.len());
        let rail_2d = self.rail_2d_gram(&samples, radiators, f_hz);
        let rail_wavenumber = self.rail_wavenumber_gram(&mut samples, radiators, f_hz, fft, conv);
        let (sleeper, sleepers) = self.sleeper_gram(&v, radiators, f_hz);
        let m = basis_to_nodes(&c_left, &c_right);
        let to_nodes = |q: &Mat<c64>| -> Mat<c64> { m.adjoint() * q * &m };
        let stride_points: Vec<usize> = (0..self.points.len()).step_by(FIELD_STRIDE).collect();
        let rail = self.observe(
            &self.rail_region,
            v.n_loads(),
            |o, p| v.at_local(&self.points[stride_points[o]], p),
            |o, c| self.points[stride_points[o]].interpolate(&v.full[c]),
        );
        let receptance = Mat::from_fn(v.n_loads(), v.n_loads(), |q, p| {
            self.zone_forces[q]
                .iter()
                .map(|&(d, w)| zone[(d, p)] * w)
                .sum()
        });
        Ok(MovingSolve {
            rail_wavenumber: to_nodes(&rail_wavenumber),
            rail_2d: to_nodes(&rail_2d),
            sleeper: to_nodes(&sleeper),
            c_left,
            c_right,
            rail,
            sleepers,
            receptance,
        })
    }

    /// The coefficients c(p) = X^{-1} s(p) that write each load node's field outside the zone
    /// in the two basis fields of that side: s(p) the boundary state (deflection, rotation) of
    /// load node p's zone solution, X that of the side's basis pair. A singular X (the basis
    /// pair cannot represent the boundary) is [`NoiseError::SingularBoundary`].
    fn boundary_coefficients(
        &self,
        v: &Velocities,
        f_hz: f64,
    ) -> Result<(Mat<c64>, Mat<c64>), NoiseError> {
        let np = v.n_loads();
        let side = |x: [[c64; 2]; 2], rows: [usize; 2]| -> Result<Mat<c64>, NoiseError> {
            let det = x[0][0] * x[1][1] - x[0][1] * x[1][0];
            let c = Mat::from_fn(2, np, |r, p| {
                let s = [v.local[p][rows[0]], v.local[p][rows[1]]];
                if r == 0 {
                    (s[0] * x[1][1] - x[0][1] * s[1]) / det
                } else {
                    (x[0][0] * s[1] - x[1][0] * s[0]) / det
                }
            });
            let finite = (0..np)
                .all(|p| (0..2).all(|r| c[(r, p)].re.is_finite() && c[(r, p)].im.is_finite()));
            if !finite {
                return Err(NoiseError::SingularBoundary { frequency_hz: f_hz });
            }
            Ok(c)
        };
        let (i0, i1, z1r) = (self.i0, self.i1, v.zone_len() - 1);
        let full = &v.full;
        let c_left = side(
            [
                [full[0][i0], full[1][i0]],
                [full[0][i0 + 1], full[1][i0 + 1]],
            ],
            [0, 1],
        )?;
        let c_right = side(
            [
                [full[2][i1 - 1], full[3][i1 - 1]],
                [full[2][i1], full[3][i1]],
            ],
            [z1r - 1, z1r],
        )?;
        Ok((c_left, c_right))
    }

    /// The rail samples' velocities: the four side basis fields [left 0, left 1, right 0,
    /// right 1] on their sides (zero elsewhere, zero-padded to `n_fft` for the DFT) and the
    /// zone fields of the load nodes (zone samples x P).
    fn sample_fields(&self, v: &Velocities, n_fft: usize) -> SampleFields {
        let (z0, z1) = self.zone;
        let ns = self.points.len();
        let side = (0..4)
            .map(|a| {
                let mut buf = vec![c64::new(0.0, 0.0); n_fft];
                let range = if a < 2 { 0..z0 } else { z1..ns };
                for i in range {
                    buf[i] = self.points[i].interpolate(&v.full[a]);
                }
                buf
            })
            .collect();
        let zone = Mat::from_fn(z1 - z0, v.n_loads(), |i, p| {
            v.at_local(&self.points[z0 + i], p)
        });
        SampleFields { side, zone }
    }

    /// The "2d" rail power form over the basis fields [left 0, left 1, zone 0 .. zone P-1,
    /// right 0, right 1]: block diagonal, each block the Gram matrix of its fields times
    /// rho0 c0 b sigma_2D(ka) dx (the 2D cylinder's efficiency at the rail's equivalent
    /// radius; docs/noise.md).
    fn rail_2d_gram(&self, s: &SampleFields, radiators: &Radiators, f_hz: f64) -> Mat<c64> {
        let np = s.zone.ncols();
        let (z0, z1) = self.zone;
        let ns = self.points.len();
        let r = &radiators.rail;
        let ka = r.wavenumber_rad_m(f_hz) * r.equivalent_radius_m;
        let scale_2d = r.air_density_kg_m3
            * r.sound_speed_m_s
            * r.radiating_width_m
            * cylinder_sigma_2d(ka)
            * SAMPLE_SPACING_M;
        let mut q2 = Mat::<c64>::zeros(np + 4, np + 4);
        for (a, b) in [(0, 0), (0, 1), (1, 1), (2, 2), (2, 3), (3, 3)] {
            let range = if a < 2 { 0..z0 } else { z1..ns };
            let g = range
                .map(|i| s.side[a][i].conj() * s.side[b][i])
                .sum::<c64>()
                * scale_2d;
            q2[(side_index(a, np), side_index(b, np))] = g;
            q2[(side_index(b, np), side_index(a, np))] = g.conj();
        }
        let zz = s.zone.adjoint() * &s.zone;
        for p in 0..np {
            for q in 0..np {
                q2[(2 + p, 2 + q)] = zz[(p, q)] * scale_2d;
            }
        }
        q2
    }

    /// The wavenumber rail power form Q_ab = sum_m w_m conj(X_a(m)) X_b(m) over the
    /// supersonic bins m (X the N-point DFTs) over the basis fields. The weights are even in
    /// m, so K(d) = sum_m w_m e^{2 pi i m d/N} is the (real) DFT of w, and for fields z
    /// supported on the zone samples Q = sum_{n,n'} conj(z_p[n]) K(n - n') z_q[n'] (a
    /// Toeplitz form, evaluated by FFT convolution); a side field a against a zone field:
    /// sum_n c_a[n] z_q[n] with c_a = DFT of w conj(X_a). Transforms `s.side` in place.
    fn rail_wavenumber_gram(
        &self,
        s: &mut SampleFields,
        radiators: &Radiators,
        f_hz: f64,
        fft: &Arc<dyn Fft<f64>>,
        (conv_fwd, conv_inv): (&Arc<dyn Fft<f64>>, &Arc<dyn Fft<f64>>),
    ) -> Mat<c64> {
        let np = s.zone.ncols();
        let nl = s.zone.nrows();
        let z0 = self.zone.0;
        let n_fft = fft.len();
        let weights = radiators
            .rail
            .supersonic_weights(n_fft, SAMPLE_SPACING_M, f_hz);
        let mut kern = vec![c64::new(0.0, 0.0); n_fft];
        for &(m, w) in &weights {
            kern[m] = c64::new(w, 0.0);
        }
        fft.process(&mut kern);
        for buf in s.side.iter_mut() {
            fft.process(buf);
        }
        let mut qw = Mat::<c64>::zeros(np + 4, np + 4);
        for a in 0..4 {
            for b in 0..4 {
                qw[(side_index(a, np), side_index(b, np))] = weights
                    .iter()
                    .map(|&(m, w)| s.side[a][m].conj() * s.side[b][m] * w)
                    .sum();
            }
            let mut c = vec![c64::new(0.0, 0.0); n_fft];
            for &(m, w) in &weights {
                c[m] = s.side[a][m].conj() * w;
            }
            fft.process(&mut c);
            for q in 0..np {
                let v: c64 = (0..nl).map(|i| c[z0 + i] * s.zone[(i, q)]).sum();
                qw[(side_index(a, np), 2 + q)] = v;
                qw[(2 + q, side_index(a, np))] = v.conj();
            }
        }
        let nc = conv_fwd.len();
        // Circular kernel K(j) at j and nc - j, |j| < nl (K even), transformed once.
        let mut kc = vec![c64::new(0.0, 0.0); nc];
        for j in 0..nl {
            kc[j] = c64::new(kern[j].re, 0.0);
            if j > 0 {
                kc[nc - j] = c64::new(kern[j].re, 0.0);
            }
        }
        conv_fwd.process(&mut kc);
        let mut tz = Mat::<c64>::zeros(nl, np);
        let mut buf = vec![c64::new(0.0, 0.0); nc];
        for q in 0..np {
            buf.iter_mut().for_each(|v| *v = c64::new(0.0, 0.0));
            for (i, slot) in buf.iter_mut().take(nl).enumerate() {
                *slot = s.zone[(i, q)];
            }
            conv_fwd.process(&mut buf);
            for (v, k) in buf.iter_mut().zip(&kc) {
                *v *= k;
            }
            conv_inv.process(&mut buf);
            for i in 0..nl {
                tz[(i, q)] = buf[i] / nc as f64;
            }
        }
        let zz = s.zone.adjoint() * &tz;
        for p in 0..np {
            for q in 0..np {
                qw[(2 + p, 2 + q)] = zz[(p, q)];
            }
        }
        qw
    }

    /// The sleeper power form over the basis fields, sum over sleepers of
    /// rho0 c0 S_s sigma_s conj(v_a) v_b ([`Radiators::sleeper_power_per_velocity_sqr`]),
    /// and the sleepers' velocities.
    fn sleeper_gram(
        &self,
        v: &Velocities,
        radiators: &Radiators,
        f_hz: f64,
    ) -> (Mat<c64>, Observations) {
        let np = v.n_loads();
        let sleeper_scale = radiators.sleeper_power_per_velocity_sqr(f_hz);
        let sleepers = self.observe(
            &self.sleeper_region,
            np,
            |s, p| v.local[p][self.sleeper_dofs[s] - self.i0],
            |s, c| v.full[c][self.sleeper_dofs[s]],
        );
        let mut qs = Mat::<c64>::zeros(np + 4, np + 4);
        for (vals, off) in [(&sleepers.left, 0), (&sleepers.right, np + 2)] {
            for val in vals {
                for i in 0..2 {
                    for j in 0..2 {
                        qs[(off + i, off + j)] += val[i].conj() * val[j] * sleeper_scale;
                    }
                }
            }
        }
        let zq = sleepers.zone.adjoint() * &sleepers.zone;
        for i in 0..np {
            for j in 0..np {
                qs[(2 + i, 2 + j)] += zq[(i, j)] * sleeper_scale;
            }
        }
        (qs, sleepers)
    }

    /// Observation values of the points of `regions`: `zone(point, load node)` inside the
    /// load region, `basis(point, basis column)` outside (columns 0, 1 left, 2, 3 right).
    fn observe(
        &self,
        regions: &[Region],
        np: usize,
        zone: impl Fn(usize, usize) -> c64,
        basis: impl Fn(usize, usize) -> c64,
    ) -> Observations {
        let inside: Vec<usize> = (0..regions.len())
            .filter(|&o| regions[o] == Region::Zone)
            .collect();
        let pick = |side: Region, a: usize| -> Vec<[c64; 2]> {
            (0..regions.len())
                .filter(|&o| regions[o] == side)
                .map(|o| [basis(o, a), basis(o, a + 1)])
                .collect()
        };
        Observations {
            left: pick(Region::Left, 0),
            zone: Mat::from_fn(inside.len(), np, |r, p| zone(inside[r], p)),
            right: pick(Region::Right, 2),
        }
    }
}

/// One solve frequency's velocities per unit force (i omega times the displacements): `full`
/// the four boundary basis responses over every DOF, `local` the load nodes' zone responses
/// over the zone DOFs (from `i0`).
struct Velocities {
    full: Vec<Vec<c64>>,
    local: Vec<Vec<c64>>,
    i0: usize,
    zone_dofs: usize,
}

impl Velocities {
    fn new(basis: faer::MatRef<'_, c64>, zone: &Mat<c64>, f_hz: f64, i0: usize) -> Self {
        let iw = c64::new(0.0, 2.0 * std::f64::consts::PI * f_hz);
        Self {
            full: (0..4)
                .map(|c| (0..basis.nrows()).map(|i| iw * basis[(i, c)]).collect())
                .collect(),
            local: (0..zone.ncols())
                .map(|p| (0..zone.nrows()).map(|i| iw * zone[(i, p)]).collect())
                .collect(),
            i0,
            zone_dofs: zone.nrows(),
        }
    }

    /// Number of load nodes P.
    fn n_loads(&self) -> usize {
        self.local.len()
    }

    /// Number of zone DOFs.
    fn zone_len(&self) -> usize {
        self.zone_dofs
    }

    /// Velocity of load node `p`'s zone field at rail point `pt` (inside the zone).
    fn at_local(&self, pt: &RailPoint, p: usize) -> c64 {
        (0..4)
            .filter(|&i| pt.weights[i] != 0.0)
            .map(|i| self.local[p][pt.dofs[i] - self.i0] * pt.weights[i])
            .sum()
    }
}

/// The rail samples' velocities of the basis fields ([`MovingGeometry::sample_fields`]).
struct SampleFields {
    /// [left 0, left 1, right 0, right 1], each over the padded DFT length.
    side: Vec<Vec<c64>>,
    /// Zone samples x P.
    zone: Mat<c64>,
}

/// Index of side field `a` (0, 1 left; 2, 3 right) among the basis fields [left 0, left 1,
/// zone 0 .. zone P-1, right 0, right 1].
fn side_index(a: usize, np: usize) -> usize {
    if a < 2 { a } else { np + a }
}

/// The map M from the load-node space to the basis fields (P + 4 x P: c_left, the identity,
/// c_right), so that a form over the basis fields is Q_nodes = M^H Q_basis M.
fn basis_to_nodes(c_left: &Mat<c64>, c_right: &Mat<c64>) -> Mat<c64> {
    let np = c_left.ncols();
    Mat::from_fn(np + 4, np, |m, p| {
        if m < 2 {
            c_left[(m, p)]
        } else if m < np + 2 {
            if m - 2 == p {
                c64::new(1.0, 0.0)
            } else {
                c64::new(0.0, 0.0)
            }
        } else {
            c_right[(m - np - 2, p)]
        }
    })
}

/// The moving-load transfer: the geometry and one [`MovingSolve`] per solve frequency of the
/// [`super::field::TrackTransfer`] it was computed with.
#[derive(Debug, Clone)]
pub struct MovingTransfer {
    /// Load nodes, boundary nodes and regions.
    pub geometry: MovingGeometry,
    /// Per solve frequency, ascending.
    pub solves: Vec<MovingSolve>,
}

/// Band values of one force under the moving load.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingBands {
    /// Rail power per band, wavenumber form, W.
    pub rail_wavenumber_w: Vec<f64>,
    /// Rail power per band, "2d" form, W.
    pub rail_2d_w: Vec<f64>,
    /// Sleeper power per band, W.
    pub sleeper_w: Vec<f64>,
    /// Rail velocity mean square, `[band][stored position]`, (m/s)^2.
    pub rail_mean_square_m2_s2: Vec<Vec<f64>>,
    /// Sleeper velocity mean square, `[band][sleeper]`, (m/s)^2.
    pub sleeper_mean_square_m2_s2: Vec<Vec<f64>>,
}

/// Re tr(A B) of two square matrices.
fn trace_product(a: &Mat<c64>, b: &Mat<c64>) -> f64 {
    let n = a.nrows();
    let mut s = 0.0;
    for p in 0..n {
        for q in 0..n {
            s += (a[(p, q)] * b[(q, p)]).re;
        }
    }
    s
}

impl Observations {
    /// Band mean square of every point (in region order `regions`) under the cross-spectral
    /// weight `w` (P x P) of one solve: left/right b^T (c W c^H) conj(b), zone h^T W conj(h).
    fn accumulate(
        &self,
        regions: &[Region],
        w: &Mat<c64>,
        c_left: &Mat<c64>,
        c_right: &Mat<c64>,
        out: &mut [f64],
    ) {
        let side = |c: &Mat<c64>| c * w * c.adjoint();
        let (rl, rr) = (side(c_left), side(c_right));
        let zone = &self.zone * w;
        let quad = |r: &Mat<c64>, b: &[c64; 2]| -> f64 {
            let mut s = c64::new(0.0, 0.0);
            for i in 0..2 {
                for j in 0..2 {
                    s += b[i] * r[(i, j)] * b[j].conj();
                }
            }
            s.re
        };
        let (mut il, mut iz, mut ir) = (0, 0, 0);
        for (o, region) in regions.iter().enumerate() {
            out[o] += match region {
                Region::Left => {
                    il += 1;
                    quad(&rl, &self.left[il - 1])
                }
                Region::Right => {
                    ir += 1;
                    quad(&rr, &self.right[ir - 1])
                }
                Region::Zone => {
                    iz += 1;
                    (0..w.ncols())
                        .map(|p| (zone[(iz - 1, p)] * self.zone[(iz - 1, p)].conj()).re)
                        .sum()
                }
            };
        }
    }
}

impl MovingTransfer {
    /// Band values for the cross-spectral weights `w[b]`: for band b the pairs (solve j,
    /// W_bj = sum_k alpha_bjk G_k G_k^H), G_k the load-node force spectra in bin k.
    pub fn bands(&self, w: &[Vec<(usize, Mat<c64>)>]) -> MovingBands {
        let g = &self.geometry;
        let n_rail = g.rail_region.len();
        let n_sleeper = g.sleeper_region.len();
        let mut out = MovingBands {
            rail_wavenumber_w: vec![0.0; w.len()],
            rail_2d_w: vec![0.0; w.len()],
            sleeper_w: vec![0.0; w.len()],
            rail_mean_square_m2_s2: vec![vec![0.0; n_rail]; w.len()],
            sleeper_mean_square_m2_s2: vec![vec![0.0; n_sleeper]; w.len()],
        };
        for (b, pairs) in w.iter().enumerate() {
            for (j, wbj) in pairs {
                let s = &self.solves[*j];
                out.rail_wavenumber_w[b] += trace_product(wbj, &s.rail_wavenumber);
                out.rail_2d_w[b] += trace_product(wbj, &s.rail_2d);
                out.sleeper_w[b] += trace_product(wbj, &s.sleeper);
                s.rail.accumulate(
                    &g.rail_region,
                    wbj,
                    &s.c_left,
                    &s.c_right,
                    &mut out.rail_mean_square_m2_s2[b],
                );
                s.sleepers.accumulate(
                    &g.sleeper_region,
                    wbj,
                    &s.c_left,
                    &s.c_right,
                    &mut out.sleeper_mean_square_m2_s2[b],
                );
            }
        }
        out
    }
}

/// Load-node force spectra of a window: G_p(k) = sqrt(c_k / (N M)) X_p(k), X_p the M-point
/// DFT of phi_p(x_w(t_n)) g_n (g = F - mean F over the N samples, zero-padded; c_k = 1 at
/// 0 and M/2, 2 between), so that sum_k |sum_p G_p(k)|^2 is the mean square of g (Parseval,
/// as [`crate::signal::NarrowbandSpectrum`]). Returns `[p][k]`, k = 0..=M/2.
pub fn load_spectra(
    nodes: &LoadNodes,
    force_n: &[f64],
    wheel_position_m: &[f64],
    m: usize,
) -> Result<Vec<Vec<c64>>, NoiseError> {
    let n = force_n.len();
    if wheel_position_m.len() != n || n < 2 || m < n || !m.is_multiple_of(2) {
        return Err(NoiseError::Invalid(InvalidValue::new(
            "moving load",
            format!(
                "{n} force samples, {} wheel positions, FFT length {m}",
                wheel_position_m.len()
            ),
            "equal counts (at least 2) and an even FFT length at least as long",
        )));
    }
    let mean = force_n.iter().sum::<f64>() / n as f64;
    let np = nodes.x_m.len();
    let mut pieces = vec![vec![0.0; m]; np];
    for (i, (&f, &x)) in force_n.iter().zip(wheel_position_m).enumerate() {
        let Some((first, w)) = nodes.weights(x) else {
            return Err(NoiseError::Invalid(InvalidValue::new(
                format!("moving load: wheel position at sample {i}"),
                format!("{x} m"),
                format!(
                    "a position inside the load nodes [{:.4}, {:.4}] m of the noise stage",
                    nodes.x_m[1],
                    nodes.x_m[np - 2]
                ),
            )));
        };
        for (q, wq) in w.iter().enumerate() {
            pieces[first + q][i] += wq * (f - mean);
        }
    }
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(m);
    let last = m / 2;
    let scale = |k: usize| {
        let c = if k == 0 || k == last { 1.0 } else { 2.0 };
        (c / (n as f64 * m as f64)).sqrt()
    };
    pieces
        .into_iter()
        .map(|mut piece| {
            let mut out = fft.make_output_vec();
            fft.process(&mut piece, &mut out)?;
            Ok(out
                .into_iter()
                .enumerate()
                .map(|(k, x)| x * scale(k))
                .collect())
        })
        .collect()
}

/// Cross-spectral weights per band: for band b the list of (solve j, W_bj) with
/// W_bj = sum over bins k of alpha_bjk G_k G_k^H (`visit` enumerates the (b, j, k, alpha) of
/// [`super::field::TrackTransfer::band_bins`]).
pub fn cross_weights(
    n_bands: usize,
    spectra: &[Vec<c64>],
    bins: impl FnOnce(&mut dyn FnMut(usize, usize, usize, f64)),
) -> Vec<Vec<(usize, Mat<c64>)>> {
    let mut lists: Vec<std::collections::BTreeMap<usize, Vec<(usize, f64)>>> =
        vec![Default::default(); n_bands];
    bins(&mut |b, j, k, alpha| {
        if alpha > 0.0 {
            lists[b].entry(j).or_default().push((k, alpha));
        }
    });
    let np = spectra.len();
    lists
        .into_iter()
        .map(|list| {
            list.into_iter()
                .map(|(j, ks)| {
                    let y = Mat::from_fn(np, ks.len(), |p, r| {
                        let (k, alpha) = ks[r];
                        spectra[p][k] * alpha.sqrt()
                    });
                    (j, &y * y.adjoint())
                })
                .collect()
        })
        .collect()
}

/// 2 x 2 complex matrix, row major.
type Mat2 = [[c64; 2]; 2];

/// -Y X^{-1} for 2 x 2 matrices (the boundary impedance of one side, see
/// [`condensed_responses`]).
fn minus_y_x_inv(y: Mat2, x: Mat2) -> Mat2 {
    let det = x[0][0] * x[1][1] - x[0][1] * x[1][0];
    let inv = [
        [x[1][1] / det, -x[0][1] / det],
        [-x[1][0] / det, x[0][0] / det],
    ];
    let mut s = [[c64::new(0.0, 0.0); 2]; 2];
    for a in 0..2 {
        for b in 0..2 {
            s[a][b] = -(y[a][0] * inv[0][b] + y[a][1] * inv[1][b]);
        }
    }
    s
}

/// For each frequency (in parallel), the responses the moving load needs, by static
/// condensation of the two sides of the load region:
///
/// 1. one LU of the whole track's D(omega) (banded with partial pivoting,
///    [`crate::track::banded_lu`]) and five solves: a unit force at
///    `fixed_x_m` (the fixed-load route) and unit forces on the deflection and rotation DOFs
///    of n_L and of n_R (the basis of each side);
/// 2. each side's impedance at its boundary node, S = D_bs D_ss^{-1} D_sb (2 x 2), from the
///    two basis solutions u: D_bs u_s = -S u_b, so S = -Y X^{-1} with Y = `D_bs [u_s]` and
///    X = `[u_b]`;
/// 3. the zone system D_zz - S_L - S_R (a few hundred DOFs, its own banded LU) solved for
///    the P load nodes.
///
/// `reduce(f, full, zone)` gets the n_dof x 5 full solutions and the zone DOFs x P ones.
/// Cost: one LU of the track and five substitutions, one small LU and P small substitutions
/// per frequency, instead of P substitutions of the whole track. The symbolic
/// factorisations (and everything else that does not depend on the frequency) are made
/// once, before the frequencies.
pub fn condensed_responses<T, R>(
    track: &TrackModel,
    geometry: &MovingGeometry,
    fixed_x_m: f64,
    freqs_hz: &[f64],
    reduce: R,
) -> Result<Vec<T>, NoiseError>
where
    T: Send,
    R: Fn(f64, &Mat<c64>, &Mat<c64>) -> Result<T, NoiseError> + Sync,
{
    let condensation = Condensation::new(track, geometry, fixed_x_m)?;
    freqs_hz
        .par_iter()
        .map(|&f| {
            let (full, zone) = condensation.solve(f)?;
            reduce(f, &full, &zone)
        })
        .collect()
}

/// A singular (or unfactorisable) dynamic stiffness, described by `what`.
fn singular(what: String) -> NoiseError {
    NoiseError::Track(crate::track::TrackError::Singular(what))
}

/// The zone block D_zz of the track's pattern (zone DOFs i0..=i1): its own pattern, where
/// each of its values sits in the track's value array, and the entries of its two 2 x 2
/// boundary corners (where -S_L and -S_R are added).
struct ZoneBlock {
    pattern: SymbolicSparseColMat<usize>,
    /// Index in the track's values of each zone value.
    source: Vec<usize>,
    /// Indices in the zone's values of the left and right corners, [a][b] = (first + a,
    /// first + b).
    corners: [[[usize; 2]; 2]; 2],
}

impl ZoneBlock {
    /// The block of `pat` on rows and columns i0..=i1; an error when a boundary corner is
    /// not in the pattern (a side not coupled to the zone).
    fn new(
        pat: SymbolicSparseColMatRef<'_, usize>,
        i0: usize,
        i1: usize,
    ) -> Result<Self, NoiseError> {
        let nz = i1 - i0 + 1;
        let mut col_ptr = vec![0usize];
        let mut row_idx = Vec::new();
        let mut source = Vec::new();
        for col in i0..=i1 {
            for idx in pat.col_range(col) {
                let r = pat.row_idx()[idx];
                if (i0..=i1).contains(&r) {
                    row_idx.push(r - i0);
                    source.push(idx);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let local_index = |r: usize, c: usize| -> Option<usize> {
            (col_ptr[c]..col_ptr[c + 1]).find(|&k| row_idx[k] == r)
        };
        let corner = |first: usize| -> Option<[[usize; 2]; 2]> {
            Some([
                [local_index(first, first)?, local_index(first, first + 1)?],
                [
                    local_index(first + 1, first)?,
                    local_index(first + 1, first + 1)?,
                ],
            ])
        };
        let (Some(corner_l), Some(corner_r)) = (corner(0), corner(nz - 2)) else {
            return Err(NoiseError::UncoupledBoundary);
        };
        Ok(Self {
            pattern: SymbolicSparseColMat::new_checked(nz, nz, col_ptr, None, row_idx),
            source,
            corners: [corner_l, corner_r],
        })
    }

    /// The zone values D_zz - S_L - S_R from the track's values `vals`.
    fn values(&self, vals: &[c64], s_l: &Mat2, s_r: &Mat2) -> Vec<c64> {
        let mut zv: Vec<c64> = self.source.iter().map(|&i| vals[i]).collect();
        let [corner_l, corner_r] = &self.corners;
        for a in 0..2 {
            for b in 0..2 {
                zv[corner_l[a][b]] -= s_l[a][b];
                zv[corner_r[a][b]] -= s_r[a][b];
            }
        }
        zv
    }
}

/// Couplings (row, index in the track's values) of the boundary DOF `col` to its side: the
/// rows before i0 (`left`) or after i1 (D symmetric: column entries).
fn side_coupling(
    pat: SymbolicSparseColMatRef<'_, usize>,
    col: usize,
    (i0, i1): (usize, usize),
    left: bool,
) -> Vec<(usize, usize)> {
    pat.col_range(col)
        .map(|idx| (pat.row_idx()[idx], idx))
        .filter(|&(r, _)| if left { r < i0 } else { r > i1 })
        .collect()
}

/// Everything of [`condensed_responses`] that does not depend on the frequency: the track's
/// pattern and matrices, the symbolic LUs of the track and of the zone, the couplings of the
/// boundary DOFs and the unit loads.
struct Condensation<'a> {
    pattern: SymbolicSparseColMatRef<'a, usize>,
    /// Mass, damping, rail stiffness and support stiffness values on `pattern`.
    matrices: [&'a [f64]; 4],
    rail_loss_factor: f64,
    zone_dofs: (usize, usize),
    zone: ZoneBlock,
    /// Couplings of the left boundary's two DOFs (i0, i0 + 1) and of the right's (i1 - 1,
    /// i1).
    couplings: [[Vec<(usize, usize)>; 2]; 2],
    full_solver: Factorisation,
    zone_solver: Factorisation,
    /// The five unit loads on the track (column 0 at `fixed_x_m`, then the boundary DOFs).
    full_rhs: Mat<c64>,
    /// The P unit loads on the zone.
    zone_rhs: Mat<c64>,
}

impl<'a> Condensation<'a> {
    fn new(
        track: &'a TrackModel,
        geometry: &MovingGeometry,
        fixed_x_m: f64,
    ) -> Result<Self, NoiseError> {
        let (pattern, matrices) = track.pattern_values();
        let pattern = pattern.as_ref();
        let (i0, i1) = geometry.zone_dofs();
        let zone = ZoneBlock::new(pattern, i0, i1)?;
        let couplings = [
            [
                side_coupling(pattern, i0, (i0, i1), true),
                side_coupling(pattern, i0 + 1, (i0, i1), true),
            ],
            [
                side_coupling(pattern, i1 - 1, (i0, i1), false),
                side_coupling(pattern, i1, (i0, i1), false),
            ],
        ];
        let full_solver = Factorisation::new(pattern, "D(omega)")?;
        let zone_solver = Factorisation::new(zone.pattern.as_ref(), "the zone block")?;
        let mut full_rhs = Mat::<c64>::zeros(track.n_dof(), 5);
        let fixed = track.rail_point(fixed_x_m);
        for i in 0..4 {
            full_rhs[(fixed.dofs[i], 0)] += c64::new(fixed.weights[i], 0.0);
        }
        for (col, dof) in [i0, i0 + 1, i1 - 1, i1].into_iter().enumerate() {
            full_rhs[(dof, col + 1)] = c64::new(1.0, 0.0);
        }
        let mut zone_rhs = Mat::<c64>::zeros(i1 - i0 + 1, geometry.n_loads());
        for (p, forces) in geometry.zone_forces.iter().enumerate() {
            for &(d, w) in forces {
                zone_rhs[(d, p)] += c64::new(w, 0.0);
            }
        }
        Ok(Self {
            pattern,
            matrices,
            rail_loss_factor: track.rail_loss_factor(),
            zone_dofs: (i0, i1),
            zone,
            couplings,
            full_solver,
            zone_solver,
            full_rhs,
            zone_rhs,
        })
    }

    /// D(omega) = K_r (1 + i eta) + K_s + i omega C - omega^2 M on the track's pattern.
    fn dynamic_stiffness(&self, f_hz: f64) -> Vec<c64> {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let [m, c, kr, ks] = self.matrices;
        let eta = self.rail_loss_factor;
        (0..m.len())
            .map(|i| c64::new(kr[i] + ks[i] - w * w * m[i], eta * kr[i] + w * c[i]))
            .collect()
    }

    /// The full solutions (n_dof x 5) and the zone's (zone DOFs x P) at `f_hz`.
    fn solve(&self, f_hz: f64) -> Result<(Mat<c64>, Mat<c64>), NoiseError> {
        let vals = self.dynamic_stiffness(f_hz);
        let mut full = self.full_rhs.clone();
        self.full_solver
            .solve(self.pattern, &vals, &mut full)
            .map_err(|e| singular(format!("D(omega) at {f_hz} Hz: {e}")))?;
        let (i0, i1) = self.zone_dofs;
        let [left, right] = &self.couplings;
        let s_l = side_impedance(&vals, &full, left, i0, 1);
        let s_r = side_impedance(&vals, &full, right, i1 - 1, 3);
        let zv = self.zone.values(&vals, &s_l, &s_r);
        let mut zone = self.zone_rhs.clone();
        self.zone_solver
            .solve(self.zone.pattern.as_ref(), &zv, &mut zone)
            .map_err(|e| singular(format!("condensed zone at {f_hz} Hz: {e}")))?;
        Ok((full, zone))
    }
}

/// How a complex matrix of a fixed pattern is factorised at each frequency: the banded LU
/// with partial pivoting of [`BandProfile`] when the pattern is banded (the track's DOFs run
/// along the rail: O(n b^2) per factor, O(n b) per right-hand side), faer's simplicial sparse
/// LU when the band would be mostly zeros ([`crate::track::banded_lu::MAX_BAND_FILL_RATIO`]).
/// The analysis of the pattern is done once.
enum Factorisation {
    Band(BandProfile),
    Sparse(SymbolicLu<usize>),
}

impl Factorisation {
    /// The band profile of `pattern` or, if it has none, the symbolic sparse LU (`what`
    /// names the matrix in errors).
    fn new(pattern: SymbolicSparseColMatRef<'_, usize>, what: &str) -> Result<Self, NoiseError> {
        match BandProfile::new(pattern) {
            Ok(profile) => Ok(Self::Band(profile)),
            Err(_) => Self::sparse(pattern, what),
        }
    }

    /// The symbolic simplicial sparse LU of `pattern`.
    fn sparse(pattern: SymbolicSparseColMatRef<'_, usize>, what: &str) -> Result<Self, NoiseError> {
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        };
        factorize_symbolic_lu(pattern, params)
            .map(Self::Sparse)
            .map_err(|e| singular(format!("symbolic LU of {what}: {e:?}")))
    }

    /// Factorise the matrix of `pattern` and `vals` and overwrite `rhs` with its inverse
    /// applied to `rhs`; a zero or non-finite pivot, or a non-finite solution, is an error.
    fn solve(
        &self,
        pattern: SymbolicSparseColMatRef<'_, usize>,
        vals: &[c64],
        rhs: &mut Mat<c64>,
    ) -> Result<(), String> {
        match self {
            Self::Band(profile) => {
                profile
                    .factor(vals)
                    .map_err(|e| e.to_string())?
                    .solve_in_place(rhs);
                if (0..rhs.ncols())
                    .flat_map(|c| rhs.col_as_slice(c).iter())
                    .any(|z| !z.re.is_finite() || !z.im.is_finite())
                {
                    return Err("non-finite solution (singular dynamic stiffness)".into());
                }
                Ok(())
            }
            Self::Sparse(symbolic) => {
                solve_in_place(symbolic, SparseColMatRef::new(pattern, vals), rhs)
            }
        }
    }
}

/// One side's boundary impedance S = -Y X^{-1} (step 2 of [`condensed_responses`]): X the
/// boundary DOFs `first`, `first + 1` of the basis solutions in columns `col`, `col + 1` of
/// `full`, Y their couplings `couple` to the side applied to the same solutions.
fn side_impedance(
    vals: &[c64],
    full: &Mat<c64>,
    couple: &[Vec<(usize, usize)>; 2],
    first: usize,
    col: usize,
) -> Mat2 {
    let mut y = [[c64::new(0.0, 0.0); 2]; 2];
    let mut x = [[c64::new(0.0, 0.0); 2]; 2];
    for a in 0..2 {
        for b in 0..2 {
            x[a][b] = full[(first + a, col + b)];
            y[a][b] = couple[a]
                .iter()
                .map(|&(r, idx)| vals[idx] * full[(r, col + b)])
                .sum();
        }
    }
    minus_y_x_inv(y, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pattern of `entries` (row, column) on an n x n matrix, CSC with sorted rows, and
    /// complex values: diagonal n + 2 + 0.5 i (diagonally dominant: the solves are well
    /// conditioned), off-diagonal entries of modulus < 1.
    fn pattern_and_values(
        n: usize,
        entries: &[(usize, usize)],
    ) -> (SymbolicSparseColMat<usize>, Vec<c64>, Mat<c64>) {
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(i, j) in entries {
            cols[j].push(i);
        }
        let (mut col_ptr, mut row_idx, mut vals) = (vec![0], Vec::new(), Vec::new());
        let mut dense = Mat::<c64>::zeros(n, n);
        for (j, rows) in cols.iter_mut().enumerate() {
            rows.sort_unstable();
            rows.dedup();
            for &i in rows.iter() {
                let v = if i == j {
                    c64::new(n as f64 + 2.0, 0.5)
                } else {
                    c64::new(0.3 + 0.01 * ((i * 7 + j * 3) % 11) as f64, -0.2)
                };
                row_idx.push(i);
                vals.push(v);
                dense[(i, j)] = v;
            }
            col_ptr.push(row_idx.len());
        }
        (
            SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
            vals,
            dense,
        )
    }

    /// The largest modulus of the entries of `m`.
    fn max_modulus(m: &Mat<c64>) -> f64 {
        (0..m.ncols())
            .flat_map(|c| m.col_as_slice(c).iter().map(|z| z.norm()))
            .fold(0.0_f64, f64::max)
    }

    /// max |A x - b| / (max |A| max |x|) of the solution `x` of A x = b.
    fn relative_residual(a: &Mat<c64>, x: &Mat<c64>, b: &Mat<c64>) -> f64 {
        max_modulus(&(a * x - b)) / (max_modulus(a) * max_modulus(x))
    }

    #[test]
    fn factorisation_takes_the_band_or_the_sparse_lu_by_the_pattern_and_both_solve() {
        // A tridiagonal pattern has a band; an arrow pattern (first row and column full)
        // would store n^2 entries for 3n nonzeros, past MAX_BAND_FILL_RATIO for n = 200, so
        // it goes to the sparse LU. Both solve A x = b to a backward error of a few n eps
        // (bound n 1e-15), and on the tridiagonal pattern the two routes agree within the
        // same bound (the matrix is diagonally dominant: condition number ~1).
        let n: usize = 200;
        let tridiagonal: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| [(i, i), (i, i.saturating_sub(1)), (i.saturating_sub(1), i)])
            .collect();
        let mut arrow = tridiagonal.clone();
        arrow.extend((1..n).flat_map(|i| [(0, i), (i, 0)]));
        let b = Mat::<c64>::from_fn(n, 3, |i, c| c64::new(1.0 + (i % 5) as f64, c as f64 - 1.0));
        let bound = n as f64 * 1e-15;
        for (entries, banded) in [(&tridiagonal, true), (&arrow, false)] {
            let (pattern, vals, dense) = pattern_and_values(n, entries);
            let f = Factorisation::new(pattern.as_ref(), "test matrix").unwrap();
            assert_eq!(matches!(f, Factorisation::Band(_)), banded);
            let mut x = b.clone();
            f.solve(pattern.as_ref(), &vals, &mut x).unwrap();
            let r = relative_residual(&dense, &x, &b);
            assert!(r < bound, "banded {banded}: residual {r:e}");
            if banded {
                let sparse = Factorisation::sparse(pattern.as_ref(), "test matrix").unwrap();
                let mut y = b.clone();
                sparse.solve(pattern.as_ref(), &vals, &mut y).unwrap();
                let d = max_modulus(&(&x - &y)) / max_modulus(&x);
                assert!(d < bound, "band vs sparse LU: {d:e}");
            }
        }
    }

    #[test]
    fn lagrange_weights_reproduce_cubics_and_cover_the_path() {
        // Local cubic Lagrange interpolation is exact for polynomials of degree <= 3 (and so a
        // partition of unity), and every position of the path has a full stencil.
        let nodes = LoadNodes::new(0.013, 0.0825, -1.445, 1.445).unwrap();
        assert_eq!(nodes.x_m[nodes.anchor_index], 0.013);
        assert!(nodes.x_m[1] <= -1.445 && nodes.x_m[nodes.x_m.len() - 2] >= 1.445);
        let cubic = |x: f64| 0.7 - 1.3 * x + 0.4 * x * x + 2.1 * x * x * x;
        for i in 0..=1000 {
            let x = -1.445 + 2.89 * i as f64 / 1000.0;
            let (first, w) = nodes.weights(x).unwrap();
            let sum: f64 = w.iter().sum();
            let value: f64 = (0..4).map(|q| w[q] * cubic(nodes.x_m[first + q])).sum();
            assert!((sum - 1.0).abs() < 1e-12, "x = {x}: sum {sum}");
            assert!((value - cubic(x)).abs() < 1e-11, "x = {x}: {value}");
        }
        // At a node the weight is 1 there and 0 elsewhere.
        let (first, w) = nodes.weights(0.013).unwrap();
        assert_eq!(first + 1, nodes.anchor_index);
        assert_eq!(w, [0.0, 1.0, 0.0, 0.0]);
        assert!(nodes.weights(nodes.x_m[0]).is_none());
        assert!(LoadNodes::new(0.0, 0.0, -1.0, 1.0).is_err());
    }

    /// Largest |a - b| over the largest |b| of each column, the worst column.
    fn relative_difference(a: &Mat<c64>, b: &Mat<c64>) -> f64 {
        (0..b.ncols())
            .map(|c| {
                let scale = (0..b.nrows()).map(|i| b[(i, c)].norm()).fold(0.0, f64::max);
                let diff = (0..b.nrows())
                    .map(|i| (a[(i, c)] - b[(i, c)]).norm())
                    .fold(0.0, f64::max);
                diff / scale
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn band_lu_responses_match_the_sparse_lu_route() {
        // The default track, the load path of one wheel revolution and solve frequencies
        // from 50 Hz to 5 kHz, through the pinned-pinned resonance (~1 kHz), by the banded
        // LU (the default) and by faer's sparse LU: two backward-stable factorisations of
        // the same matrices, whose solutions differ by about cond(D) times the round-off
        // (measured: 4e-13 relative to each column's largest value; the bound 1e-10 leaves
        // a factor 250 for other platforms' libm in the assembly and for other tracks).
        let s = crate::scenario::Scenario::default();
        let spec = crate::track::TrackSpec::new(s.rail.clone(), s.support.clone(), s.mesh.clone());
        let track = TrackModel::new(&spec).unwrap();
        let nodes = LoadNodes::new(0.013, 0.0825, -1.445, 1.445).unwrap();
        let samples: Vec<f64> = (-40..=40).map(|i| 0.25 * i as f64).collect();
        let geometry = MovingGeometry::new(&track, nodes, &samples).unwrap();
        let band = Condensation::new(&track, &geometry, 0.013).unwrap();
        assert!(matches!(band.full_solver, Factorisation::Band(_)));
        assert!(matches!(band.zone_solver, Factorisation::Band(_)));
        let mut sparse = Condensation::new(&track, &geometry, 0.013).unwrap();
        sparse.full_solver = Factorisation::sparse(sparse.pattern, "D(omega)").unwrap();
        sparse.zone_solver =
            Factorisation::sparse(sparse.zone.pattern.as_ref(), "the zone block").unwrap();
        let mut worst: f64 = 0.0;
        for f in [50.0, 315.0, 900.0, 1000.0, 1100.0, 2500.0, 5000.0] {
            let (full_b, zone_b) = band.solve(f).unwrap();
            let (full_s, zone_s) = sparse.solve(f).unwrap();
            worst = worst
                .max(relative_difference(&full_b, &full_s))
                .max(relative_difference(&zone_b, &zone_s));
        }
        assert!(worst < 1e-10, "{worst:e}");
    }
}
