//! `railimpact contact`: files, exact CSV header, Hertz rows obey F = C_H delta^1.5, and the
//! non-Hertz rows of the smooth default wheel agree with them.

use railimpact::Scenario;
use railimpact::app::contact_cmd::{ContactModel, ContactOptions, run};
use railimpact::contact::HertzContact;

#[test]
fn contact_command_writes_curve_and_pressure() {
    let dir = tempfile::tempdir().unwrap();
    let written = run(&ContactOptions {
        scenario: None,
        out: dir.path().to_path_buf(),
        model: ContactModel::Both,
        approach_um: "0,25,50".to_string(),
        wheel_angle_rad: 0.0,
        element_mm: None,
    })
    .unwrap();
    assert_eq!(written.len(), 3);
    for name in ["contact_curve.csv", "pressure.csv", "pressure.png"] {
        assert!(dir.path().join(name).is_file(), "{name}");
    }
    let text = std::fs::read_to_string(dir.path().join("contact_curve.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "model,approach_m,force_n,contact_area_m2,max_pressure_pa,x_min_m,x_max_m,y_max_m,elements,iterations,solve_ms"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 6);
    let hertz = HertzContact::from_scenario(&Scenario::default()).unwrap();
    let num = |r: &Vec<String>, k: usize| r[k].parse::<f64>().unwrap();
    for k in 0..3 {
        let (h, n) = (&rows[k], &rows[k + 3]);
        assert_eq!((h[0].as_str(), n[0].as_str()), ("hertz", "nonhertz"));
        let delta = num(h, 1);
        let f_h = num(h, 2);
        assert!((f_h - hertz.force_n(delta)).abs() <= 1e-8 * f_h.max(1.0));
        // Default 0.5 mm elements: 10 x 7.4 elements per semi-axis at 50 um; the grid study
        // (tests/contact_nonhertz.rs) gives < 0.1 % at 7 per semi-axis: allow 0.5 %.
        let f_n = num(n, 2);
        if delta > 0.0 {
            assert!((f_n - f_h).abs() < 5e-3 * f_h, "{f_n} vs {f_h}");
        } else {
            assert_eq!(f_n, 0.0);
        }
    }
}

#[test]
fn bad_approach_list_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let err = run(&ContactOptions {
        scenario: None,
        out: dir.path().to_path_buf(),
        model: ContactModel::Hertz,
        approach_um: "10:5:1".to_string(),
        wheel_angle_rad: 0.0,
        element_mm: None,
    })
    .unwrap_err();
    assert!(err.to_string().contains("--approach-um"), "{err}");
}
