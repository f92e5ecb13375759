//! Size limits: the work a scenario asks for, estimated from its keys before any heavy stage,
//! and refused when it cannot fit this kind of machine or would take absurdly long.
//!
//! Every estimate is plain arithmetic on the keys (no allocation), so a scenario asking for
//! 1e9 time steps or a terabyte matrix is refused in microseconds with the keys that set it,
//! instead of aborting on an allocation or running silently for hours. The limits are the
//! `[limits]` section (defaults in [`LimitsConfig::default`], docs/scenario.md, "Size limits"); a study
//! that needs more raises them there.
//!
//! Estimates (n = track DOFs, N = time steps, M = FFT length):
//! - track DOFs: 2 x nodes + one per sleeper, nodes = 2 x_fine / h_fine +
//!   2 (L_track/2 - x_fine) / h_coarse + the pad edges (2 per bay); ~5 % above the mesh built
//!   (2224 vs 2110 for the default);
//! - modal basis memory: [`DENSE_COPIES`] dense n x n f64 matrices (the whitened symmetric
//!   eigenproblem, its eigenvectors and the work of the decompositions; a bound: the
//!   mirror-symmetric track is solved as two half-size blocks, 123 MB at 2110 DOFs); cost
//!   O(n^3), ~0.6 s at the default 2110 DOFs on the idle 2-core VM (0.9 s of CPU), so ~2 min
//!   at 12,000;
//! - time steps: N = (revolutions 2 pi R + run-in) / (V h), as the run's layout;
//! - history memory: [`HISTORY_F64_PER_STEP`] f64 per step and model, both models;
//! - FFT length: M = max(window samples, f_s / (bandwidth of the lowest band / 8)), the
//!   zero padding of the band analysis; memory 3 M f64 (input, half-spectrum, scratch);
//! - line samples: ceil(2 pi R / `wheel_surface.line_spacing_m`); the curvature processing and
//!   the mattress filter cost about n_s^2 (the search and the bed both widen as the spacing
//!   shrinks): 50 ms at 11,562 samples, ~1 min at 400,000;
//! - contact elements: the non-Hertz potential contact area at the static load,
//!   (2 sqrt 2 a / dx + 4)(2 sqrt 2 b / dy + 4) for the Hertz semi-axes a, b (the
//!   interpenetration box plus two elements each side; 800 for the default, the run's first
//!   box has 777), computed by the contact layer ([`super::Scenario::check_contact_size`]).
//!
//! Within the limits, a run's large buffers together (histories, rail roughness profile,
//! FFT) are probed by one allocation of their total, released at once, so that a machine
//! with less memory than the limits assume refuses the run with the sizes and the keys
//! (instead of aborting inside an FFT plan, whose allocations cannot fail gracefully).

use super::{Scenario, ScenarioError, Validation};
use serde::{Deserialize, Serialize};

/// Dense n x n matrices alive at once in the modal decomposition (calibrated on the default
/// run's peak memory: 249 MB cold at 2110 DOFs, 6 x 8 n^2 = 214 MB).
pub const DENSE_COPIES: f64 = 6.0;

/// f64 values stored per time step and model (time, position, force, eq. 14 force, wheel and
/// rail displacement, acceleration, three patch values, and the output rows' share).
pub const HISTORY_F64_PER_STEP: f64 = 12.0;

/// f64 values per sample alive while the rail roughness profile is realised (the profile,
/// the half spectrum, and the inverse FFT's twiddles and scratch).
pub const ROUGHNESS_F64_PER_SAMPLE: f64 = 5.0;

/// Try to reserve `bytes` bytes (released at once): the allocator's message if it cannot.
fn probe_allocation(bytes: f64) -> Result<(), String> {
    if !(bytes.is_finite() && bytes < isize::MAX as f64) {
        return Err("more than the address space".into());
    }
    let mut probe: Vec<u8> = Vec::new();
    probe
        .try_reserve_exact(bytes as usize)
        .map_err(|e| e.to_string())
}

/// Stages estimated to take longer than this (s) are announced on stderr.
const SLOW_STAGE_S: f64 = 5.0;

/// Smallest number of FFT bins across the lowest band (as the band analysis pads).
const BINS_PER_LOWEST_BAND: f64 = 8.0;

/// Bandwidth of a one-third-octave band relative to its exact centre, 10^(1/20) - 10^(-1/20).
const RELATIVE_BANDWIDTH: f64 = 0.230_768_7;

/// Limits of the work a scenario may ask for (the `[limits]` section; docs/scenario.md, "Size limits").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsConfig {
    /// Largest estimated number of track DOFs (the dense modal decomposition is O(n^3) in
    /// time and 8 n^2 bytes per matrix): 12,000 takes ~2 min and at most ~7 GB.
    pub max_track_dofs: usize,
    /// Largest number of time steps of a run (Hertz ~10 us per step, non-Hertz ~130 us):
    /// 1e7 steps take ~2 min with the Hertz model and ~20 min with the non-Hertz one.
    pub max_time_steps: usize,
    /// Largest FFT length of the band analysis (2^25: 0.8 GB of buffers).
    pub max_fft_length: usize,
    /// Largest estimated number of elements of the non-Hertz potential contact area at the
    /// static load (the default grid has ~800; a solve costs about 0.15 us per element and CG
    /// iteration, so 250,000 make a run of ~1e4 steps last tens of minutes).
    pub max_contact_elements: usize,
    /// Largest number of samples of the running line around the wheel (the Hertz input's
    /// curvature processing and mattress filter, cost ~ samples^2: ~1 min at 400,000).
    pub max_line_samples: usize,
    /// Largest estimated memory in GB (1e9 bytes) of any one stage.
    pub max_memory_gb: f64,
}

impl Default for LimitsConfig {
    fn default() -> Self {
        Self {
            max_track_dofs: 12_000,
            max_time_steps: 10_000_000,
            max_fft_length: 1 << 25,
            max_contact_elements: 250_000,
            max_line_samples: 400_000,
            max_memory_gb: 8.0,
        }
    }
}

impl LimitsConfig {
    pub(crate) fn validate(&self) -> Validation {
        for (key, v) in [
            ("limits.max_track_dofs", self.max_track_dofs),
            ("limits.max_time_steps", self.max_time_steps),
            ("limits.max_fft_length", self.max_fft_length),
            ("limits.max_contact_elements", self.max_contact_elements),
            ("limits.max_line_samples", self.max_line_samples),
        ] {
            if v == 0 {
                return Err(ScenarioError::invalid(key, v, "at least 1"));
            }
        }
        super::positive("limits.max_memory_gb", self.max_memory_gb)
    }
}

/// Refuse `estimate` above `limit`: the error names the keys that set it.
fn refuse_above(
    what: &str,
    estimate: f64,
    from: String,
    limit: f64,
    limit_key: &str,
) -> Validation {
    if estimate.is_finite() && estimate <= limit {
        return Ok(());
    }
    Err(ScenarioError::TooLarge {
        what: what.to_string(),
        estimate,
        from,
        limit,
        limit_key: limit_key.to_string(),
    })
}

impl Scenario {
    /// Estimated number of track DOFs (module documentation; a few per cent above the mesh).
    pub fn track_dofs_estimate(&self) -> f64 {
        let m = &self.mesh;
        let half_track = 0.5 * m.bays as f64 * self.support.sleeper_spacing_m;
        let fine = m.fine_zone_half_length_m.min(half_track);
        let pad_nodes = if self.support.pad_width_m > 0.0 {
            2.0
        } else {
            1.0
        };
        let nodes = 2.0 * fine / m.element_length_m
            + 2.0 * (half_track - fine) / m.coarse_element_length_m
            + pad_nodes * m.bays as f64
            + 1.0;
        2.0 * nodes + m.bays as f64
    }

    /// Number of time steps of a run (as [`crate::kinematics::RunLayout`]).
    pub fn time_steps_estimate(&self) -> f64 {
        let c = 2.0 * std::f64::consts::PI * self.vehicle.wheel_radius_m;
        let length = self.simulation.revolutions * c + self.simulation.run_in_m;
        (length / (self.vehicle.speed_m_s * self.simulation.time_step_s)).ceil()
    }

    /// FFT length of the band analysis (module documentation).
    pub fn fft_length_estimate(&self) -> f64 {
        let c = 2.0 * std::f64::consts::PI * self.vehicle.wheel_radius_m;
        let h = self.simulation.time_step_s;
        let window_samples = self.simulation.revolutions * c / (self.vehicle.speed_m_s * h);
        let lowest_centre =
            1000.0 * 10f64.powf((10.0 * (self.signal.band_min_hz / 1000.0).log10()).round() / 10.0);
        let bin_hz = RELATIVE_BANDWIDTH * lowest_centre / BINS_PER_LOWEST_BAND;
        window_samples.max(1.0 / (h * bin_hz)).ceil()
    }

    /// Number of samples of the running line around the wheel.
    pub fn line_samples_estimate(&self) -> f64 {
        let c = 2.0 * std::f64::consts::PI * self.vehicle.wheel_radius_m;
        (c / self.wheel_surface.line_spacing_m).ceil()
    }

    fn memory_limit_bytes(&self) -> f64 {
        self.limits.max_memory_gb * 1e9
    }

    /// Refuse a track whose modal decomposition would not fit (DOFs, dense memory).
    pub fn check_track_size(&self) -> Validation {
        let dofs = self.track_dofs_estimate();
        let keys = || {
            format!(
                "mesh.element_length_m = {}, mesh.fine_zone_half_length_m = {}, \
                 mesh.coarse_element_length_m = {}, mesh.bays = {}",
                self.mesh.element_length_m,
                self.mesh.fine_zone_half_length_m,
                self.mesh.coarse_element_length_m,
                self.mesh.bays
            )
        };
        refuse_above(
            "track DOFs",
            dofs,
            keys(),
            self.limits.max_track_dofs as f64,
            "max_track_dofs",
        )?;
        refuse_above(
            "bytes for the dense modal decomposition",
            DENSE_COPIES * 8.0 * dofs * dofs,
            keys(),
            self.memory_limit_bytes(),
            "max_memory_gb",
        )
    }

    /// Refuse a running line (Hertz input, geometry) with too many samples.
    pub fn check_geometry_size(&self) -> Validation {
        refuse_above(
            "samples of the running line",
            self.line_samples_estimate(),
            format!(
                "vehicle.wheel_radius_m = {} and wheel_surface.line_spacing_m = {}",
                self.vehicle.wheel_radius_m, self.wheel_surface.line_spacing_m
            ),
            self.limits.max_line_samples as f64,
            "max_line_samples",
        )
    }

    /// Refuse a time-domain run that cannot fit: the track, the geometry, the number of time
    /// steps, the histories' memory and the FFT of the band analysis.
    pub fn check_run_size(&self) -> Validation {
        self.check_track_size()?;
        self.check_geometry_size()?;
        let steps = self.time_steps_estimate();
        let step_keys = || {
            format!(
                "vehicle.speed_m_s = {}, simulation.time_step_s = {}, simulation.revolutions = {} \
                 and simulation.run_in_m = {}",
                self.vehicle.speed_m_s,
                self.simulation.time_step_s,
                self.simulation.revolutions,
                self.simulation.run_in_m
            )
        };
        refuse_above(
            "time steps",
            steps,
            step_keys(),
            self.limits.max_time_steps as f64,
            "max_time_steps",
        )?;
        refuse_above(
            "bytes for the time histories of two models",
            2.0 * HISTORY_F64_PER_STEP * 8.0 * steps,
            step_keys(),
            self.memory_limit_bytes(),
            "max_memory_gb",
        )?;
        let fft = self.fft_length_estimate();
        let fft_keys = || {
            format!(
                "signal.band_min_hz = {}, simulation.time_step_s = {} and the window of \
                 simulation.revolutions = {}",
                self.signal.band_min_hz, self.simulation.time_step_s, self.simulation.revolutions
            )
        };
        refuse_above(
            "FFT length of the band analysis",
            fft,
            fft_keys(),
            self.limits.max_fft_length as f64,
            "max_fft_length",
        )?;
        refuse_above(
            "bytes for the FFT of the band analysis",
            3.0 * 8.0 * fft,
            fft_keys(),
            self.memory_limit_bytes(),
            "max_memory_gb",
        )?;
        self.probe_run_memory(steps, fft)
    }

    /// Refuse a run whose large buffers, alive together, cannot be allocated on this machine
    /// now although they are within the limits (e.g. with the limits raised): one probe
    /// allocation of their total, released at once (address space only, no page touched), so
    /// that the run is refused with the sizes and keys instead of aborting in an FFT plan
    /// (whose allocations cannot fail gracefully) or a history mid-run. The buffers: the
    /// histories of two models, the rail roughness profile ([`ROUGHNESS_F64_PER_SAMPLE`] per
    /// sample, one sample per step) and the band analysis' FFT (3 f64 per point).
    fn probe_run_memory(&self, steps: f64, fft: f64) -> Validation {
        let histories = 2.0 * HISTORY_F64_PER_STEP * 8.0 * steps;
        let roughness = ROUGHNESS_F64_PER_SAMPLE * 8.0 * steps;
        let fft_bytes = 3.0 * 8.0 * fft;
        let total = histories + roughness + fft_bytes;
        let cause = match probe_allocation(total) {
            Ok(()) => return Ok(()),
            Err(cause) => cause,
        };
        Err(ScenarioError::OutOfMemory {
            what: format!(
                "the run's large buffers ({histories:.3e} for the time histories of two models \
                 of {steps:.3e} steps, {roughness:.3e} for the rail roughness profile, \
                 {fft_bytes:.3e} for the FFT of length {fft:.3e})"
            ),
            bytes: total,
            from: format!(
                "vehicle.speed_m_s = {}, simulation.time_step_s = {}, simulation.revolutions = \
                 {}, simulation.run_in_m = {} and signal.band_min_hz = {}; the steps and the \
                 FFT length are within limits.max_time_steps = {} and limits.max_fft_length = {}, \
                 the bytes within limits.max_memory_gb = {}",
                self.vehicle.speed_m_s,
                self.simulation.time_step_s,
                self.simulation.revolutions,
                self.simulation.run_in_m,
                self.signal.band_min_hz,
                self.limits.max_time_steps,
                self.limits.max_fft_length,
                self.limits.max_memory_gb
            ),
            cause,
        })
    }

    /// Notes for stderr on the stages this scenario makes slow (estimated over a few seconds
    /// on the 2-core VM: the geometry ~ 0.05 s (n_s / 11,562)^2, a cold modal decomposition
    /// ~ 0.6 s (n / 2110)^3), printed before them so that a long stage is announced with its
    /// expected duration rather than silent.
    pub fn slow_stage_notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        let samples = self.line_samples_estimate();
        let geometry_s = 0.05 * (samples / 11_562.0).powi(2);
        if geometry_s > SLOW_STAGE_S {
            notes.push(format!(
                "geometry: {samples:.0} samples of the running line \
                 (wheel_surface.line_spacing_m = {}), estimated ~{geometry_s:.0} s",
                self.wheel_surface.line_spacing_m
            ));
        }
        let dofs = self.track_dofs_estimate();
        let modes_s = 0.6 * (dofs / 2110.0).powi(3);
        if modes_s > SLOW_STAGE_S {
            notes.push(format!(
                "modal basis: ~{dofs:.0} track DOFs, estimated ~{modes_s:.0} s when not cached"
            ));
        }
        notes
    }

    /// Refuse a non-Hertz grid whose potential contact area at the static load (Hertz
    /// semi-axes `semi_axis_x_m` along the rail, `semi_axis_y_m` across) has too many
    /// elements; returns the estimate.
    pub fn check_contact_size(
        &self,
        semi_axis_x_m: f64,
        semi_axis_y_m: f64,
    ) -> Result<f64, ScenarioError> {
        let n = &self.contact.nonhertz;
        let box_side = |semi: f64, element: f64| 2.0 * std::f64::consts::SQRT_2 * semi / element;
        let elements = (box_side(semi_axis_x_m, n.element_length_m) + 4.0)
            * (box_side(semi_axis_y_m, n.element_width_m) + 4.0);
        refuse_above(
            "elements of the non-Hertz contact area at the static load",
            elements,
            format!(
                "contact.nonhertz.element_length_m = {} and element_width_m = {} (Hertz \
                 semi-axes {:.3} x {:.3} mm)",
                n.element_length_m,
                n.element_width_m,
                semi_axis_x_m * 1e3,
                semi_axis_y_m * 1e3
            ),
            self.limits.max_contact_elements as f64,
            "max_contact_elements",
        )?;
        Ok(elements)
    }
}
