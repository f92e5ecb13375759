use railimpact::Scenario;
use railimpact::track::*;
use std::time::Instant;

#[test]
#[ignore]
fn probe() {
    let s = Scenario::default();
    let t = Instant::now();
    let track = TrackModel::from_scenario(&s).unwrap();
    println!(
        "assembly {:?} n_dof {} nodes {}",
        t.elapsed(),
        track.n_dof(),
        track.node_x_m().len()
    );
    let boef = analytic::boef_static_flexibility_m_per_n(&s.rail, &s.support);
    let mid = track.static_flexibility_m_per_n(0.0, 0.0) + track.bubble_flexibility_m_per_n(0.0);
    let sl = track.static_flexibility_m_per_n(0.33, 0.33);
    println!("static mid {mid:e} sleeper {sl:e} boef {boef:e}");
    let freqs: Vec<f64> = (0..400)
        .map(|i| 50.0 * (100.0f64).powf(i as f64 / 399.0))
        .collect();
    let t = Instant::now();
    let r = receptance_direct_multi(&track, &[0.0, 0.33], &freqs).unwrap();
    println!("sweep {:?}", t.elapsed());
    for (i, f) in freqs.iter().enumerate().step_by(20) {
        let c = analytic::continuous_track_receptance(&s.rail, &s.support, *f);
        println!(
            "{f:8.1} mid {:.3e} sl {:.3e} cont {:.3e}",
            r[i][0].norm(),
            r[i][1].norm(),
            c.norm()
        );
    }
    let t = Instant::now();
    let mb = ModalBasis::compute(&track, &s.modes).unwrap();
    println!("modal {:?} modes {}", t.elapsed(), mb.n_modes());
    for f in [100.0, 500.0, 1000.0, 3000.0] {
        let a = mb.receptance(&track, 0.0, 0.0, f);
        let b = receptance_direct(&track, 0.0, &[f]).unwrap()[0];
        println!("{f} modal {a} direct {b}");
    }
}
