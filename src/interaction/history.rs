//! Post-processing of a run's histories.

use super::modal_loop::History;
use super::wheel::Wheel;

/// Contact force from the wheel's motion (paper eq. 14): F_c = F0 - M_w u_w'' while in
/// contact, 0 otherwise, with u_w'' taken as the second central difference of the recorded
/// wheel displacement. It is an independent reading of the force: with the force linear over
/// each step the difference equals the weighted mean (F_(n-1) + 4 F_n + F_(n+1)) / 6 of the
/// contact-law force, so the two agree to O(h^2 F''). The first and last samples (no central
/// difference) are NaN.
pub fn eq14_force_n(wheel: &Wheel, hist: &History, time_step_s: f64) -> Vec<f64> {
    let u = &hist.wheel_displacement_m;
    let h2 = time_step_s * time_step_s;
    (0..u.len())
        .map(|n| {
            if n == 0 || n + 1 == u.len() {
                return f64::NAN;
            }
            if hist.contact_force_n[n] <= 0.0 {
                return 0.0;
            }
            let acc = (u[n + 1] - 2.0 * u[n] + u[n - 1]) / h2;
            wheel.static_load_n - wheel.mass_kg * acc
        })
        .collect()
}
