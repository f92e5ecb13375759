//! Non-Hertzian contact: reproduces Hertz on smooth bodies, the two solvers agree on the same
//! grid, force- and approach-prescribed solves are inverse, the PCA grows to hold a long
//! patch.

use railimpact::contact::SolverKind;
use railimpact::contact::cg_fft::IterativeSettings;
use railimpact::contact::{
    ContactSolution, DEFAULT_KINK_RATIO_LIMIT, HertzContact, Material, NonHertzSolver,
    PrincipalRadii, SearchWindow, first_touch,
};
use railimpact::geometry::{ContactGeometry, RotatedWheel};

const R_WHEEL: f64 = 0.46;
const R_CROWN: f64 = 0.30;

fn steel() -> Material {
    Material::new(210.0e9, 0.3).unwrap()
}

fn hertz() -> HertzContact {
    let radii = PrincipalRadii {
        wheel_rolling_m: R_WHEEL,
        wheel_transverse_m: f64::INFINITY,
        rail_longitudinal_m: f64::INFINITY,
        rail_transverse_m: R_CROWN,
    };
    HertzContact::new(&radii, &steel(), &steel()).unwrap()
}

fn solver(dx: f64, dy: f64, kind: SolverKind) -> NonHertzSolver {
    NonHertzSolver::new(
        dx,
        dy,
        &steel(),
        &steel(),
        kind,
        IterativeSettings {
            tolerance: 1e-10,
            max_iterations: 2000,
        },
        SearchWindow {
            half_length_m: 0.04,
            half_width_m: 0.015,
        },
    )
    .unwrap()
}

/// The Hertzian (quadratic) profile difference of wheel and crowned rail.
fn quadratic(x: f64, y: f64) -> f64 {
    x * x / (2.0 * R_WHEEL) + y * y / (2.0 * R_CROWN)
}

/// Fresh flat of chord 50 mm rotated by phi from "flat centre at the bottom" (the rotated
/// fresh flat of docs/physics.md, section 3.5: phi > 0 puts the flat centre at polar angle phi towards +x), on the
/// crowned rail (exact circle, as the geometry module).
fn fresh_flat(phi: f64) -> impl Fn(f64, f64) -> f64 {
    let theta0 = (0.025 / R_WHEEL).asin();
    move |x: f64, y: f64| {
        let circle = R_WHEEL - (R_WHEEL * R_WHEEL - x * x).sqrt();
        let chord = R_WHEEL - R_WHEEL * theta0.cos() / phi.cos() + x * phi.tan();
        circle.max(chord) + R_CROWN - (R_CROWN * R_CROWN - y * y).sqrt()
    }
}

/// A profile difference h(x, y) in m.
type Shape = Box<dyn Fn(f64, f64) -> f64>;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Assert |a - b| / |b| < tol, naming the case.
fn assert_rel(what: &str, a: f64, b: f64, tol: f64) {
    assert!(
        rel(a, b) < tol,
        "{what}: {a} vs {b} (relative {:e})",
        rel(a, b)
    );
}

/// At the Hertz approach for 33 kN the non-Hertz force is within 0.5 % of the Hertz force
/// with >= 10 elements per semi-axis (measured: 3e-4 and below; the force error is already
/// small and not monotonic, the centre-sampled gap alternates in sign); peak pressure and
/// contact area converge monotonically as the grid is refined, the peak pressure to 0.2 %
/// and the area (counted in whole loaded elements) to 4 % at >= 10 elements per semi-axis.
#[test]
fn smooth_bodies_reproduce_hertz_with_grid_convergence() {
    let hz = hertz();
    let f = 33.0e3;
    let delta = hz.approach_m(f);
    let (a, b) = hz.semi_axes_m(f);
    let (mut last_p, mut last_area) = (f64::INFINITY, f64::INFINITY);
    for n_per_semi_axis in [4.0, 7.0, 10.0, 14.0] {
        let (dx, dy) = (a / n_per_semi_axis, b / n_per_semi_axis);
        let mut s = solver(dx, dy, SolverKind::Cg);
        let sol = s.solve_approach(&quadratic, delta).unwrap();
        let err = rel(sol.force_n, f);
        let err_p = rel(sol.max_pressure_pa, hz.peak_pressure_pa(f));
        let err_area = rel(sol.area_m2, hz.area_m2(f));
        eprintln!(
            "{n_per_semi_axis} el/semi-axis: F {:.2} N (err {err:.2e}), p_max {:.4e} ({err_p:.2e}), area {:.4e} ({err_area:.2e}), {} elements, {} it",
            sol.force_n, sol.max_pressure_pa, sol.area_m2, sol.elements, sol.iterations
        );
        assert!(
            err_p < last_p && err_area < last_area,
            "no grid convergence"
        );
        (last_p, last_area) = (err_p, err_area);
        if n_per_semi_axis >= 10.0 {
            assert!(err < 5e-3, "force error {err}");
            assert!(err_p < 2e-3, "peak pressure error {err_p}");
            assert!(err_area < 0.04, "area error {err_area}");
            assert!((sol.x_max_m - a).abs() < 1.5 * dx && (sol.y_max_m - b).abs() < 1.5 * dy);
        }
    }
}

/// The active-set and the CG-FFT solver agree to 1e-6 in force on the same grid (same PCA)
/// for the smooth wheel and a fresh 50 mm flat at several angles: horizontal (long line-like
/// patch), half-way, its edge at the bottom (short patch), and rotated past the edge.
#[test]
fn two_solvers_agree_on_the_same_grid() {
    let theta0 = (0.025 / R_WHEEL).asin();
    let cases: Vec<(String, Shape, f64, f64)> = vec![
        ("smooth".into(), Box::new(quadratic), 0.4e-3, 50e-6),
        ("flat 0".into(), Box::new(fresh_flat(0.0)), 1.0e-3, 12e-6),
        (
            "flat theta0/2".into(),
            Box::new(fresh_flat(0.5 * theta0)),
            0.5e-3,
            30e-6,
        ),
        (
            "flat edge".into(),
            Box::new(fresh_flat(theta0)),
            0.5e-3,
            30e-6,
        ),
        (
            "flat 1.5 theta0".into(),
            Box::new(fresh_flat(1.5 * theta0)),
            0.5e-3,
            40e-6,
        ),
    ];
    for (name, h, dx, pen) in &cases {
        let mut cg = solver(*dx, 0.5e-3, SolverKind::Cg);
        let mut direct = solver(*dx, 0.5e-3, SolverKind::ActiveSet);
        // Approach measured from first touch: min h by a fine scan.
        let h_min = (0..=8000)
            .map(|k| h(-0.04 + 1e-5 * k as f64, 0.0))
            .fold(f64::INFINITY, f64::min);
        let delta = h_min + pen;
        let a = cg.solve_approach(&h.as_ref(), delta).unwrap();
        let b = direct.solve_approach(&h.as_ref(), delta).unwrap();
        eprintln!(
            "{name}: CG {:.6} N ({} it), active set {:.6} N ({} passes), {} elements, x {:.1}..{:.1} mm",
            a.force_n,
            a.iterations,
            b.force_n,
            b.iterations,
            a.elements,
            a.x_min_m * 1e3,
            a.x_max_m * 1e3
        );
        assert_eq!(a.elements, b.elements, "{name}: different grids");
        assert_rel(name, a.force_n, b.force_n, 1e-6);
        assert_eq!(a.area_m2, b.area_m2, "{name}");
    }
}

/// A horizontal 50 mm flat pressed 20 um beyond first touch: the patch spans the flat's
/// length (the PCA grew from the minimum to hold it).
#[test]
fn pca_grows_to_hold_a_long_patch() {
    let h = fresh_flat(0.0);
    let depth = R_WHEEL - (R_WHEEL * R_WHEEL - 0.025f64.powi(2)).sqrt();
    let mut s = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let sol = s.solve_approach(&h, depth + 20e-6).unwrap();
    assert!(sol.x_max_m - sol.x_min_m > 0.048, "{sol:?}");
    assert!(sol.x_max_m - sol.x_min_m < 0.06, "{sol:?}");
    assert!(sol.force_n > 0.0);
}

/// Force-prescribed and approach-prescribed solves are inverse to each other (1e-7 relative:
/// both converge to 1e-10 in the residual).
#[test]
fn force_and_approach_solves_are_inverse() {
    let theta0 = (0.025 / R_WHEEL).asin();
    let shapes: Vec<Shape> = vec![Box::new(quadratic), Box::new(fresh_flat(0.7 * theta0))];
    for h in &shapes {
        let mut s = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
        for f in [5.0e3, 33.0e3, 90.0e3] {
            s.reset_warm_start();
            let by_force = s.solve_force(&h.as_ref(), f).unwrap();
            assert!(rel(by_force.force_n, f) < 1e-9);
            s.reset_warm_start();
            let by_approach = s.solve_approach(&h.as_ref(), by_force.approach_m).unwrap();
            assert_rel(
                &format!("approach solve for {f} N"),
                by_approach.force_n,
                f,
                1e-7,
            );
        }
    }
}

/// Below first touch the force is zero without error; warm-started solves along a smooth
/// approach history equal cold solves.
#[test]
fn zero_force_below_touch_and_warm_equals_cold() {
    let mut s = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let sol = s.solve_approach(&quadratic, -1e-6).unwrap();
    assert_eq!(sol.force_n, 0.0);
    let mut cold = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    for k in 1..=20 {
        let delta = 3e-6 * k as f64;
        let warm = s.solve_approach(&quadratic, delta).unwrap();
        cold.reset_warm_start();
        let c = cold.solve_approach(&quadratic, delta).unwrap();
        assert_rel(&format!("{k}"), warm.force_n, c.force_n, 1e-8);
    }
}

/// The scalar coupling iteration's pattern (a law closed by approach-prescribed solves): a
/// second solve on the same h at an approach 1e-4 larger starts from the previous pressure
/// and its known displacement A p (no FFT product before the first iteration) and equals a
/// cold solve to 1e-8 (both converge to a 1e-10 residual); being a small correction it needs
/// fewer CG iterations than a cold solve (measured 5 against 18 at tolerance 1e-10, the
/// correction being 1e-4 of the gap scale).
#[test]
fn repeated_solve_on_the_same_h_is_cheap_and_equals_cold() {
    let delta = hertz().approach_m(33.0e3);
    let mut warm = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let mut cold = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let first = warm.solve_approach(&quadratic, delta).unwrap();
    let second = warm
        .solve_approach(&quadratic, delta * (1.0 + 1e-4))
        .unwrap();
    let reference = cold
        .solve_approach(&quadratic, delta * (1.0 + 1e-4))
        .unwrap();
    assert_rel(
        "second solve vs cold",
        second.force_n,
        reference.force_n,
        1e-8,
    );
    assert!(second.force_n > first.force_n);
    eprintln!(
        "repeated solve: {} iterations, cold {}",
        second.iterations, reference.iterations
    );
    assert!(
        2 * second.iterations < reference.iterations,
        "warm {} cold {} iterations",
        second.iterations,
        reference.iterations
    );
}

/// A rotating flat as in the time loop: the patch moves along x, changes from short to long
/// and back; warm-started solves (PCA and pressure of the previous angle) equal cold solves
/// to 1e-8 (both converge to a 1e-10 residual).
#[test]
fn warm_start_follows_a_rotating_flat() {
    let theta0 = (0.025 / R_WHEEL).asin();
    let mut warm = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let mut cold = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    for k in 0..=24 {
        let phi = theta0 * (1.5 - 3.0 * k as f64 / 24.0);
        let h = fresh_flat(phi);
        let h_min = (0..=8000)
            .map(|i| h(-0.04 + 1e-5 * i as f64, 0.0))
            .fold(f64::INFINITY, f64::min);
        let a = warm.solve_approach(&h, h_min + 40e-6).unwrap();
        cold.reset_warm_start();
        let b = cold.solve_approach(&h, h_min + 40e-6).unwrap();
        assert_rel(&format!("phi {phi}"), a.force_n, b.force_n, 1e-8);
        assert_eq!((a.x_min_m, a.x_max_m), (b.x_min_m, b.x_max_m));
    }
}

/// The tangent stiffness of a solution equals the central difference of the force over
/// +/- 0.01 um approach (0.1 %: the difference is O(step^2) and the active set does not
/// change over so small a step; measured 1e-6), and is close to Hertz's 3F / (2 delta)
/// (0.5 %, as the force itself at this grid; measured 5e-4).
#[test]
fn tangent_stiffness_matches_finite_difference_and_hertz() {
    let hz = hertz();
    let delta = hz.approach_m(33.0e3);
    let mut s = solver(0.35e-3, 0.35e-3, SolverKind::Cg);
    let base = s.solve_approach(&quadratic, delta).unwrap();
    let k = s.stiffness_n_per_m().unwrap();
    let step = 1e-8;
    let up = s.solve_approach(&quadratic, delta + step).unwrap().force_n;
    let down = s.solve_approach(&quadratic, delta - step).unwrap().force_n;
    let fd = (up - down) / (2.0 * step);
    eprintln!(
        "k {k:.5e}, finite difference {fd:.5e}, Hertz {:.5e}",
        hz.stiffness_n_per_m(33.0e3)
    );
    assert!(rel(k, fd) < 1e-3, "{k} vs {fd}");
    assert!(rel(k, hz.stiffness_n_per_m(base.force_n)) < 5e-3);
}

/// A prescribed force on the horizontal flat (cold start from the minimum: the PCA must grow
/// from one element to the 50 mm patch) gives the approach at which the approach-prescribed
/// solve returns that force (1e-7).
#[test]
fn force_prescribed_on_a_long_patch() {
    let h = fresh_flat(0.0);
    let mut s = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let t = std::time::Instant::now();
    let by_force = s.solve_force(&h, 33.0e3).unwrap();
    eprintln!(
        "force solve: {:.1} ms, {} iterations, {} elements, x {:.1}..{:.1} mm",
        t.elapsed().as_secs_f64() * 1e3,
        by_force.iterations,
        by_force.elements,
        by_force.x_min_m * 1e3,
        by_force.x_max_m * 1e3
    );
    assert!(by_force.x_max_m - by_force.x_min_m > 0.048);
    s.reset_warm_start();
    let by_approach = s.solve_approach(&h, by_force.approach_m).unwrap();
    assert_rel(
        "approach solve for 33 kN",
        by_approach.force_n,
        33.0e3,
        1e-7,
    );
}

/// The solver on the geometry module's wheel (`RotatedWheel` over
/// `ContactGeometry::with_fresh_flat`, the path of the `contact` command and the time loop)
/// gives the forces of the analytic rotated fresh flat (docs/physics.md, section 3.5) at the same rotation, over rotations
/// from the flat horizontal to past its edge, either sign. The wheel angle phi of
/// `RotatedWheel::from_flat_angle` is in the rolling sense, so the analytic formula's angle
/// is -phi. Tolerances: h agrees to < 1e-11 m (tests/geometry_profile.rs), so the first touch
/// agrees with the analytic R (1 - cos(theta0 - |phi|)) to the scan's 1e-10 m, and the force
/// (relative change ~ 1.5 dh / penetration = 1e-6 at 12 um) to 1e-5.
#[test]
fn rotated_wheel_adapter_gives_the_analytic_flat_forces() {
    let theta0 = (0.025 / R_WHEEL).asin();
    let geometry = ContactGeometry::with_fresh_flat(R_WHEEL, 0.05, 1.0, R_CROWN).unwrap();
    let window = SearchWindow {
        half_length_m: 0.04,
        half_width_m: 0.015,
    };
    for (phi, pen) in [
        (0.0, 12e-6),
        (0.5 * theta0, 30e-6),
        (-0.5 * theta0, 30e-6),
        (theta0, 30e-6),
        (-1.5 * theta0, 40e-6),
    ] {
        let wheel = RotatedWheel::from_flat_angle(&geometry, phi);
        let analytic = fresh_flat(-phi);
        let touch = R_WHEEL * (1.0 - (theta0 - phi.abs()).max(0.0).cos());
        let found = first_touch(&wheel, &window).unwrap();
        assert!(
            (found.h_m - touch).abs() < 1e-10,
            "phi {phi}: first touch {} vs {touch}",
            found.h_m
        );
        let mut s_geo = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
        let mut s_ana = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
        let a = s_geo.solve_approach(&wheel, touch + pen).unwrap();
        let b = s_ana.solve_approach(&analytic, touch + pen).unwrap();
        eprintln!(
            "phi {phi:.4}: adapter {:.6} N, analytic {:.6} N, x {:.2}..{:.2} mm",
            a.force_n,
            b.force_n,
            a.x_min_m * 1e3,
            a.x_max_m * 1e3
        );
        assert!(b.force_n > 0.0);
        assert_rel(&format!("phi {phi}"), a.force_n, b.force_n, 1e-5);
    }
}

/// A solve in series with a compliance c (one implicit time step) closes F = f(delta0 - c F):
/// its approach is delta0 - c F to rounding, an approach-prescribed solve there returns the
/// same force (1e-7: both converge to a 1e-10 residual), the active-set solver gives the
/// same force on the same grid (1e-6, as for prescribed approaches), c = 0 is the prescribed
/// approach, and the force falls as c grows.
#[test]
fn compliant_solve_closes_the_series_spring() {
    let theta0 = (0.025 / R_WHEEL).asin();
    let shapes: Vec<(&str, Shape)> = vec![
        ("smooth", Box::new(quadratic)),
        ("flat theta0/2", Box::new(fresh_flat(0.5 * theta0))),
        ("flat edge", Box::new(fresh_flat(theta0))),
    ];
    for (name, h) in &shapes {
        let h_min = (0..=8000)
            .map(|k| h(-0.04 + 1e-5 * k as f64, 0.0))
            .fold(f64::INFINITY, f64::min);
        let delta0 = h_min + 40e-6;
        let mut previous = f64::INFINITY;
        for c in [0.0, 1e-10, 1e-9] {
            let mut cg = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
            let mut direct = solver(0.5e-3, 0.5e-3, SolverKind::ActiveSet);
            let mut check = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
            let a = cg
                .solve_compliant(&h.as_ref(), delta0, c, delta0 - c * 33e3)
                .unwrap();
            let b = direct
                .solve_compliant(&h.as_ref(), delta0, c, delta0)
                .unwrap();
            let at = check.solve_approach(&h.as_ref(), a.approach_m).unwrap();
            eprintln!(
                "{name}, c = {c:e} m/N: F = {:.3} N ({} it), active set {:.3} N, approach solve {:.3} N",
                a.force_n, a.iterations, b.force_n, at.force_n
            );
            assert!(
                (a.approach_m - (delta0 - c * a.force_n)).abs() < 1e-15,
                "{name}: approach off the spring line"
            );
            let case = format!("{name}, c = {c:e}");
            assert_rel(&case, at.force_n, a.force_n, 1e-7);
            assert_rel(&(case.clone() + ", active set"), b.force_n, a.force_n, 1e-6);
            if c == 0.0 {
                let plain = check.solve_approach(&h.as_ref(), delta0).unwrap();
                assert_rel(
                    &(case + ", prescribed approach"),
                    plain.force_n,
                    a.force_n,
                    1e-7,
                );
            }
            assert!(a.force_n > 0.0 && a.force_n < previous, "{name} {c}");
            previous = a.force_n;
        }
    }
}

/// A free approach short of the rail gives no contact (and the approach itself).
#[test]
fn compliant_solve_without_contact() {
    let mut s = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let sol = s.solve_compliant(&quadratic, -1e-6, 1e-9, -2e-6).unwrap();
    assert_eq!(sol.force_n, 0.0);
    assert_eq!(sol.approach_m, -1e-6);
    assert!(s.solve_compliant(&quadratic, 1e-6, -1.0, 0.0).is_err());
}

/// At approach `delta` on the 0.5 mm grid: the smooth wheel's solution, then a solve on
/// `shape` warm-started from it, and a cold solve on `shape`.
fn after_the_hertz_patch(
    shape: &dyn Fn(f64, f64) -> f64,
    delta: f64,
) -> (ContactSolution, ContactSolution, ContactSolution) {
    let mut warm = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let smooth = warm.solve_approach(&quadratic, delta).unwrap();
    let warm_started = warm.solve_approach(&shape, delta).unwrap();
    let mut cold = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let cold_started = cold.solve_approach(&shape, delta).unwrap();
    (smooth, warm_started, cold_started)
}

/// A warm solve works on the previous loaded box plus a margin; an island of contact that
/// appears outside it (a 40 um dip 7.5 mm from the centre of a 33 kN Hertz patch whose
/// semi-axis is 5.25 mm: outside the loaded box plus its margin, +/-6.25 mm, inside the
/// previous interpenetration region, +/-8 mm) must be found by the gap check on the
/// region: the warm solve equals a cold one (1e-8: both converge to a 1e-10 residual) and its
/// patch reaches the dip.
#[test]
fn warm_solve_finds_a_contact_island_outside_the_loaded_box() {
    let delta = hertz().approach_m(33.0e3);
    let dip = |x: f64, y: f64| {
        let r2 = ((x - 7.5e-3).powi(2) + y * y) / (0.6e-3f64).powi(2);
        quadratic(x, y) - 40e-6 * (-r2).exp()
    };
    let (before, with_dip, reference) = after_the_hertz_patch(&dip, delta);
    assert!(before.x_max_m < 6.0e-3, "{before:?}");
    eprintln!(
        "island: warm {:.3} N x {:.2}..{:.2} mm, cold {:.3} N, without the dip {:.3} N",
        with_dip.force_n,
        with_dip.x_min_m * 1e3,
        with_dip.x_max_m * 1e3,
        reference.force_n,
        before.force_n
    );
    assert!(
        with_dip.x_max_m > 7.0e-3,
        "the island was missed: {with_dip:?}"
    );
    assert_rel("island", with_dip.force_n, reference.force_n, 1e-8);
    assert_eq!(
        (with_dip.x_min_m, with_dip.x_max_m, with_dip.area_m2),
        (reference.x_min_m, reference.x_max_m, reference.area_m2)
    );
}

/// The load can leave the previous loaded box entirely: the centre raised by 60 um (out of
/// contact) and two 90 um dips (radii 1 mm along x, 4 mm across) 7.5 mm either side, outside
/// the loaded box of the previous 33 kN patch (+/-6.25 mm). The warm solve, whichever boxes
/// it takes, must equal a cold one (1e-8) and the active-set solver.
#[test]
fn warm_solve_follows_the_load_out_of_the_loaded_box() {
    let delta = hertz().approach_m(33.0e3);
    let twin = |x: f64, y: f64| {
        let dip = |xc: f64| (-((x - xc) / 1.0e-3).powi(2) - (y / 4.0e-3).powi(2)).exp();
        quadratic(x, y) + 60e-6 - 90e-6 * (dip(-7.5e-3) + dip(7.5e-3))
    };
    let (_, moved, reference) = after_the_hertz_patch(&twin, delta);
    let mut direct = solver(0.5e-3, 0.5e-3, SolverKind::ActiveSet);
    let exact = direct.solve_approach(&twin, delta).unwrap();
    eprintln!(
        "twin dips: warm {:.3} N x {:.2}..{:.2} mm, cold {:.3} N, active set {:.3} N",
        moved.force_n,
        moved.x_min_m * 1e3,
        moved.x_max_m * 1e3,
        reference.force_n,
        exact.force_n
    );
    assert!(
        moved.x_min_m < -7.0e-3 && moved.x_max_m > 7.0e-3,
        "{moved:?}"
    );
    for other in [&reference, &exact] {
        assert_rel("twin dips", moved.force_n, other.force_n, 1e-8);
        assert_eq!(moved.area_m2, other.area_m2);
    }
}

/// A fresh 50 mm flat with its leading edge at the bottom (the wheel turned by theta0: a kink
/// of h, slope jump 0.054, across x), the profile shifted by f dx so that the kink sits at
/// twenty positions f = -0.5 .. 0.45 in a coarse element, five in each refined one (the time
/// loop passes through all of them).
///
/// Converged force, computed here independently of the refinement: the mean over four kink
/// positions f = 0, 1/4, 1/2, 3/4 of the uniform 0.0625 mm grid without refinement (the
/// kink error is periodic in f with a mean near zero: on that grid the four positions span
/// +-0.2 %, and their mean agrees with the same mean on a 0.03125 mm grid within 0.02 %).
///
/// Asserted at 20, 50 and 100 um of approach: with the default refinement (along x by
/// m = ceil(r / 0.2), at most 4, where a kink of ratio r = s dx / d is in contact) the largest
/// error over the kink positions is below 1 % on the 0.5 mm grid and 0.5 % on the 0.25 mm
/// grid (measured 0.79 / 0.33 / 0.21 % and 0.25 / 0.17 / 0.20 %), and below 0.5 % wherever
/// the factor is not capped (all but 20 um on 0.5 mm: r = 1.35 would take m = 7; the bound
/// of r <= 0.2 is 0.38-0.43 % over the kink positions, docs/numerics.md section 5.3). Without
/// refinement the 0.5 mm grid errs by about 4 % at 20 um (asserted > 3 %): the refinement, not
/// the reference, closes the gap.
#[test]
fn flat_edge_force_error_over_kink_positions() {
    let theta0 = (0.025 / R_WHEEL).asin();
    let force_limited = |dx: f64, f: f64, approach: f64, refinement: usize, limit: f64| {
        let base = fresh_flat(-theta0);
        let shift = f * dx;
        let h = move |x: f64, y: f64| base(x - shift, y);
        let mut s = solver(dx, dx, SolverKind::Cg);
        s.set_kink_refinement(refinement).unwrap();
        s.set_kink_ratio_limit(limit).unwrap();
        s.solve_approach(&h, approach).unwrap().force_n
    };
    let force = |dx: f64, f: f64, approach: f64, refinement: usize| {
        force_limited(dx, f, approach, refinement, DEFAULT_KINK_RATIO_LIMIT)
    };
    let positions: Vec<f64> = (0..20).map(|k| -0.5 + 0.05 * k as f64).collect();
    for (approach, measured_coarse, measured_fine) in [
        (20e-6, 0.0079, 0.0024),
        (50e-6, 0.0033, 0.0017),
        (100e-6, 0.0021, 0.0019),
    ] {
        let reference = [0.0, 0.25, 0.5, 0.75]
            .iter()
            .map(|&f| force(0.0625e-3, f, approach, 1))
            .sum::<f64>()
            / 4.0;
        let envelope = |dx: f64, refinement: usize| {
            positions
                .iter()
                .map(|&f| (force(dx, f, approach, refinement) / reference - 1.0).abs())
                .fold(0.0f64, f64::max)
        };
        let coarse = envelope(0.5e-3, 4);
        let fine = envelope(0.25e-3, 4);
        eprintln!(
            "{:.0} um: reference {reference:.1} N; largest error 0.5 mm {coarse:.4} (measured \
             {measured_coarse}), 0.25 mm {fine:.4} (measured {measured_fine})",
            approach * 1e6
        );
        assert!(coarse < 0.01, "0.5 mm: {coarse}");
        assert!(fine < 0.005, "0.25 mm: {fine}");
        if approach > 20e-6 {
            assert!(coarse < 0.005, "0.5 mm, factor not capped: {coarse}");
        }
        if approach == 20e-6 {
            let unrefined = envelope(0.5e-3, 1);
            eprintln!("20 um, unrefined 0.5 mm: largest error {unrefined:.4}");
            assert!(unrefined > 0.03, "unrefined 0.5 mm: {unrefined}");
        }
        if approach == 100e-6 {
            // r = 0.27 on 0.5 mm: m = 2 by default; a limit of 0.05 takes the largest
            // factor, 4, and the error of r = 0.068 (measured 0.07 % over forty positions).
            let tighter = positions
                .iter()
                .map(|&f| (force_limited(0.5e-3, f, approach, 4, 0.05) / reference - 1.0).abs())
                .fold(0.0f64, f64::max);
            eprintln!("100 um, 0.5 mm, kink_ratio_limit 0.05: largest error {tighter:.4}");
            assert!(tighter < 0.001 && tighter < coarse, "{tighter} vs {coarse}");
        }
    }
}

/// The refinement leaves smooth bodies alone: on the Hertzian profile (no kink) the solver
/// with and without it gives the same solution, bit for bit.
#[test]
fn kink_refinement_leaves_smooth_bodies_unchanged() {
    let delta = hertz().approach_m(100.0e3);
    let mut plain = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    plain.set_kink_refinement(1).unwrap();
    let mut refined = solver(0.5e-3, 0.5e-3, SolverKind::Cg);
    let a = plain.solve_approach(&quadratic, delta).unwrap();
    let b = refined.solve_approach(&quadratic, delta).unwrap();
    assert_eq!(a.force_n.to_bits(), b.force_n.to_bits());
    assert_eq!(a.elements, b.elements);
}
