//! `railimpact wheel`: the flexible wheel's modal basis (docs/wheel.md): `wheel_modes.csv`,
//! `wheel_receptance.csv` (point receptance at the contact, 10 Hz–10 kHz), plots of the
//! receptance, of the first mode shapes of each family and of the mesh. The whole set is
//! written atomically (nothing partial on an error).

use crate::Scenario;
use crate::atomic::{OutputSet, write_atomic};
use crate::disk_cache::CacheStatus;
use crate::output::plot::{Axis, LineChart, Series};
use crate::output::wheel_plots::{mesh_picture, mode_shape_chart};
use crate::wheel::{ModeFamily, WheelModalBasis, WheelSpec};
use anyhow::{Context, Result};
use faer::c64;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Exact CSV header of `wheel_modes.csv` (the first seven names are fixed: other tools read
/// them).
pub const MODES_HEADER: &str = "frequency_hz,nodal_diameters,nodal_circles,family,\
modal_mass_radial_kg,modal_mass_axial_kg,damping_ratio,contact_radial_per_sqrt_kg,\
contact_axial_per_sqrt_kg,energy_share_radial,energy_share_circumferential,energy_share_axial";

/// Exact CSV header of `wheel_receptance.csv`.
pub const RECEPTANCE_HEADER: &str = "frequency_hz,\
rigid_plus_modes_rr_magnitude_m_per_n,rigid_plus_modes_rr_phase_deg,\
modes_rr_magnitude_m_per_n,modes_rr_phase_deg,\
modes_rz_magnitude_m_per_n,modes_rz_phase_deg";

/// Frequencies of the receptance table: log-spaced, 10 Hz to 10 kHz.
pub const RECEPTANCE_POINTS: usize = 601;

/// What a wheel run produced.
#[derive(Debug, Clone)]
pub struct WheelReport {
    /// Files written.
    pub files: Vec<PathBuf>,
    /// The basis.
    pub basis: WheelModalBasis,
    /// The rigid-body mass in series (vehicle.wheel_mass_kg) in kg.
    pub rigid_mass_kg: f64,
    /// Cache status.
    pub cache: CacheStatus,
    /// Time to get the basis (computed or read).
    pub elapsed: Duration,
}

fn phase_deg(z: c64) -> f64 {
    z.im.atan2(z.re).to_degrees()
}

/// Run the command.
pub fn run(scenario_path: Option<&Path>, out_dir: &Path, no_cache: bool) -> Result<WheelReport> {
    let mut s = Scenario::load_or_default(scenario_path)?;
    if no_cache {
        s.modes.cache = false;
    }
    let spec = WheelSpec::from_scenario(&s)?;
    let set = OutputSet::begin(out_dir)?;
    let t = Instant::now();
    let (basis, cache) = WheelModalBasis::load_or_compute(
        &spec,
        crate::track::ModalCache::FromScenario
            .directory(&s.modes)
            .as_deref(),
    )?;
    let elapsed = t.elapsed();
    let dir = set.dir();
    write_modes_csv(dir, &basis)?;
    let mass = s.vehicle.wheel_mass_kg;
    let receptance = Receptance::of(&basis, mass);
    receptance.write_csv(dir)?;
    receptance.plot(dir, &spec, &basis)?;
    let shapes = plot_mode_shapes(dir, &basis)?;
    mesh_picture(&basis, dir, "wheel_mesh").context("drawing the wheel's mesh")?;
    set.commit("wheel_modes.csv")?;
    let mut files: Vec<PathBuf> = [
        "wheel_modes.csv",
        "wheel_receptance.csv",
        "wheel_receptance.png",
        "wheel_receptance.svg",
    ]
    .iter()
    .map(|f| out_dir.join(f))
    .collect();
    if shapes {
        files.push(out_dir.join("wheel_mode_shapes.png"));
        files.push(out_dir.join("wheel_mode_shapes.svg"));
    }
    files.push(out_dir.join("wheel_mesh.png"));
    files.push(out_dir.join("wheel_mesh.svg"));
    Ok(WheelReport {
        files,
        basis,
        rigid_mass_kg: mass,
        cache,
        elapsed,
    })
}

/// `wheel_modes.csv`: one row per mode ([`MODES_HEADER`]).
fn write_modes_csv(dir: &Path, basis: &WheelModalBasis) -> Result<()> {
    write_atomic(&dir.join("wheel_modes.csv"), |out| {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(MODES_HEADER.split(','))?;
        for m in basis.modes() {
            w.write_record([
                format!("{}", m.frequency_hz),
                format!("{}", m.nodal_diameters),
                format!("{}", m.nodal_circles),
                m.family.name().to_string(),
                format!("{:e}", m.modal_mass_radial_kg),
                format!("{:e}", m.modal_mass_axial_kg),
                format!("{}", m.damping_ratio),
                format!("{:e}", m.contact_radial),
                format!("{:e}", m.contact_axial),
                format!("{:e}", m.energy_share[0]),
                format!("{:e}", m.energy_share[1]),
                format!("{:e}", m.energy_share[2]),
            ])?;
        }
        w.flush()?;
        Ok(())
    })?;
    Ok(())
}

/// The wheel's point receptances at the contact on a log grid of [`RECEPTANCE_POINTS`]
/// frequencies from 10 Hz to 10 kHz: per frequency [rigid mass + modes (radial), modes
/// alone (radial), radial-axial cross term], the rigid mass in series with the modes,
/// alpha = -1 / (M omega^2) + alpha_modes.
struct Receptance {
    frequencies_hz: Vec<f64>,
    rows: Vec<[c64; 3]>,
    rigid_mass_kg: f64,
}

impl Receptance {
    fn of(basis: &WheelModalBasis, mass_kg: f64) -> Self {
        let frequencies_hz: Vec<f64> = (0..RECEPTANCE_POINTS)
            .map(|i| 10.0 * 1000f64.powf(i as f64 / (RECEPTANCE_POINTS - 1) as f64))
            .collect();
        let rows = frequencies_hz
            .iter()
            .map(|&f| {
                let w = 2.0 * PI * f;
                let rr = basis.receptance_rr(f);
                let rigid = c64::new(-1.0 / (mass_kg * w * w), 0.0);
                [rigid + rr, rr, basis.receptance_rz(f)]
            })
            .collect();
        Self {
            frequencies_hz,
            rows,
            rigid_mass_kg: mass_kg,
        }
    }

    /// `wheel_receptance.csv` ([`RECEPTANCE_HEADER`]): magnitude and phase of each.
    fn write_csv(&self, dir: &Path) -> Result<()> {
        write_atomic(&dir.join("wheel_receptance.csv"), |out| {
            let mut w = csv::Writer::from_writer(out);
            w.write_record(RECEPTANCE_HEADER.split(','))?;
            for (f, r) in self.frequencies_hz.iter().zip(&self.rows) {
                let mut rec = vec![format!("{f}")];
                for z in r {
                    rec.push(format!("{:e}", z.norm()));
                    rec.push(format!("{}", phase_deg(*z)));
                }
                w.write_record(rec)?;
            }
            w.flush()?;
            Ok(())
        })?;
        Ok(())
    }

    /// `wheel_receptance.png` / `.svg`: the three magnitudes.
    fn plot(&self, dir: &Path, spec: &WheelSpec, basis: &WheelModalBasis) -> Result<()> {
        let line = |label: &str, k: usize| {
            Series::line(
                label,
                self.frequencies_hz.clone(),
                self.rows.iter().map(|r| r[k].norm()).collect(),
            )
        };
        let chart = LineChart {
            title: "Wheel point receptance at the contact".into(),
            subtitle: format!(
                "modes below {} Hz, orders 0..={}; rigid mass {} kg",
                spec.max_frequency_hz,
                basis.max_order(),
                self.rigid_mass_kg
            ),
            x: Axis::log("Frequency (Hz)"),
            y: Axis::log("Receptance magnitude (m/N)"),
            series: vec![
                line("radial: rigid mass + modes", 0),
                line("radial: modes alone", 1),
                line("radial-axial cross term: modes", 2),
            ],
        };
        chart
            .save_png_and_svg(dir, "wheel_receptance")
            .context("plotting the wheel receptance")
    }
}

/// `wheel_mode_shapes.png` / `.svg`: the first two modes of each family; false when the
/// basis has none to draw.
fn plot_mode_shapes(dir: &Path, basis: &WheelModalBasis) -> Result<bool> {
    let mut charts = Vec::new();
    for fam in [
        ModeFamily::Axial,
        ModeFamily::Radial,
        ModeFamily::Circumferential,
    ] {
        for (j, _) in basis
            .modes()
            .iter()
            .enumerate()
            .filter(|(_, m)| m.family == fam)
            .take(2)
        {
            charts.push(mode_shape_chart(basis, j));
        }
    }
    if charts.is_empty() {
        return Ok(false);
    }
    LineChart::save_panels_png_and_svg(&charts, 2, dir, "wheel_mode_shapes")
        .context("plotting the wheel's mode shapes")?;
    Ok(true)
}

/// The short table printed by the binary.
pub fn summary(rep: &WheelReport) -> String {
    let b = &rep.basis;
    let mut s = String::new();
    let c = b.contact_point();
    s += &format!(
        "wheel: mass {:.1} kg (rigid-body mass in series: {} kg), contact r = {:.4} m, z = {:.4} m\n",
        b.mass_kg(),
        rep.rigid_mass_kg,
        c[0],
        c[1]
    );
    s += &format!(
        "mesh: {} six-node triangles, {} nodes, {} DOFs per harmonic, orders 0..={}\n",
        b.mesh().elements.len(),
        b.mesh().nodes.len(),
        b.dofs_per_harmonic(),
        b.max_order()
    );
    s += &format!(
        "{} modes below {} Hz in {:.2} s (cache: {})\n",
        b.modes().len(),
        b.spec().max_frequency_hz,
        rep.elapsed.as_secs_f64(),
        rep.cache
    );
    s += "  frequency_hz  n  circles  family           m_radial_kg   m_axial_kg\n";
    for m in b.modes().iter().take(12) {
        s += &format!(
            "  {:12.1} {:2} {:8}  {:15} {:12.4e} {:12.4e}\n",
            m.frequency_hz,
            m.nodal_diameters,
            m.nodal_circles,
            m.family.name(),
            m.modal_mass_radial_kg,
            m.modal_mass_axial_kg
        );
    }
    s
}
