//! Static wheel/rail contact, file-free: what `railimpact contact` computes.
//!
//! The scenario's wheel ([`ContactGeometry`]: measured map, theoretical flats, roughness,
//! transverse profiles) turned by [`RotatedWheel::from_flat_angle`] from "flat centre at the
//! bottom", pressed onto the rail by a list of approaches measured from [`first_touch()`] over
//! the non-Hertz search window: the Hertz force F = K_H delta^(3/2) with its ellipse (paper
//! eq. 10, [`HertzContact`]) and the non-Hertz influence-coefficient solve
//! (`NonHertzSolver`), and the pressure field at the largest approach. The command line
//! writes them to files; the Python package returns them as arrays.

use crate::Scenario;
use crate::contact::{
    ContactError, ContactSolution, HertzContact, PressureField, SearchWindow, first_touch,
};
use crate::geometry::{ContactGeometry, GeometryError, RotatedWheel};
use crate::scenario::ScenarioError;
use crate::simulation::{hertz_contact, nonhertz_solver};
use std::time::Instant;

/// What to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticContactRequest {
    /// Evaluate the Hertz model.
    pub hertz: bool,
    /// Evaluate the non-Hertz model.
    pub nonhertz: bool,
    /// Approaches from first touch, m (finite, >= 0).
    pub approaches_m: Vec<f64>,
    /// Wheel rotation in rad from "flat centre at the bottom", in the rolling sense (> 0
    /// carries the flat towards -x).
    pub wheel_angle_rad: f64,
}

/// Why the static contact could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum StaticContactError {
    /// The request is not admissible; names the parameter and what was expected.
    #[error("{0}")]
    Request(String),
    /// The non-Hertz grid is too large for the scenario's `[limits]`.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The wheel and rail geometry.
    #[error("wheel and rail geometry")]
    Geometry(#[source] GeometryError),
    /// The contact models (first touch, Hertz constants, a non-Hertz solve).
    #[error("{context}")]
    Contact {
        /// Which step.
        context: String,
        /// The cause.
        source: ContactError,
    },
}

/// One point of the force–approach curve (one row of `contact_curve.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    /// `hertz` or `nonhertz`.
    pub model: &'static str,
    /// Approach from first touch, m.
    pub approach_m: f64,
    /// Normal force, N.
    pub force_n: f64,
    /// Contact area, m^2.
    pub area_m2: f64,
    /// Largest pressure, Pa.
    pub max_pressure_pa: f64,
    /// Extent of the contact patch along x (rolling) and y (lateral), m.
    pub x_min_m: f64,
    /// See `x_min_m`.
    pub x_max_m: f64,
    /// See `x_min_m`.
    pub y_min_m: f64,
    /// See `x_min_m`.
    pub y_max_m: f64,
    /// Elements in contact (0 for Hertz).
    pub elements: usize,
    /// Solver iterations (0 for Hertz).
    pub iterations: usize,
    /// Wall time of the solve, ms.
    pub solve_ms: f64,
}

/// The curve and the pressure at the largest approach.
#[derive(Debug, Clone)]
pub struct StaticContact {
    /// Hertz points first (in approach order), then non-Hertz.
    pub curve: Vec<CurvePoint>,
    /// The pressure field at the largest approach: non-Hertz when it ran, else Hertz
    /// (its ellipse sampled on the non-Hertz lattice).
    pub pressure: Option<PressureField>,
    /// The model of `pressure` ("Hertz" or "non-Hertz").
    pub pressure_model: &'static str,
    /// The approach of `pressure`, m.
    pub pressure_approach_m: f64,
    /// min h over the search window at the wheel angle (the approach's zero), m.
    pub first_touch_h_m: f64,
}

fn contact_err(context: &str) -> impl FnOnce(ContactError) -> StaticContactError + '_ {
    move |source| StaticContactError::Contact {
        context: context.to_string(),
        source,
    }
}

/// The static contact of `scenario` for `request`: the request checked
/// (`check_request`), the wheel turned and its first touch found, then the Hertz points
/// (`hertz_curve`) and the non-Hertz solves (`nonhertz_curve`); the pressure field is the
/// non-Hertz one at the largest approach when it ran, else the Hertz ellipse's.
pub fn static_contact(
    scenario: &Scenario,
    request: &StaticContactRequest,
) -> Result<StaticContact, StaticContactError> {
    check_request(request)?;
    let hertz = hertz_contact(scenario).map_err(contact_err("Hertz constants"))?;
    if request.nonhertz {
        let (a_m, b_m) = hertz.semi_axes_m(scenario.vehicle.static_load_n);
        scenario.check_contact_size(a_m, b_m)?;
    }
    let geometry =
        ContactGeometry::from_scenario(scenario).map_err(StaticContactError::Geometry)?;
    let profile = RotatedWheel::from_flat_angle(&geometry, request.wheel_angle_rad);
    let window = SearchWindow {
        half_length_m: scenario.contact.nonhertz.search_half_length_m,
        half_width_m: scenario.contact.nonhertz.search_half_width_m,
    };
    let h_min = first_touch(&profile, &window)
        .map_err(contact_err("first touch (min h over the search window)"))?
        .h_m;
    let mut curve = Vec::new();
    let largest = request.approaches_m.iter().copied().fold(0.0, f64::max);
    let mut field: Option<(PressureField, &'static str)> = None;
    if request.hertz {
        curve.extend(hertz_curve(&hertz, &request.approaches_m));
        let f = hertz.force_n(largest);
        field = Some((
            hertz_field(
                &hertz,
                f,
                scenario.contact.nonhertz.element_length_m,
                scenario.contact.nonhertz.element_width_m,
            ),
            "Hertz",
        ));
    }
    if request.nonhertz {
        let (points, pressure) =
            nonhertz_curve(scenario, &profile, h_min, &request.approaches_m, largest)?;
        curve.extend(points);
        if let Some(p) = pressure {
            field = Some((p, "non-Hertz"));
        }
    }
    let (pressure, pressure_model) = match field {
        Some((p, m)) => (Some(p), m),
        None => (None, ""),
    };
    Ok(StaticContact {
        curve,
        pressure,
        pressure_model,
        pressure_approach_m: largest,
        first_touch_h_m: h_min,
    })
}

/// A request names at least one model, at least one approach (each finite and >= 0) and a
/// finite wheel angle; else [`StaticContactError::Request`] says which and what was expected.
fn check_request(request: &StaticContactRequest) -> Result<(), StaticContactError> {
    let bad = |m: String| Err(StaticContactError::Request(m));
    if !(request.hertz || request.nonhertz) {
        return bad("no contact model: expected hertz, nonhertz or both".into());
    }
    if request.approaches_m.is_empty()
        || request
            .approaches_m
            .iter()
            .any(|v| !(v.is_finite() && *v >= 0.0))
    {
        return bad(format!(
            "approaches {:?} m: expected at least one, each finite and >= 0",
            request.approaches_m
        ));
    }
    if !request.wheel_angle_rad.is_finite() {
        return bad(format!(
            "wheel angle {} rad: expected a finite angle",
            request.wheel_angle_rad
        ));
    }
    Ok(())
}

/// The Hertz points: at each approach delta the force F = K_H delta^(3/2), the ellipse's
/// semi-axes, area and peak pressure (paper eq. 10).
fn hertz_curve(hertz: &HertzContact, approaches_m: &[f64]) -> Vec<CurvePoint> {
    approaches_m
        .iter()
        .map(|&delta| {
            let t = Instant::now();
            let force_n = hertz.force_n(delta);
            let (a, b) = hertz.semi_axes_m(force_n);
            let p0 = hertz.peak_pressure_pa(force_n);
            let solve_ms = t.elapsed().as_secs_f64() * 1e3;
            CurvePoint {
                model: "hertz",
                approach_m: delta,
                force_n,
                area_m2: hertz.area_m2(force_n),
                max_pressure_pa: p0,
                x_min_m: if a > 0.0 { -a } else { 0.0 },
                x_max_m: a,
                y_min_m: if b > 0.0 { -b } else { 0.0 },
                y_max_m: b,
                elements: 0,
                iterations: 0,
                solve_ms,
            }
        })
        .collect()
}

/// The non-Hertz points: one influence-coefficient solve per approach, in the order given and
/// by one solver, with the rigid approach `h_min` + delta (`h_min` the first touch); with the
/// pressure field of the `largest` approach.
fn nonhertz_curve(
    scenario: &Scenario,
    profile: &RotatedWheel,
    h_min: f64,
    approaches_m: &[f64],
    largest: f64,
) -> Result<(Vec<CurvePoint>, Option<PressureField>), StaticContactError> {
    let mut solver = nonhertz_solver(scenario).map_err(contact_err("non-Hertz solver"))?;
    let mut best: Option<ContactSolution> = None;
    let mut curve = Vec::with_capacity(approaches_m.len());
    for &delta in approaches_m {
        solver.set_keep_pressure(delta == largest);
        let t = Instant::now();
        let context = format!("non-Hertz solve at approach {} um", delta * 1e6);
        let s = solver
            .solve_approach(profile, h_min + delta)
            .map_err(contact_err(&context))?;
        let solve_ms = t.elapsed().as_secs_f64() * 1e3;
        curve.push(CurvePoint {
            model: "nonhertz",
            approach_m: delta,
            force_n: s.force_n,
            area_m2: s.area_m2,
            max_pressure_pa: s.max_pressure_pa,
            x_min_m: s.x_min_m,
            x_max_m: s.x_max_m,
            y_min_m: s.y_min_m,
            y_max_m: s.y_max_m,
            elements: s.elements,
            iterations: s.iterations,
            solve_ms,
        });
        if delta == largest {
            best = Some(s);
        }
    }
    Ok((curve, best.and_then(|s| s.pressure)))
}

/// The Hertz pressure p0 sqrt(1 - x^2/a^2 - y^2/b^2) (paper eq. 10's ellipse) at the element
/// centres of a grid covering the ellipse.
fn hertz_field(hertz: &HertzContact, force_n: f64, dx: f64, dy: f64) -> PressureField {
    let (a, b) = hertz.semi_axes_m(force_n);
    let p0 = hertz.peak_pressure_pa(force_n);
    let (ix, iy) = ((a / dx).ceil() as i64 + 2, (b / dy).ceil() as i64 + 2);
    let (nx, ny) = ((2 * ix + 1) as usize, (2 * iy + 1) as usize);
    let mut pressure_pa = Vec::with_capacity(nx * ny);
    for j in -iy..=iy {
        for i in -ix..=ix {
            let (x, y) = (i as f64 * dx, j as f64 * dy);
            let s = if a > 0.0 {
                1.0 - (x / a).powi(2) - (y / b).powi(2)
            } else {
                -1.0
            };
            pressure_pa.push(if s > 0.0 { p0 * s.sqrt() } else { 0.0 });
        }
    }
    PressureField {
        x0_m: -(ix as f64) * dx,
        y0_m: -(iy as f64) * dy,
        dx_m: dx,
        dy_m: dy,
        nx,
        ny,
        pressure_pa,
    }
}
