//! Static checks of the assembled track: the bubble correction for a load between nodes and
//! the end conditions.

use railimpact::Scenario;
use railimpact::scenario::EndCondition;
use railimpact::simulation::track_spec;
use railimpact::track::{TrackModel, receptance_direct};

/// A unit load at x = 0 on two meshes: with 15 mm fine elements x = 0 is a node (34 equal
/// elements between the central pads), with 15.5 mm it is the midpoint of an element (33
/// elements). Nodal interpolation alone misses the element's own bending/shear flexibility
/// (here 0.14 % of the deflection); adding the clamped-element bubble flexibility restores the
/// node-load value. The two meshes differ only in the free spans (the pads keep 10 elements
/// each), where the Friedman–Kosmatka elements are exact, so the agreement is to round-off:
/// asserted 1e-9, measured 5e-13.
#[test]
fn bubble_flexibility_makes_between_node_load_exact() {
    let mut s = Scenario::default();
    let on_node = TrackModel::new(&track_spec(&s)).expect("track");
    assert!(on_node.node_x_m().iter().any(|&x| x.abs() < 1e-12));
    let w_node = on_node.static_flexibility_m_per_n(0.0, 0.0);
    assert!(on_node.bubble_flexibility_m_per_n(0.0).abs() < 1e-25);
    s.mesh.element_length_m = 0.0155;
    let between = TrackModel::new(&track_spec(&s)).expect("track");
    let x = between.node_x_m();
    let e = x.partition_point(|&v| v < 0.0);
    assert!(
        (x[e] + x[e - 1]).abs() < 1e-12,
        "x = 0 is an element midpoint"
    );
    let nodal = between.static_flexibility_m_per_n(0.0, 0.0);
    let bubble = between.bubble_flexibility_m_per_n(0.0);
    let err_nodal = (nodal / w_node - 1.0).abs();
    let err_bubble = ((nodal + bubble) / w_node - 1.0).abs();
    eprintln!("load between nodes: nodal {err_nodal:.2e}, with the bubble {err_bubble:.1e}");
    assert!(
        err_nodal > 1e-3,
        "nodal interpolation error {err_nodal:.2e}"
    );
    assert!(err_bubble < 1e-9, "with bubble {err_bubble:.2e}");
}

/// Far from the rail ends (with the absorbing zones) the end condition does not matter: the
/// centre receptance of pinned and clamped tracks equals the free one within 1e-6 at 100 Hz
/// and 1 kHz; at a fixed end the rail deflection is zero by construction.
#[test]
fn end_conditions_are_local() {
    let mut s = Scenario::default();
    let freqs = [100.0, 1000.0];
    let free = receptance_direct(
        &TrackModel::new(&track_spec(&s)).expect("track"),
        0.0,
        &freqs,
    )
    .expect("free");
    for end in [EndCondition::Pinned, EndCondition::Clamped] {
        s.mesh.end_condition = end;
        let t = TrackModel::new(&track_spec(&s)).expect("track");
        let r = receptance_direct(&t, 0.0, &freqs).expect("receptance");
        for i in 0..2 {
            assert!(
                (r[i] - free[i]).norm() < 1e-6 * free[i].norm(),
                "{end:?} at {} Hz",
                freqs[i]
            );
        }
        let x_end = *t.node_x_m().last().expect("nodes");
        let p = t.rail_point(x_end);
        assert!(p.weights.iter().all(|w| w.abs() < 1e-12), "{:?}", p.weights);
        assert!(t.static_flexibility_m_per_n(x_end, 0.0).abs() < 1e-22);
    }
}
