//! The CSV tables of a run (every column names its unit; levels say their reference):
//!
//! - `contact_force.csv`: one row per output sample, `time_s`, `wheel_position_m`, then per
//!   model `<model>_force_n` (the contact law's force), and per model `<model>_eq14_force_n`
//!   (paper eq. 14), `<model>_wheel_displacement_m`, `<model>_rail_displacement_m` and, for
//!   the non-Hertz model, `<model>_contact_area_m2`, `<model>_patch_length_m`,
//!   `<model>_patch_width_m`;
//! - `rail_acceleration.csv`: `time_s`, then per model `<model>_m_s2`;
//! - `sound_power.csv`: one row per band, `band_centre_hz` (nominal centre) then per model
//!   `<model>_rail_db`, `<model>_sleeper_db`, `<model>_track_db`: band sound power levels
//!   averaged over the analysis window, dB re 1e-12 W, one rail and its half sleepers, and
//!   with the flexible wheel `<model>_wheel_db` (the wheel) and `<model>_total_db` (wheel,
//!   rail and sleepers; absent for the rigid wheel, whose radiation is not modelled); the
//!   baseline's columns are named `baseline_<model>_...`;
//! - `passby.csv`: one row per reception time, `time_s` (0 when the wheel is at the
//!   microphone's foot), `wheel_position_m`, then per model `<model>_lpaf_db` and, with the
//!   baseline, `baseline_<model>_lpaf_db`: L_pAF(t) in dB re 20 uPa (A-weighted, time
//!   weighting F);
//! - `roughness.csv`: `wavelength_m,band_centre_hz,level_db`, the roughness the wheel met over
//!   the analysis window, dB re 1 um, wavelength = V / band centre (nominal);
//! - `equivalent_roughness.csv`: `wavelength_m,band_centre_hz`, then `<name>_level_db` per
//!   column: the equivalent roughness F (alpha_R + alpha_W + alpha_C), dB re 1 um.
//!
//! `spectra.csv` is [`crate::output::spectra_csv`]. A level without energy is written `-inf`.
//! These need no plotting library (no `cli` feature); the `*_plots` modules write the same
//! tables beside their plots.

use crate::atomic::write_atomic;
use crate::interaction::History;
use crate::noise::NoiseResults;
use crate::noise::equivalent_roughness::RoughnessBands;
use crate::passby::{PassByLevels, PassByResults};
use crate::run::ModelResults;
use anyhow::{Result, bail};
use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

/// A level as text: two decimals, `-inf` for no energy.
fn level_text(db: f64) -> String {
    if db.is_finite() {
        format!("{db:.2}")
    } else {
        "-inf".into()
    }
}

/// Write the text of `contact_force.csv` of `models` (in their order) to `out`.
pub fn write_contact_force_csv(out: &mut dyn Write, models: &[ModelResults]) -> Result<()> {
    let hs: Vec<&History> = models.iter().map(|m| &m.history).collect();
    let eq14: Vec<&[f64]> = models.iter().map(|m| m.eq14_force_n.as_slice()).collect();
    let mut w = csv::Writer::from_writer(out);
    let mut header = vec!["time_s".to_string(), "wheel_position_m".to_string()];
    header.extend(hs.iter().map(|h| format!("{}_force_n", h.model)));
    for h in &hs {
        header.push(format!("{}_eq14_force_n", h.model));
        header.push(format!("{}_wheel_displacement_m", h.model));
        header.push(format!("{}_rail_displacement_m", h.model));
        if !h.patch.is_empty() {
            header.push(format!("{}_contact_area_m2", h.model));
            header.push(format!("{}_patch_length_m", h.model));
            header.push(format!("{}_patch_width_m", h.model));
        }
    }
    w.write_record(&header)?;
    let n = hs.first().map_or(0, |h| h.time_s.len());
    let mut row: Vec<String> = Vec::with_capacity(header.len());
    for i in 0..n {
        row.clear();
        row.push(format!("{:.7}", hs[0].time_s[i]));
        row.push(format!("{:.6}", hs[0].wheel_position_m[i]));
        row.extend(hs.iter().map(|h| format!("{:.3}", h.contact_force_n[i])));
        for (h, e) in hs.iter().zip(&eq14) {
            row.push(format!("{:.3}", e[i]));
            row.push(format!("{:.6e}", h.wheel_displacement_m[i]));
            row.push(format!("{:.6e}", h.rail_displacement_m[i]));
            if let Some(p) = h.patch.get(i) {
                row.push(format!("{:.6e}", p.area_m2));
                row.push(format!("{:.6e}", p.length_m));
                row.push(format!("{:.6e}", p.width_m));
            }
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

/// Write the text of `rail_acceleration.csv` of `models` (in their order) to `out`.
pub fn write_acceleration_csv(out: &mut dyn Write, models: &[ModelResults]) -> Result<()> {
    let hs: Vec<&History> = models.iter().map(|m| &m.history).collect();
    let mut w = csv::Writer::from_writer(out);
    let mut header = vec!["time_s".to_string()];
    header.extend(hs.iter().map(|h| format!("{}_m_s2", h.model)));
    w.write_record(&header)?;
    let n = hs.first().map_or(0, |h| h.time_s.len());
    for i in 0..n {
        let mut row = vec![format!("{:.7}", hs[0].time_s[i])];
        row.extend(
            hs.iter()
                .map(|h| format!("{:.6e}", h.rail_acceleration_m_s2[i])),
        );
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

/// Write `contact_force.csv` of `models` atomically to `path`.
pub fn write_contact_force(path: &Path, models: &[ModelResults]) -> Result<()> {
    write_atomic(path, |out: &mut dyn Write| {
        write_contact_force_csv(out, models)
    })
}

/// Write `rail_acceleration.csv` of `models` atomically to `path`.
pub fn write_acceleration(path: &Path, models: &[ModelResults]) -> Result<()> {
    write_atomic(path, |out: &mut dyn Write| {
        write_acceleration_csv(out, models)
    })
}

/// The text of `sound_power.csv` for `(model name, results)` pairs sharing the same bands.
pub fn sound_power_csv(models: &[(&str, &NoiseResults)]) -> Result<String> {
    let Some((first_name, first)) = models.first() else {
        bail!("sound_power.csv: no noise results to write");
    };
    let mut out = String::from("band_centre_hz");
    for (name, r) in models {
        if r.bands != first.bands {
            bail!("sound_power.csv: model {name} has other bands than {first_name}");
        }
        write!(out, ",{name}_rail_db,{name}_sleeper_db,{name}_track_db")?;
        if r.wheel.is_some() {
            write!(out, ",{name}_wheel_db,{name}_total_db")?;
        }
    }
    out.push('\n');
    let levels: Vec<Vec<Vec<f64>>> = models
        .iter()
        .map(|(_, r)| {
            let mut cols = vec![r.rail_db(), r.sleeper_db(), r.track_db()];
            cols.extend(r.wheel_db());
            cols.extend(r.total_db());
            cols
        })
        .collect();
    for (b, band) in first.bands.iter().enumerate() {
        write!(out, "{}", band.nominal_centre_hz())?;
        for l in &levels {
            for col in l {
                write!(out, ",{}", level_text(col[b]))?;
            }
        }
        out.push('\n');
    }
    Ok(out)
}

/// (column name, levels) in the order of `passby.csv`: per model, the model's track
/// (`<model>_lpaf_db`), with the flexible wheel its wheel and total (`<model>_wheel_lpaf_db`,
/// `<model>_total_lpaf_db`), then its baseline's likewise (`baseline_<model>_...`).
pub(crate) fn passby_columns<'a>(
    names: &[&str],
    r: &'a PassByResults,
) -> Result<Vec<(String, &'a PassByLevels)>> {
    let (m, b) = (r.model_levels(), r.baseline_levels());
    if m.len() != names.len() || !(b.is_empty() || b.len() == m.len()) {
        bail!(
            "passby: {} model names for {} models and {} baselines",
            names.len(),
            m.len(),
            b.len()
        );
    }
    let (mw, bw) = (r.model_wheel_levels(), r.baseline_wheel_levels());
    let (mt, bt) = (r.model_total_levels(), r.baseline_total_levels());
    let mut out = Vec::new();
    for (i, name) in names.iter().enumerate() {
        out.push((format!("{name}_lpaf_db"), &m[i]));
        if let (Some(w), Some(t)) = (mw.get(i), mt.get(i)) {
            out.push((format!("{name}_wheel_lpaf_db"), w));
            out.push((format!("{name}_total_lpaf_db"), t));
        }
        if let Some(l) = b.get(i) {
            out.push((format!("baseline_{name}_lpaf_db"), l));
            if let (Some(w), Some(t)) = (bw.get(i), bt.get(i)) {
                out.push((format!("baseline_{name}_wheel_lpaf_db"), w));
                out.push((format!("baseline_{name}_total_lpaf_db"), t));
            }
        }
    }
    Ok(out)
}

/// The text of `passby.csv` for the models `names` (in the order of the results).
pub fn passby_csv(names: &[&str], r: &PassByResults) -> Result<String> {
    let cols = passby_columns(names, r)?;
    let mut out = String::from("time_s,wheel_position_m");
    for (c, _) in &cols {
        write!(out, ",{c}")?;
    }
    out.push('\n');
    let p = &r.passby;
    for (i, (t, x)) in p.time_s.iter().zip(&p.wheel_position_m).enumerate() {
        write!(out, "{t:.6},{x:.4}")?;
        for (_, l) in &cols {
            write!(out, ",{}", level_text(l.lpaf_db[i]))?;
        }
        out.push('\n');
    }
    Ok(out)
}

/// The text of `roughness.csv` for the roughness `r` met at `speed_m_s`.
pub fn roughness_csv(r: &RoughnessBands, speed_m_s: f64) -> String {
    let mut out = String::from("wavelength_m,band_centre_hz,level_db\n");
    for (band, db) in r.bands.iter().zip(r.level_db()) {
        let f = band.nominal_centre_hz();
        // Writing to a String cannot fail.
        let _ = writeln!(out, "{:.6},{f},{}", speed_m_s / f, level_text(db));
    }
    out
}

/// The text of `equivalent_roughness.csv` for `(column prefix, equivalent roughness)` pairs
/// sharing the bands of the first.
pub fn equivalent_roughness_csv(
    columns: &[(String, &RoughnessBands)],
    speed_m_s: f64,
) -> Result<String> {
    let Some((first_name, first)) = columns.first() else {
        bail!("equivalent_roughness.csv: no equivalent roughness to write");
    };
    let mut out = String::from("wavelength_m,band_centre_hz");
    for (name, r) in columns {
        if r.bands != first.bands {
            bail!("equivalent_roughness.csv: {name} has other bands than {first_name}");
        }
        write!(out, ",{name}_level_db")?;
    }
    out.push('\n');
    let levels: Vec<Vec<f64>> = columns.iter().map(|(_, r)| r.level_db()).collect();
    for (b, band) in first.bands.iter().enumerate() {
        let f = band.nominal_centre_hz();
        write!(out, "{:.6},{f}", speed_m_s / f)?;
        for l in &levels {
            write!(out, ",{}", level_text(l[b]))?;
        }
        out.push('\n');
    }
    Ok(out)
}
