//! The modal time loop on the FE track against direct Newmark integration of the same FE
//! equations (no modes), with a Hertz spring over a rounded dip.

use railimpact::Scenario;
use railimpact::interaction::contact_law::ContactLaw;
use railimpact::interaction::coupling::LawPoint;
use railimpact::interaction::{
    InteractionError, RunLayout, TrackPath, Wheel, modal_loop, modal_track, newmark,
};
use railimpact::track::{ModalBasis, TrackModel};
use std::time::Instant;

const C_H: f64 = 9.41e10;

/// Hertz spring over a rounded dip 0.3 mm deep and 40 mm long at arc 1.0 m.
struct Dip {
    gap_m: f64,
}

impl ContactLaw for Dip {
    fn name(&self) -> &'static str {
        "hertz"
    }
    fn set_wheel_arc(&mut self, s: f64) -> Result<(), InteractionError> {
        let u = s - 1.0;
        self.gap_m = if u.abs() < 0.02 {
            0.15e-3 * (1.0 + (2.0 * std::f64::consts::PI * u / 0.04).cos())
        } else {
            0.0
        };
        Ok(())
    }
    fn evaluate(&mut self, approach_m: f64) -> Result<LawPoint, InteractionError> {
        let d = approach_m - self.gap_m;
        Ok(if d > 0.0 {
            LawPoint {
                force_n: C_H * d.powf(1.5),
                stiffness_n_per_m: 1.5 * C_H * d.sqrt(),
            }
        } else {
            LawPoint {
                force_n: 0.0,
                stiffness_n_per_m: 0.0,
            }
        })
    }
}

#[test]
fn modal_and_newmark_agree_on_fe_track() {
    let mut s = Scenario::default();
    s.simulation.revolutions = 0.4;
    s.simulation.run_in_m = 0.3;
    let t = Instant::now();
    let track = TrackModel::from_scenario(&s).unwrap();
    let t_track = t.elapsed();
    let t = Instant::now();
    let basis = ModalBasis::compute(&track, &s.modes).unwrap();
    let t_modes = t.elapsed();
    let layout = RunLayout::new(&s, 1.0);
    let wheel = Wheel {
        mass_kg: s.vehicle.wheel_mass_kg,
        static_load_n: s.vehicle.static_load_n,
    };
    let t = Instant::now();
    let modal = modal_track(&basis);
    let path = TrackPath::new(
        &track,
        &basis,
        layout.start_x_m - 0.1,
        layout.window_end_x_m + 0.1,
    );
    let t_path = t.elapsed();
    let t = Instant::now();
    let hm = modal_loop::simulate(
        &modal,
        &path,
        wheel,
        &layout,
        0.0,
        &mut Dip { gap_m: 0.0 },
        &mut |_| {},
    )
    .unwrap();
    let t_modal = t.elapsed();
    let t = Instant::now();
    let hn = newmark::simulate(&track, wheel, &layout, 0.0, &mut Dip { gap_m: 0.0 }).unwrap();
    let t_newmark = t.elapsed();
    eprintln!(
        "dofs {} modes {} (stored {}), track {t_track:?}, modes {t_modes:?}, path {t_path:?}, modal {t_modal:?} ({} steps), newmark {t_newmark:?}",
        track.n_dof(),
        basis.n_modes(),
        modal.n_modes(),
        layout.steps
    );
    let peak = hn.contact_force_n.iter().cloned().fold(0.0, f64::max);
    let worst = hm
        .contact_force_n
        .iter()
        .zip(&hn.contact_force_n)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let peak_m = hm.contact_force_n.iter().cloned().fold(0.0, f64::max);
    eprintln!("peak newmark {peak} modal {peak_m} worst diff {worst}");
    assert!(
        peak > 1.3 * s.vehicle.static_load_n,
        "the dip must cause an impact"
    );
    assert!(
        worst < 0.01 * peak,
        "modal vs Newmark: worst difference {worst} N, peak {peak} N"
    );
}
