//! Floquet waves of the infinite periodically supported track: the propagation constants of
//! one sleeper bay, and the track's response to a force at mid-span.
//!
//! One bay (a cell of length L, the sleeper spacing, from mid-span to mid-span) is meshed as the
//! far field of the finite model ([`super::mesh::Mesh`] with the coarse element length): each
//! half gap between pads in equal elements no longer than `mesh.coarse_element_length_m`, the
//! pad width between them (Winkler layer k_p / L_p over its elements, coupled to the half
//! sleeper), the sleeper mass on the ballast spring and damper. (The FE far field cuts the whole
//! gap into ceil(gap / h) elements: the same mesh when that number is even, one element more
//! per bay otherwise.) For a point support (pad width 0) the pad spring acts at the centre node.
//! Its dense dynamic stiffness
//! D(omega) = K_rail (1 + i eta) + K_support + i omega C - omega^2 M (e^{i omega t}) is condensed
//! onto the two boundary cross-sections (w, psi at each end):
//! S = D_bb - D_bi D_ii^{-1} D_ib = [[S_LL, S_LR], [S_RL, S_RR]] (2 x 2 blocks).
//!
//! A Floquet wave u_{n+1} = lambda u_n (u_n the boundary displacements at the n-th cell end)
//! satisfies equilibrium of the node shared by cells n-1 and n:
//! S_RL u_{n-1} + (S_RR + S_LL) u_n + S_LR u_{n+1} = 0, i.e. the quadratic eigenproblem
//! (S_RL + lambda (S_LL + S_RR) + lambda^2 S_LR) u = 0, solved through its 4 x 4 companion form
//! [[0, I], [-S_LR^{-1} S_RL, -S_LR^{-1} (S_LL + S_RR)]]. The structure is reciprocal, so the
//! four propagation constants come in pairs lambda, 1/lambda (waves travelling in +x and -x).
//! With lambda = e^{-(alpha + i k) L}, the wave decays by 20 lg e alpha = -20 lg|lambda| / L
//! dB/m; the least-attenuated wave is the one of the two with |lambda| < 1 whose |lambda| is
//! larger (Mead, "Wave propagation in continuous periodic structures: research contributions
//! from Southampton, 1964–1995", J. Sound Vib. 190(3), 1996; Thompson, *Railway Noise and
//! Vibration*, 2008, ch. 3; docs/decay-rates.md).
//!
//! **Forced response.** A unit vertical force at a cell boundary (a mid-span, x = 0) of the
//! infinite track excites on each side only the two waves that decay away from it: with the
//! wave shapes U_+ (|lambda| < 1, columns u^(j)) and U_- (|lambda| > 1),
//! u_{n+1} = T_+ u_n (n >= 0), T_+ = U_+ diag(lambda_1, lambda_2) U_+^{-1}, and
//! u_{n-1} = T_- u_n (n <= 0), T_- = U_- diag(1/lambda_3, 1/lambda_4) U_-^{-1}. Equilibrium of
//! the loaded node, (S_LL + S_RR + S_LR T_+ + S_RL T_-) u_0 = [1, 0]^T, gives u_0 and the wave
//! amplitudes a = U_+^{-1} u_0; the interior of each cell follows from its boundary values,
//! u_i = -D_ii^{-1} D_ib u_b. This is the exact response of the infinitely long periodic track
//! (no finite length, no absorbing zone) and splits it into the least-attenuated wave and the
//! strongly attenuated near-field wave. Cost: one dense LU of ~30 unknowns and a 4 x 4
//! eigenproblem per frequency (tens of microseconds).

use super::TrackError;
use super::assembly::rail_section;
use super::element::TimoshenkoElement;
use super::spec::TrackSpec;
use faer::linalg::solvers::Solve;
use faer::{Mat, c64};
use std::f64::consts::PI;

/// One sleeper bay of the infinite periodic track, meshed like the far field of the FE model.
#[derive(Debug, Clone, PartialEq)]
pub struct SleeperBay {
    /// Bay length L (sleeper spacing) in m.
    pub spacing_m: f64,
    /// Rail elements from the left cell end (a mid-span) to the right one.
    pub elements: Vec<TimoshenkoElement>,
    /// Index of the first element under the pad (the pad is centred in the cell).
    pub first_pad_element: usize,
    /// Number of elements under the pad (0 for a point support).
    pub pad_elements: usize,
    /// Total pad stiffness k_p in N/m.
    pub pad_stiffness_n_per_m: f64,
    /// Total pad viscous damping c_p in N s/m.
    pub pad_damping_n_s_per_m: f64,
    /// Pad width L_p in m (0 = point spring at the right end node).
    pub pad_width_m: f64,
    /// Half-sleeper mass m_s in kg.
    pub sleeper_mass_kg: f64,
    /// Ballast stiffness k_b in N/m.
    pub ballast_stiffness_n_per_m: f64,
    /// Ballast viscous damping c_b in N s/m.
    pub ballast_damping_n_s_per_m: f64,
    /// Rail loss factor eta (on K_rail).
    pub rail_loss_factor: f64,
}

/// Number of equal elements no longer than `h` on an interval of length `len` (the rule of the
/// FE mesh).
fn element_count(len: f64, h: f64) -> usize {
    ((len / h) - 1e-9).ceil().max(1.0) as usize
}

impl SleeperBay {
    /// The bay of the track `spec` (checked first): its rail, supports and the coarse element
    /// length of its mesh.
    pub fn new(spec: &TrackSpec) -> Result<SleeperBay, TrackError> {
        spec.validate()?;
        let sup = &spec.support;
        let section = rail_section(&spec.rail);
        let h = spec.mesh.coarse_element_length_m;
        let half_gap = 0.5 * (sup.sleeper_spacing_m - sup.pad_width_m);
        let n_half = element_count(half_gap, h);
        let n_pad = if sup.pad_width_m > 0.0 {
            element_count(sup.pad_width_m, h)
        } else {
            0
        };
        let gap_el = TimoshenkoElement::of_section(&section, half_gap / n_half as f64);
        let mut elements = vec![gap_el; n_half];
        if n_pad > 0 {
            let el = TimoshenkoElement::of_section(&section, sup.pad_width_m / n_pad as f64);
            elements.extend(std::iter::repeat_n(el, n_pad));
        }
        elements.extend(std::iter::repeat_n(gap_el, n_half));
        Ok(SleeperBay {
            spacing_m: sup.sleeper_spacing_m,
            elements,
            first_pad_element: n_half,
            pad_elements: n_pad,
            pad_stiffness_n_per_m: sup.pad_stiffness_n_per_m,
            pad_damping_n_s_per_m: sup.pad_damping_n_s_per_m,
            pad_width_m: sup.pad_width_m,
            sleeper_mass_kg: sup.half_sleeper_mass_kg,
            ballast_stiffness_n_per_m: sup.ballast_stiffness_n_per_m,
            ballast_damping_n_s_per_m: sup.ballast_damping_n_s_per_m,
            rail_loss_factor: spec.rail.loss_factor,
        })
    }

    /// Dense dynamic stiffness of the cell at `f_hz`; DOFs: node i deflection 2i, rotation
    /// 2i + 1 (nodes 0..=n_elements), then the sleeper.
    fn dynamic_stiffness(&self, f_hz: f64) -> Mat<c64> {
        let w = 2.0 * PI * f_hz;
        let n_nodes = self.elements.len() + 1;
        let sleeper = 2 * n_nodes;
        let mut d = Mat::<c64>::zeros(sleeper + 1, sleeper + 1);
        let rail_k = c64::new(1.0, self.rail_loss_factor);
        for (e, el) in self.elements.iter().enumerate() {
            let (k, m) = (el.stiffness(), el.mass());
            for i in 0..4 {
                for j in 0..4 {
                    d[(2 * e + i, 2 * e + j)] += rail_k * k[i][j] - w * w * m[i][j];
                }
            }
        }
        let (kp, cp) = (self.pad_stiffness_n_per_m, self.pad_damping_n_s_per_m);
        if self.pad_width_m > 0.0 {
            let z = c64::new(kp, w * cp) / self.pad_width_m;
            for e in self.first_pad_element..self.first_pad_element + self.pad_elements {
                let (nn, nv) = self.elements[e].foundation();
                for i in 0..4 {
                    for j in 0..4 {
                        d[(2 * e + i, 2 * e + j)] += z * nn[i][j];
                    }
                    d[(2 * e + i, sleeper)] -= z * nv[i];
                    d[(sleeper, 2 * e + i)] -= z * nv[i];
                }
                d[(sleeper, sleeper)] += z * self.elements[e].length_m;
            }
        } else {
            let z = c64::new(kp, w * cp);
            let r = 2 * self.first_pad_element;
            d[(r, r)] += z;
            d[(r, sleeper)] -= z;
            d[(sleeper, r)] -= z;
            d[(sleeper, sleeper)] += z;
        }
        d[(sleeper, sleeper)] += c64::new(
            self.ballast_stiffness_n_per_m - w * w * self.sleeper_mass_kg,
            w * self.ballast_damping_n_s_per_m,
        );
        d
    }

    /// Static condensation of the cell onto its boundary DOFs [w_L, psi_L, w_R, psi_R] at
    /// `f_hz`: S = D_bb - D_bi D_ii^{-1} D_ib, and the interior response to unit boundary
    /// displacements, u_i = -D_ii^{-1} D_ib u_b (columns in boundary order).
    fn condense(&self, f_hz: f64) -> Result<Condensed, TrackError> {
        let d = self.dynamic_stiffness(f_hz);
        let n = d.nrows();
        let last = 2 * self.elements.len();
        let boundary = [0, 1, last, last + 1];
        let interior: Vec<usize> = (0..n).filter(|i| !boundary.contains(i)).collect();
        let dii = Mat::<c64>::from_fn(interior.len(), interior.len(), |i, j| {
            d[(interior[i], interior[j])]
        });
        let dib = Mat::<c64>::from_fn(interior.len(), 4, |i, j| d[(interior[i], boundary[j])]);
        let x = dii.partial_piv_lu().solve(&dib);
        let s = Mat::<c64>::from_fn(4, 4, |i, j| {
            let coupling: c64 = (0..interior.len())
                .map(|k| d[(boundary[i], interior[k])] * x[(k, j)])
                .sum();
            d[(boundary[i], boundary[j])] - coupling
        });
        let finite = |m: &Mat<c64>| m.col_iter().all(|c| c.iter().all(|z| z.is_finite()));
        if !finite(&s) || !finite(&x) {
            return Err(TrackError::Singular(format!(
                "sleeper-bay interior dynamic stiffness at {f_hz} Hz (non-finite condensation)"
            )));
        }
        Ok(Condensed {
            stiffness: s,
            interior_dofs: interior,
            interior_map: -x,
        })
    }

    /// Dynamic stiffness condensed onto the boundary DOFs [w_L, psi_L, w_R, psi_R] at `f_hz`:
    /// S = D_bb - D_bi D_ii^{-1} D_ib (N/m, N, N m/m as for the FE DOFs).
    pub fn boundary_stiffness(&self, f_hz: f64) -> Result<Mat<c64>, TrackError> {
        Ok(self.condense(f_hz)?.stiffness)
    }

    /// The four propagation constants lambda (u_{n+1} = lambda u_n over one bay) at `f_hz`,
    /// sorted by increasing modulus: the first two decay in +x, the last two are their
    /// reciprocals.
    pub fn propagation_constants(&self, f_hz: f64) -> Result<[c64; 4], TrackError> {
        let s = self.boundary_stiffness(f_hz)?;
        propagation_constants_of(&Blocks::of(&s), f_hz)
    }

    /// Response of the infinite periodic track to a unit vertical force at the mid-span x = 0
    /// at `f_hz` (module documentation, "Forced response").
    pub fn forced_response(&self, f_hz: f64) -> Result<PeriodicResponse, TrackError> {
        let cond = self.condense(f_hz)?;
        let blk = Blocks::of(&cond.stiffness);
        let lambda = propagation_constants_of(&blk, f_hz)?;
        let shapes: Vec<[c64; 2]> = lambda.iter().map(|&l| blk.null_vector(l)).collect();
        let columns = |a: [c64; 2], b: [c64; 2]| [[a[0], b[0]], [a[1], b[1]]];
        let right = columns(shapes[0], shapes[1]);
        let left = columns(shapes[2], shapes[3]);
        let singular = |what: &str| {
            TrackError::Singular(format!(
                "sleeper-bay forced response at {f_hz} Hz: {what} is singular"
            ))
        };
        let right_inv = inv2(right).ok_or_else(|| singular("the right-going wave basis"))?;
        let left_inv = inv2(left).ok_or_else(|| singular("the left-going wave basis"))?;
        // u_{+1} = T_+ u_0 (waves decaying in +x), u_{-1} = T_- u_0 (waves decaying in -x).
        let t_plus = mul2(mul2(right, diag2(lambda[0], lambda[1])), right_inv);
        let t_minus = mul2(
            mul2(left, diag2(lambda[2].inv(), lambda[3].inv())),
            left_inv,
        );
        let k = add2(
            add2(blk.ll, blk.rr),
            add2(mul2(blk.lr, t_plus), mul2(blk.rl, t_minus)),
        );
        let k_inv = inv2(k).ok_or_else(|| singular("the drive-point dynamic stiffness"))?;
        let u0 = [k_inv[0][0], k_inv[1][0]];
        let amplitudes = [
            right_inv[0][0] * u0[0] + right_inv[0][1] * u0[1],
            right_inv[1][0] * u0[0] + right_inv[1][1] * u0[1],
        ];
        Ok(PeriodicResponse {
            spacing_m: self.spacing_m,
            elements: self.elements.clone(),
            lambda: [lambda[0], lambda[1]],
            shapes: [shapes[0], shapes[1]],
            amplitudes,
            interior_dofs: cond.interior_dofs,
            interior_map: cond.interior_map,
        })
    }

    /// Decay rate in dB/m of the least-attenuated Floquet wave at `f_hz`:
    /// -20 lg|lambda_2| / L with lambda_2 the larger of the two propagation constants of modulus
    /// below 1.
    pub fn least_attenuated_decay_db_per_m(&self, f_hz: f64) -> Result<f64, TrackError> {
        let lambda = self.propagation_constants(f_hz)?;
        Ok(-20.0 * lambda[1].norm().log10() / self.spacing_m)
    }
}

/// The condensed cell at one frequency.
struct Condensed {
    /// S = D_bb - D_bi D_ii^{-1} D_ib, boundary order [w_L, psi_L, w_R, psi_R].
    stiffness: Mat<c64>,
    /// Cell DOFs that are not boundary DOFs, increasing.
    interior_dofs: Vec<usize>,
    /// -D_ii^{-1} D_ib: interior displacements per unit boundary displacement.
    interior_map: Mat<c64>,
}

type M2 = [[c64; 2]; 2];

fn mul2(a: M2, b: M2) -> M2 {
    let mut p = [[c64::new(0.0, 0.0); 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            p[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    p
}

fn add2(a: M2, b: M2) -> M2 {
    [
        [a[0][0] + b[0][0], a[0][1] + b[0][1]],
        [a[1][0] + b[1][0], a[1][1] + b[1][1]],
    ]
}

fn diag2(a: c64, b: c64) -> M2 {
    let zero = c64::new(0.0, 0.0);
    [[a, zero], [zero, b]]
}

/// Inverse of a 2 x 2 matrix, `None` when its determinant is zero or not finite.
fn inv2(a: M2) -> Option<M2> {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    (det.norm() > 0.0 && det.is_finite()).then(|| {
        [
            [a[1][1] / det, -a[0][1] / det],
            [-a[1][0] / det, a[0][0] / det],
        ]
    })
}

/// The 2 x 2 blocks of the condensed cell stiffness.
struct Blocks {
    ll: M2,
    lr: M2,
    rl: M2,
    rr: M2,
}

impl Blocks {
    fn of(s: &Mat<c64>) -> Blocks {
        let blk = |r: usize, c: usize| {
            [
                [s[(r, c)], s[(r, c + 1)]],
                [s[(r + 1, c)], s[(r + 1, c + 1)]],
            ]
        };
        Blocks {
            ll: blk(0, 0),
            lr: blk(0, 2),
            rl: blk(2, 0),
            rr: blk(2, 2),
        }
    }

    /// Boundary shape u of the Floquet wave with propagation constant `lambda`: the null vector
    /// of Q(lambda) = S_RL + lambda (S_LL + S_RR) + lambda^2 S_LR, taken from the row of larger
    /// norm (Q [q01, -q00]^T = [0, -det Q]^T = 0), scaled to unit Euclidean norm.
    fn null_vector(&self, lambda: c64) -> [c64; 2] {
        let l2 = lambda * lambda;
        let q = |i: usize, j: usize| {
            self.rl[i][j] + lambda * (self.ll[i][j] + self.rr[i][j]) + l2 * self.lr[i][j]
        };
        let row0 = q(0, 0).norm_sqr() + q(0, 1).norm_sqr();
        let row1 = q(1, 0).norm_sqr() + q(1, 1).norm_sqr();
        let v = if row0 >= row1 {
            [q(0, 1), -q(0, 0)]
        } else {
            [q(1, 1), -q(1, 0)]
        };
        let norm = (v[0].norm_sqr() + v[1].norm_sqr()).sqrt();
        [v[0] / norm, v[1] / norm]
    }
}

/// The four roots of det(S_RL + lambda (S_LL + S_RR) + lambda^2 S_LR) = 0 from the 4 x 4
/// companion matrix [[0, I], [-S_LR^{-1} S_RL, -S_LR^{-1} (S_LL + S_RR)]], sorted by modulus.
fn propagation_constants_of(blk: &Blocks, f_hz: f64) -> Result<[c64; 4], TrackError> {
    let inv = inv2(blk.lr).ok_or_else(|| {
        TrackError::Singular(format!("sleeper-bay transfer stiffness S_LR at {f_hz} Hz"))
    })?;
    let (p0, p1) = (mul2(inv, blk.rl), mul2(inv, add2(blk.ll, blk.rr)));
    let companion = Mat::<c64>::from_fn(4, 4, |i, j| match (i < 2, j < 2) {
        (true, true) => c64::new(0.0, 0.0),
        (true, false) => c64::new(if j - 2 == i { 1.0 } else { 0.0 }, 0.0),
        (false, true) => -p0[i - 2][j],
        (false, false) => -p1[i - 2][j - 2],
    });
    let mut lambda = companion.eigenvalues().map_err(|e| {
        TrackError::Eigen(format!(
            "sleeper-bay propagation constants at {f_hz} Hz: {e:?}"
        ))
    })?;
    if lambda.len() != 4 || lambda.iter().any(|z| !z.is_finite()) {
        return Err(TrackError::Eigen(format!(
            "sleeper-bay propagation constants at {f_hz} Hz are not finite"
        )));
    }
    lambda.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    Ok([lambda[0], lambda[1], lambda[2], lambda[3]])
}

/// Which Floquet waves of a [`PeriodicResponse`] to sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Waves {
    /// Both waves decaying away from the force: the complete response.
    Both,
    /// The least-attenuated wave alone (its amplitude and shape within the bay as excited by
    /// the force), without the strongly attenuated near-field wave.
    LeastAttenuated,
}

/// Response of the infinite periodic track to a unit vertical force at a mid-span (x = 0) at
/// one frequency, as two Floquet waves on each side (module documentation, "Forced response").
#[derive(Debug, Clone)]
pub struct PeriodicResponse {
    spacing_m: f64,
    elements: Vec<TimoshenkoElement>,
    /// Propagation constants of the two waves decaying in +x, the least attenuated last.
    lambda: [c64; 2],
    /// Their boundary shapes [w, psi] (unit norm).
    shapes: [[c64; 2]; 2],
    /// Their amplitudes at x = 0: u_0 = sum_j amplitudes[j] shapes[j].
    amplitudes: [c64; 2],
    interior_dofs: Vec<usize>,
    interior_map: Mat<c64>,
}

impl PeriodicResponse {
    /// Decay rate of the least-attenuated wave, -20 lg|lambda_2| / L in dB/m.
    pub fn least_attenuated_decay_db_per_m(&self) -> f64 {
        -20.0 * self.lambda[1].norm().log10() / self.spacing_m
    }

    /// Mid-span deflection of the least-attenuated wave alone at the force, x = 0 (m/N): the
    /// amplitude a_2 of that wave in u_0 = a_1 u^(1) + a_2 u^(2) times its deflection
    /// component. The wave's mid-span deflection n bays away is this times lambda_2^n.
    pub fn least_attenuated_deflection_m_per_n(&self) -> c64 {
        self.amplitudes[1] * self.shapes[1][0]
    }

    /// Boundary displacements [w, psi] of `waves` at the mid-span n bays from the force.
    fn boundary(&self, n: usize, waves: Waves) -> [c64; 2] {
        let mut u = [c64::new(0.0, 0.0); 2];
        let first = match waves {
            Waves::Both => 0,
            Waves::LeastAttenuated => 1,
        };
        for j in first..2 {
            let c = self.amplitudes[j] * self.lambda[j].powi(n as i32);
            u[0] += c * self.shapes[j][0];
            u[1] += c * self.shapes[j][1];
        }
        u
    }

    /// Vertical rail deflection in m/N at distance `x_m` from the force (the response is
    /// symmetric in x) of the selected `waves`, interpolated with the element's deflection shape
    /// functions as the FE model's rail points are.
    pub fn deflection_m_per_n(&self, x_m: f64, waves: Waves) -> c64 {
        let x = x_m.abs();
        let cell = (x / self.spacing_m).floor();
        let mut local = x - cell * self.spacing_m;
        let n = cell as usize;
        let (left, right) = (self.boundary(n, waves), self.boundary(n + 1, waves));
        let ub = [left[0], left[1], right[0], right[1]];
        let n_rail = 2 * (self.elements.len() + 1);
        let mut u = vec![c64::new(0.0, 0.0); n_rail + 1];
        u[..2].copy_from_slice(&left);
        u[n_rail - 2..n_rail].copy_from_slice(&right);
        for (k, &dof) in self.interior_dofs.iter().enumerate() {
            u[dof] = (0..4).map(|j| self.interior_map[(k, j)] * ub[j]).sum();
        }
        let mut e = 0;
        while e + 1 < self.elements.len() && local > self.elements[e].length_m {
            local -= self.elements[e].length_m;
            e += 1;
        }
        let el = &self.elements[e];
        let nw = el.shape_w((local / el.length_m).clamp(0.0, 1.0));
        (0..4).map(|i| u[2 * e + i] * nw[i]).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reciprocity: the propagation constants pair as lambda, 1/lambda (the product of the
    /// smallest and the largest, and of the middle two, is 1 to round-off of the 4 x 4
    /// eigen-solution, 1e-8).
    #[test]
    fn propagation_constants_come_in_reciprocal_pairs() {
        let bay = SleeperBay::new(&TrackSpec::default()).unwrap();
        for f in [63.0, 500.0, 1000.0, 3150.0] {
            let l = bay.propagation_constants(f).unwrap();
            assert!((l[0] * l[3] - 1.0).norm() < 1e-8, "{f} Hz: {l:?}");
            assert!((l[1] * l[2] - 1.0).norm() < 1e-8, "{f} Hz: {l:?}");
            assert!(l[1].norm() < 1.0, "{f} Hz: {l:?}");
        }
    }

    /// A rail on (practically) no support with loss factor eta carries the free damped
    /// Timoshenko wave, the root of
    /// EI* k^4 - omega^2 (rho I + EI rho A / kGA) k^2 - rho A omega^2 + rho I rho A omega^4 / kGA*
    /// = 0 with EI* = EI (1 + i eta), kGA* = kGA (1 + i eta) (both stiffnesses carry the loss
    /// factor, as K_rail (1 + i eta) does); its propagating root k decays by 20 lg e |Im k| dB/m.
    /// The cell converges to it at second order in the element length: with the default 55 mm
    /// (51 mm in the cell) the decay is 1.1 % low at 2 kHz (0.27 % at 1 kHz), and halving the
    /// elements divides the error by 3.6. Checked: an error below 1.5 % at the default length
    /// up to 2 kHz, and at least 3 times smaller at half of it.
    #[test]
    fn unsupported_rail_carries_the_free_timoshenko_wave() {
        let error_at = |h: f64, f: f64| {
            let mut s = TrackSpec::default();
            s.support.pad_stiffness_n_per_m = 1e-6;
            s.support.pad_damping_n_s_per_m = 0.0;
            s.rail.loss_factor = 0.05;
            s.mesh.element_length_m = h.min(s.mesh.element_length_m);
            s.mesh.coarse_element_length_m = h;
            let bay = SleeperBay::new(&s).unwrap();
            let el = bay.elements[0];
            let w = 2.0 * PI * f;
            let g = c64::new(1.0, s.rail.loss_factor);
            let a = g * el.ei_n_m2;
            let b = c64::new(
                -w * w * (el.rho_i_kg_m + el.ei_n_m2 * el.rho_a_kg_m / el.kga_n),
                0.0,
            );
            let c =
                -el.rho_a_kg_m * w * w + el.rho_i_kg_m * el.rho_a_kg_m * w.powi(4) / (g * el.kga_n);
            let k = ((-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)).sqrt();
            let want = 20.0 * std::f64::consts::LOG10_E * k.im.abs();
            let got = bay.least_attenuated_decay_db_per_m(f).unwrap();
            (got / want - 1.0).abs()
        };
        let h = crate::scenario::MeshConfig::default().coarse_element_length_m;
        for f in [250.0, 500.0, 1000.0, 2000.0] {
            let (coarse, fine) = (error_at(h, f), error_at(0.5 * h, f));
            eprintln!("{f} Hz: Floquet vs Timoshenko decay {coarse:.2e}, half elements {fine:.2e}");
            assert!(coarse < 0.015, "{f} Hz: error {coarse}");
            assert!(fine < coarse / 3.0, "{f} Hz: error {coarse} -> {fine}");
        }
    }

    /// The forced response against the infinite Timoshenko beam: a rail on (practically) no
    /// support with loss factor eta = 0.05 (EI* = EI (1 + i eta), kGA* = kGA (1 + i eta)).
    /// Transforming kGA* (w'' - psi') + rho A omega^2 w = -F delta(x),
    /// EI* psi'' + kGA* (w' - psi) + rho I omega^2 psi = 0 along x gives
    /// W(k) = F G(k) / (kGA* EI* (k^2 - s_1)(k^2 - s_2)), G = EI* k^2 + kGA* - rho I omega^2, s_j
    /// the roots in k^2 of the dispersion relation of the test above; closing the contour in
    /// the lower half plane, w(x) = -i F sum_j G(k_j) e^{-i k_j x} / (2 kGA* EI* k_j (s_j - s_j')),
    /// Im k_j < 0 (the Euler–Bernoulli limit is F/(4 EI k^3) (-i e^{-ikx} - e^{-kx})). Checked
    /// at 100 Hz and 1 kHz: the drive-point receptance |w(0)| and the share of |w(0)|^2 that the
    /// propagating (least-attenuated) wave alone carries (0.530 and 0.767, against the
    /// Euler–Bernoulli 1/2), both within 0.5 %, the cell's second-order discretisation error
    /// (measured 0.002 % and 0.14 % for |w(0)|, 1e-6 and 0.02 % for the share).
    #[test]
    fn forced_response_of_a_free_rail_is_the_infinite_timoshenko_beam() {
        let mut s = TrackSpec::default();
        s.support.pad_stiffness_n_per_m = 1e-6;
        s.support.pad_damping_n_s_per_m = 0.0;
        s.rail.loss_factor = 0.05;
        let bay = SleeperBay::new(&s).unwrap();
        let el = bay.elements[0];
        let g = c64::new(1.0, s.rail.loss_factor);
        let (ei, kga) = (g * el.ei_n_m2, g * el.kga_n);
        for f in [100.0, 1000.0] {
            let w = 2.0 * PI * f;
            let b = c64::new(
                -w * w * (el.rho_i_kg_m + el.ei_n_m2 * el.rho_a_kg_m / el.kga_n),
                0.0,
            );
            let c = -el.rho_a_kg_m * w * w + el.rho_i_kg_m * el.rho_a_kg_m * w.powi(4) / kga;
            let disc = (b * b - 4.0 * ei * c).sqrt();
            let roots = [(-b + disc) / (2.0 * ei), (-b - disc) / (2.0 * ei)];
            let terms: Vec<c64> = (0..2)
                .map(|j| {
                    let sj = roots[j];
                    let mut k = sj.sqrt();
                    if k.im > 0.0 {
                        k = -k;
                    }
                    let gk = ei * sj + kga - el.rho_i_kg_m * w * w;
                    -c64::new(0.0, 1.0) * gk / (2.0 * kga * ei * k * (sj - roots[1 - j]))
                })
                .collect();
            let want = (terms[0] + terms[1]).norm();
            // The propagating root is the one with the larger real k^2 (s_1).
            let want_share = terms[0].norm_sqr() / (want * want);
            let r = bay.forced_response(f).unwrap();
            let w0 = r.deflection_m_per_n(0.0, Waves::Both).norm();
            let share = r.least_attenuated_deflection_m_per_n().norm_sqr() / (w0 * w0);
            eprintln!(
                "{f} Hz: |w(0)| {:.2e}, propagating share {share:.3} ({:.2e})",
                (w0 / want - 1.0).abs(),
                (share / want_share - 1.0).abs()
            );
            assert!(
                (w0 / want - 1.0).abs() < 0.005,
                "{f} Hz: |w(0)| {w0} vs {want}"
            );
            assert!(
                (share / want_share - 1.0).abs() < 0.005,
                "{f} Hz: propagating share {share} vs {want_share}"
            );
            let wave = r.deflection_m_per_n(0.0, Waves::LeastAttenuated).norm();
            assert!((wave / r.least_attenuated_deflection_m_per_n().norm() - 1.0).abs() < 1e-12);
        }
    }
}
