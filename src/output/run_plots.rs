//! The plots of `railimpact run`, each as PNG and SVG, both contact models overlaid:
//!
//! - `force_time`: contact force vs wheel position relative to the impact point (where the
//!   flat's centre meets the rail; paper Fig. 7), with the static load, in two panels: the
//!   impact ([`RunPlots::impact_region_m`]) above, the whole revolution below;
//! - `force_spectrum`: one-third-octave contact-force levels over one wheel revolution
//!   (Fig. 8);
//! - `acceleration_spectrum`: one-third-octave rail-acceleration levels at the accelerometer
//!   over the same revolution (Fig. 9), with the measured spectrum when given;
//! - `acceleration_time`: the rail acceleration (downwards positive) vs time relative to the
//!   instant the flat's centre meets the rail, in the same two panels: over the stretch of
//!   the impact panel of `force_time`, and over the whole revolution.
//!
//! Every title carries the case (speed, load, wheel surface, models) in a second line.
//!
//! Band levels are drawn at the exact band centres on a logarithmic frequency axis labelled
//! with the nominal octave-band centres (grid lines at every one-third-octave band). Long time
//! histories are thinned to the minimum and maximum of each of [`TIME_PLOT_BUCKETS`] slices,
//! which keeps every peak visible at screen resolution.

use super::plot::{Axis, LineChart, Mark, Series, Tick};
use super::report::reference_text;
use super::spectra_csv::ordered;
use crate::scenario::{FlatShape, Scenario};
use crate::signal::{AnalysisWindow, BandSpectrum, MeasuredSpectrum, ModelHistory, ModelSpectra};
use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

/// Number of slices a time history is thinned to (two points each) for plotting.
pub const TIME_PLOT_BUCKETS: usize = 1500;

/// Fraction of the largest force deviation from the static load that marks the impact
/// region shown in the zoomed panel of `force_time`. The loss of contact is a deviation of
/// F0, at least a fifth of the impact's (an impact below 5 F0); the rail roughness and the
/// sleeper passing move the force by a few per cent of F0 and stay below it, so a rough rail
/// does not widen the panel to the whole revolution.
pub const IMPACT_THRESHOLD: f64 = 0.2;

/// Legend name of a contact model.
pub fn model_label(model: &str) -> String {
    match model {
        "hertz" => "Hertzian contact".into(),
        "nonhertz" => "non-Hertzian contact".into(),
        other => other.into(),
    }
}

/// The case of a run in a few words for the plot titles: speed, load, wheel mass and the
/// wheel surface (measured map, theoretical flats, roughness; "smooth wheel" without any),
/// e.g. "60.5 km/h, 33 kN, 600 kg; wheel: synthetic measured-like flat".
pub fn case_label(scenario: &Scenario) -> String {
    let v = &scenario.vehicle;
    let ws = &scenario.wheel_surface;
    let mut surface = Vec::new();
    match ws.measured_map.as_str() {
        "" => {}
        crate::scenario::BUILTIN_MAP => surface.push("synthetic measured-like flat".to_string()),
        path => surface.push(format!(
            "measured map {}",
            Path::new(path)
                .file_name()
                .map_or(path.into(), |n| n.to_string_lossy())
        )),
    }
    for f in &ws.flats {
        let shape = match f.shape {
            FlatShape::Fresh => "fresh",
            FlatShape::Rounded => "rounded",
        };
        surface.push(format!(
            "{shape} flat {} mm",
            super::plot::tidy(f.length_m * 1e3)
        ));
    }
    if ws.roughness.rms_m > 0.0 {
        surface.push(format!(
            "roughness {} µm rms",
            super::plot::tidy(ws.roughness.rms_m * 1e6)
        ));
    }
    let surface = if surface.is_empty() {
        "smooth wheel".to_string()
    } else {
        surface.join(" + ")
    };
    format!(
        "{} km/h, {} kN, {} kg; wheel: {surface}",
        super::plot::tidy((v.speed_m_s * 3.6 * 10.0).round() / 10.0),
        super::plot::tidy((v.static_load_n / 100.0).round() / 10.0),
        super::plot::tidy(v.wheel_mass_kg.round()),
    )
}

/// Thin `(x, y)` to the minimum and maximum of `y` in each of `buckets` consecutive slices,
/// in their original order (a series shorter than `2 buckets` is returned unchanged).
pub fn decimate_min_max(x: &[f64], y: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    if buckets == 0 || n <= 2 * buckets {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let mut xs = Vec::with_capacity(2 * buckets);
    let mut ys = Vec::with_capacity(2 * buckets);
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, (b + 1) * n / buckets);
        let slice = &y[lo..hi];
        let imin = lo
            + (0..slice.len())
                .min_by(|&i, &j| slice[i].total_cmp(&slice[j]))
                .unwrap_or(0);
        let imax = lo
            + (0..slice.len())
                .max_by(|&i, &j| slice[i].total_cmp(&slice[j]))
                .unwrap_or(0);
        for i in if imin <= imax {
            [imin, imax]
        } else {
            [imax, imin]
        } {
            xs.push(x[i]);
            ys.push(y[i]);
        }
    }
    (xs, ys)
}

/// Everything the run's plots are drawn from.
#[derive(Debug, Clone, Copy)]
pub struct RunPlots<'a> {
    /// Time histories of the models that ran.
    pub histories: &'a [ModelHistory<'a>],
    /// Their band spectra (from [`crate::signal::analyse_model`]).
    pub spectra: &'a [ModelSpectra],
    /// The analysis window (one wheel revolution).
    pub window: AnalysisWindow,
    /// The measured rail-acceleration spectrum, if given.
    pub measured: Option<&'a MeasuredSpectrum>,
    /// Static wheel load F0 in N (drawn in `force_time`).
    pub static_load_n: f64,
    /// Position x in m where the flat's centre meets the rail: the origin of the time and
    /// position axes of the time plots.
    pub impact_position_m: f64,
    /// The case for the titles' second line ([`case_label`]); the models are added to it.
    pub case: &'a str,
}

/// Stems of the plot files, in the order [`RunPlots::write_all`] writes them.
pub const PLOT_STEMS: [&str; 4] = [
    "force_time",
    "force_spectrum",
    "acceleration_spectrum",
    "acceleration_time",
];

impl RunPlots<'_> {
    /// The titles' second line: the case and the models shown.
    fn subtitle(&self) -> String {
        let models: Vec<&str> = self
            .histories
            .iter()
            .map(|h| match h.model {
                "hertz" => "Hertz",
                "nonhertz" => "non-Hertz",
                other => other,
            })
            .collect();
        format!("{}; {}", self.case, models.join(" and "))
    }

    /// Index range of a history's samples inside the analysis window.
    fn window_range(&self, h: &ModelHistory) -> Result<std::ops::Range<usize>> {
        h.check_lengths()?;
        Ok(self.window.select(h.time_s)?.0)
    }

    /// The wheel positions `[x_lo, x_hi]` around the impact: where some model's force
    /// deviates from the static load by more than [`IMPACT_THRESHOLD`] of the largest
    /// deviation, widened by 30 % on each side and to at least 0.1 m; the whole window when
    /// the force never deviates.
    pub fn impact_region_m(&self) -> Result<(f64, f64)> {
        let mut max_dev: f64 = 0.0;
        let mut full = (f64::INFINITY, f64::NEG_INFINITY);
        for h in self.histories {
            let r = self.window_range(h)?;
            for (x, f) in h.wheel_position_m[r.clone()]
                .iter()
                .zip(&h.contact_force_n[r])
            {
                max_dev = max_dev.max((f - self.static_load_n).abs());
                full = (full.0.min(*x), full.1.max(*x));
            }
        }
        if max_dev <= 0.0 {
            return Ok(full);
        }
        let mut region = (f64::INFINITY, f64::NEG_INFINITY);
        for h in self.histories {
            let r = self.window_range(h)?;
            for (x, f) in h.wheel_position_m[r.clone()]
                .iter()
                .zip(&h.contact_force_n[r])
            {
                if (f - self.static_load_n).abs() > IMPACT_THRESHOLD * max_dev {
                    region = (region.0.min(*x), region.1.max(*x));
                }
            }
        }
        let span = (region.1 - region.0).max(0.1 / 1.6);
        let centre = 0.5 * (region.0 + region.1);
        Ok((
            (centre - 0.8 * span).max(full.0),
            (centre + 0.8 * span).min(full.1),
        ))
    }

    /// The wheel positions of the whole analysis window (every model's), m.
    fn window_span_m(&self) -> Result<(f64, f64)> {
        let mut full = (f64::INFINITY, f64::NEG_INFINITY);
        for h in self.histories {
            let r = self.window_range(h)?;
            for x in &h.wheel_position_m[r] {
                full = (full.0.min(*x), full.1.max(*x));
            }
        }
        Ok(full)
    }

    /// Contact force (kN) vs wheel position relative to the impact point over `[lo, hi]`
    /// (absolute wheel positions, m), with the static load.
    fn force_chart_over(&self, title: &str, lo: f64, hi: f64) -> Result<LineChart> {
        let mut series = Vec::new();
        for h in self.histories {
            let r = self.window_range(h)?;
            let (x, f): (Vec<f64>, Vec<f64>) = h.wheel_position_m[r.clone()]
                .iter()
                .zip(&h.contact_force_n[r])
                .filter(|(x, _)| (lo..=hi).contains(*x))
                .map(|(x, f)| (x - self.impact_position_m, f / 1000.0))
                .unzip();
            let (x, f) = decimate_min_max(&x, &f, TIME_PLOT_BUCKETS);
            series.push(Series::line(model_label(h.model), x, f));
        }
        let (lo, hi) = (lo - self.impact_position_m, hi - self.impact_position_m);
        series.push(
            Series::line(
                "static load",
                vec![lo, hi],
                vec![self.static_load_n / 1000.0; 2],
            )
            .with_mark(Mark::Dashed),
        );
        Ok(LineChart {
            title: title.into(),
            subtitle: self.subtitle(),
            x: Axis::linear("Wheel position relative to the impact point (m)").with_range(lo, hi),
            y: Axis::linear("Contact force (kN)"),
            series,
        })
    }

    /// Contact force (kN) vs wheel position (paper Fig. 7): around the impact
    /// ([`Self::impact_region_m`]) and over the whole revolution, the panels of `force_time`.
    pub fn force_time_charts(&self) -> Result<[LineChart; 2]> {
        let (lo, hi) = self.impact_region_m()?;
        let (w0, w1) = self.window_span_m()?;
        Ok([
            self.force_chart_over("Contact force around the impact", lo, hi)?,
            self.force_chart_over("Contact force over the whole wheel revolution", w0, w1)?,
        ])
    }

    /// The time in s at which the wheel of `h` is at `x_m` (linear between samples; the
    /// wheel moves at constant speed), clamped to the recorded span.
    fn time_at(h: &ModelHistory, x_m: f64) -> f64 {
        let xs = h.wheel_position_m;
        let i = xs.partition_point(|&x| x < x_m);
        match i {
            0 => h.time_s[0],
            i if i >= xs.len() => h.time_s[xs.len() - 1],
            i => {
                let (x0, x1) = (xs[i - 1], xs[i]);
                let u = if x1 > x0 { (x_m - x0) / (x1 - x0) } else { 0.0 };
                h.time_s[i - 1] + u * (h.time_s[i] - h.time_s[i - 1])
            }
        }
    }

    /// Rail acceleration (m/s^2, downwards positive) vs time relative to the impact (ms), for
    /// the wheel between the absolute positions `x_lo` and `x_hi` (m).
    fn acceleration_chart_over(&self, title: &str, x_lo: f64, x_hi: f64) -> Result<LineChart> {
        let mut series = Vec::new();
        let mut span = (f64::INFINITY, f64::NEG_INFINITY);
        for h in self.histories {
            let r = self.window_range(h)?;
            let t0 = Self::time_at(h, self.impact_position_m);
            let (lo, hi) = (Self::time_at(h, x_lo), Self::time_at(h, x_hi));
            span = (span.0.min(lo - t0), span.1.max(hi - t0));
            let (t, a): (Vec<f64>, Vec<f64>) = h.time_s[r.clone()]
                .iter()
                .zip(&h.rail_acceleration_m_s2[r])
                .filter(|(t, _)| (lo..=hi).contains(*t))
                .map(|(t, a)| ((t - t0) * 1e3, *a))
                .unzip();
            let (t, a) = decimate_min_max(&t, &a, TIME_PLOT_BUCKETS);
            series.push(Series::line(model_label(h.model), t, a));
        }
        if span.0.partial_cmp(&span.1) != Some(std::cmp::Ordering::Less) {
            bail!("acceleration_time: no samples between {x_lo} and {x_hi} m");
        }
        Ok(LineChart {
            title: title.into(),
            subtitle: self.subtitle(),
            x: Axis::linear("Time relative to the impact (ms)")
                .with_range(span.0 * 1e3, span.1 * 1e3),
            y: Axis::linear("Rail acceleration, downwards positive (m/s²)"),
            series,
        })
    }

    /// Rail acceleration at the accelerometer vs time relative to the impact: over the
    /// stretch of the impact panel of `force_time` and over the whole revolution, the panels
    /// of `acceleration_time`.
    pub fn acceleration_time_charts(&self) -> Result<[LineChart; 2]> {
        let (lo, hi) = self.impact_region_m()?;
        let (w0, w1) = self.window_span_m()?;
        Ok([
            self.acceleration_chart_over(
                "Rail acceleration at the accelerometer around the impact",
                lo,
                hi,
            )?,
            self.acceleration_chart_over(
                "Rail acceleration at the accelerometer over the whole wheel revolution",
                w0,
                w1,
            )?,
        ])
    }

    /// A band-level chart of one quantity of every model.
    fn band_chart(
        &self,
        title: &str,
        quantity: &str,
        unit: &str,
        pick: impl Fn(&ModelSpectra) -> &BandSpectrum,
        measured: Option<&MeasuredSpectrum>,
    ) -> Result<LineChart> {
        let models = ordered(self.spectra);
        let Some(first) = models.first() else {
            bail!("{title}: no model spectra");
        };
        let spectrum = pick(first);
        let (Some(lo), Some(hi)) = (spectrum.bands.first(), spectrum.bands.last()) else {
            bail!("{title}: no bands");
        };
        let centres =
            |s: &BandSpectrum| -> Vec<f64> { s.bands.iter().map(|b| b.centre_hz()).collect() };
        let mut series: Vec<Series> = models
            .iter()
            .map(|m| {
                let s = pick(m);
                Series::line(model_label(&m.model), centres(s), s.levels_db())
                    .with_mark(Mark::LinePoints)
            })
            .collect();
        if let Some(measured) = measured {
            let (x, y): (Vec<f64>, Vec<f64>) = measured
                .bands
                .iter()
                .filter(|m| spectrum.bands.contains(&m.band))
                .map(|m| (m.band.centre_hz(), m.level_db))
                .unzip();
            series.push(Series::line("measured", x, y).with_mark(Mark::LinePoints));
        }
        let ticks = Tick::octaves(&spectrum.bands);
        Ok(LineChart {
            title: title.into(),
            subtitle: self.subtitle(),
            x: Axis::log("One-third-octave band centre frequency (Hz)")
                .with_range(lo.lower_edge_hz(), hi.upper_edge_hz())
                .with_ticks(ticks, centres(spectrum)),
            y: Axis::linear(format!(
                "{quantity} level (dB re {} {unit})",
                reference_text(spectrum.reference)
            )),
            series,
        })
    }

    /// One-third-octave contact-force levels (paper Fig. 8).
    pub fn force_spectrum_chart(&self) -> Result<LineChart> {
        self.band_chart(
            "Contact force spectrum, one wheel revolution",
            "Contact force",
            "N",
            |m| &m.force,
            None,
        )
    }

    /// One-third-octave rail-acceleration levels, with the measurement (paper Fig. 9).
    pub fn acceleration_spectrum_chart(&self) -> Result<LineChart> {
        self.band_chart(
            "Rail acceleration spectrum, one wheel revolution",
            "Rail acceleration",
            "m/s²",
            |m| &m.acceleration,
            self.measured,
        )
    }

    /// Write all four plots as `STEM.png` and `STEM.svg` in `dir` (the two time plots as
    /// two panels, one above the other); returns the paths. The four plots are rendered in
    /// parallel (each file's bytes are those of a serial render); the first error in
    /// [`PLOT_STEMS`] order is returned.
    pub fn write_all(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        let ((force_time, force_spectrum), (acc_spectrum, acc_time)) = rayon::join(
            || {
                rayon::join(
                    || {
                        LineChart::save_panels_png_and_svg(
                            &self.force_time_charts()?,
                            1,
                            dir,
                            PLOT_STEMS[0],
                        )
                    },
                    || {
                        self.force_spectrum_chart()?
                            .save_png_and_svg(dir, PLOT_STEMS[1])
                    },
                )
            },
            || {
                rayon::join(
                    || {
                        self.acceleration_spectrum_chart()?
                            .save_png_and_svg(dir, PLOT_STEMS[2])
                    },
                    || {
                        LineChart::save_panels_png_and_svg(
                            &self.acceleration_time_charts()?,
                            1,
                            dir,
                            PLOT_STEMS[3],
                        )
                    },
                )
            },
        );
        force_time
            .and(force_spectrum)
            .and(acc_spectrum)
            .and(acc_time)?;
        Ok(PLOT_STEMS
            .iter()
            .flat_map(|stem| ["png", "svg"].map(|e| dir.join(format!("{stem}.{e}"))))
            .collect())
    }
}
