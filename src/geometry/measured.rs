//! Measured wheel surface maps: radial deviation r(s, y) sampled on lines around the wheel.
//!
//! CSV format (docs/scenario.md, "Measured surface map"): lines starting with `#` are comments; the
//! first other line is the header, `s_m,<y_1>,<y_2>,...`: a label for the arc-length column,
//! then the transverse position in m of each measured line (strictly increasing, at least two
//! lines); each following row holds the arc length s in m (strictly increasing, evenly spaced
//! to within 1 % of the median spacing, spanning at most the circumference) and the radial
//! deviation in m on each line (positive = material standing out).
//!
//! Interpolation (bilinear, exact at the samples to rounding):
//! - along s, linear between consecutive samples. A map that covers the whole circumference
//!   (first-to-last span plus one spacing reaches 2 pi R to within 1 %) is periodic: between the
//!   last sample and the first one plus 2 pi R it is linear too. A shorter map is zero (no
//!   deviation) outside its span;
//! - across y, linear between neighbouring lines; beyond the outermost lines the outermost
//!   line's value is held constant.

use super::GeometryError;

/// Largest relative deviation of a sampling step from the mean step.
pub const UNEVEN_TOLERANCE: f64 = 0.01;

/// Largest radial deviation of a map, as a fraction of the wheel radius (the bound on every
/// depth of the wheel surface, [`crate::scenario::MAX_DEPTH_OF_RADIUS`]).
pub const MAX_DEVIATION_OF_RADIUS: f64 = crate::scenario::MAX_DEPTH_OF_RADIUS;

/// A surface map r(s, y) on measured lines (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMap {
    arcs_m: Vec<f64>,
    ys_m: Vec<f64>,
    /// Row-major: `values[i_s * ys_m.len() + i_y]`, radial deviation in m.
    values: Vec<f64>,
    circumference_m: f64,
    mean_step_m: f64,
    /// 1 / `mean_step_m`.
    inv_step: f64,
    /// Whether every sample lies at s_0 + i * mean step to 1e-9 of a step (then the
    /// interval is found by arithmetic alone).
    uniform: bool,
    periodic: bool,
}

/// Interpolation weights across y: `value = (1 - w) line[i0] + w line[i1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineWeights {
    i0: usize,
    i1: usize,
    w: f64,
}

/// Position along the arc: `value = (1 - w) row[i0] + w row[i1]` (0 outside a short map).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcWeights {
    i0: usize,
    i1: usize,
    w: f64,
    /// Length in m of the interval [row i0, row i1].
    len: f64,
    inside: bool,
}

impl ArcWeights {
    const OUTSIDE: Self = Self {
        i0: 0,
        i1: 0,
        w: 0.0,
        len: 0.0,
        inside: false,
    };

    /// The interval strictly between two distinct rows (i0, i1) and the weight w in it, when
    /// there is one (inside the map, not on a sample): value = (1 - w) r_i0 + w r_i1.
    #[inline]
    pub fn interval(self) -> Option<(usize, usize, f64)> {
        (self.inside && self.i0 != self.i1).then_some((self.i0, self.i1, self.w))
    }

    /// The weight w in the interval and the interval's length len in m: the two terms of
    /// [`ArcWeights::shifted_weight`], for callers that form w + ds / len themselves.
    #[inline]
    pub fn weight_and_length_m(self) -> (f64, f64) {
        (self.w, self.len)
    }

    /// The weight `ds_m` further along the arc, w + ds / len, if that stays inside the same
    /// interval (as [`ArcWeights::shifted`]).
    #[inline]
    pub fn shifted_weight(self, ds_m: f64) -> Option<f64> {
        let w = self.w + ds_m / self.len;
        (0.0..=1.0).contains(&w).then_some(w)
    }

    /// The weights `ds_m` further along the arc if that stays inside the same interval
    /// (strictly between two distinct rows), else `None`.
    #[inline]
    pub fn shifted(self, ds_m: f64) -> Option<Self> {
        if !self.inside || self.i0 == self.i1 {
            return None;
        }
        let w = self.w + ds_m / self.len;
        (0.0..=1.0).contains(&w).then_some(Self { w, ..self })
    }
}

/// A structural defect: the row index (or `None` for the header) and the message.
type Defect = (Option<usize>, usize, String);

fn check_lines(ys: &[f64]) -> Result<(), Defect> {
    for (j, y) in ys.iter().enumerate() {
        if !y.is_finite() {
            return Err((
                None,
                j + 1,
                format!("line position {y} is not a finite number"),
            ));
        }
        if j > 0 && *y <= ys[j - 1] {
            let what = if *y == ys[j - 1] {
                "duplicate"
            } else {
                "decreasing"
            };
            return Err((
                None,
                j + 1,
                format!(
                    "{what} line position {y} m after {} m: positions must increase strictly",
                    ys[j - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// Check the arc positions; returns the mean step.
fn check_arcs(arcs: &[f64], circumference_m: f64) -> Result<f64, Defect> {
    if arcs.len() < 2 {
        return Err((
            None,
            0,
            format!("{} data row(s): at least two are needed", arcs.len()),
        ));
    }
    for i in 1..arcs.len() {
        if arcs[i] <= arcs[i - 1] {
            let what = if arcs[i] == arcs[i - 1] {
                "duplicate"
            } else {
                "decreasing"
            };
            return Err((
                Some(i),
                0,
                format!(
                    "{what} arc length {} m after {} m: arc lengths must increase strictly",
                    arcs[i],
                    arcs[i - 1]
                ),
            ));
        }
    }
    let span = arcs[arcs.len() - 1] - arcs[0];
    if span > circumference_m * (1.0 + 1e-9) {
        return Err((
            Some(arcs.len() - 1),
            1,
            format!(
                "the map spans {span} m, longer than the wheel circumference {circumference_m} m \
                 (2 pi R, R = {} m)",
                circumference_m / (2.0 * std::f64::consts::PI)
            ),
        ));
    }
    // The reference step is the median, so that a single odd step is the one reported.
    let mut steps: Vec<f64> = arcs.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    for i in 1..arcs.len() {
        let step = arcs[i] - arcs[i - 1];
        if (step - median).abs() > UNEVEN_TOLERANCE * median {
            return Err((
                Some(i),
                1,
                format!(
                    "uneven sampling: step {step} m differs from the typical (median) step \
                     {median} m by more than {} %",
                    UNEVEN_TOLERANCE * 100.0
                ),
            ));
        }
    }
    Ok(span / (arcs.len() - 1) as f64)
}

impl SurfaceMap {
    /// A map from arc positions `arcs_m`, line positions `ys_m` (at least one) and row-major
    /// values, checked like a file (without line numbers in the errors).
    pub fn new(
        arcs_m: Vec<f64>,
        ys_m: Vec<f64>,
        values: Vec<f64>,
        circumference_m: f64,
    ) -> Result<Self, GeometryError> {
        let defect = |(_, _, m): Defect| GeometryError::invalid("surface map", "given", m);
        if ys_m.is_empty() {
            return Err(GeometryError::invalid(
                "surface map",
                "no lines",
                "at least one line",
            ));
        }
        check_lines(&ys_m).map_err(defect)?;
        let mean_step_m = check_arcs(&arcs_m, circumference_m).map_err(defect)?;
        if values.len() != arcs_m.len() * ys_m.len() {
            return Err(GeometryError::invalid(
                "surface map values",
                values.len(),
                format!("{} x {} values", arcs_m.len(), ys_m.len()),
            ));
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(GeometryError::invalid(
                "surface map value",
                v,
                "a finite number",
            ));
        }
        Ok(Self::assemble(
            arcs_m,
            ys_m,
            values,
            circumference_m,
            mean_step_m,
        ))
    }

    fn assemble(
        arcs_m: Vec<f64>,
        ys_m: Vec<f64>,
        values: Vec<f64>,
        circumference_m: f64,
        mean_step_m: f64,
    ) -> Self {
        let span = arcs_m[arcs_m.len() - 1] - arcs_m[0];
        let periodic = circumference_m - span <= (1.0 + UNEVEN_TOLERANCE) * mean_step_m;
        let uniform = arcs_m
            .iter()
            .enumerate()
            .all(|(i, s)| (s - (arcs_m[0] + i as f64 * mean_step_m)).abs() <= 1e-9 * mean_step_m);
        Self {
            inv_step: 1.0 / mean_step_m,
            uniform,
            arcs_m,
            ys_m,
            values,
            circumference_m,
            mean_step_m,
            periodic,
        }
    }

    /// Parse the CSV format of the module documentation (read by [`crate::table`]: UTF-8,
    /// an optional byte-order mark, `#` comments). `origin` names the source in errors;
    /// `circumference_m` is the wheel's 2 pi R. Radial deviations must stay below
    /// [`MAX_DEVIATION_OF_RADIUS`] times R (a deeper surface is not a wheel flat).
    pub fn parse_csv(
        text: impl AsRef<[u8]>,
        origin: &str,
        circumference_m: f64,
    ) -> Result<Self, GeometryError> {
        let err = |line: u64, col: usize, msg: String| {
            GeometryError::format(origin, line as usize, col, msg)
        };
        let radius_m = circumference_m / (2.0 * std::f64::consts::PI);
        let max_deviation_m = MAX_DEVIATION_OF_RADIUS * radius_m;
        let mut header_line = None;
        let mut ys: Vec<f64> = Vec::new();
        let mut arcs = Vec::new();
        let mut values = Vec::new();
        let mut line_of_row = Vec::new();
        crate::table::for_each_row(text.as_ref(), |line, cells| {
            let at = |col: usize, msg: String| crate::table::TableError {
                line,
                column: col,
                message: msg,
            };
            if header_line.is_none() {
                header_line = Some(line);
                for (j, cell) in cells.iter().enumerate().skip(1) {
                    let y = crate::table::finite_number(cell).map_err(|m| {
                        at(
                            j + 1,
                            format!("header: {m} (expected a transverse position in m)"),
                        )
                    })?;
                    ys.push(y);
                }
                if ys.len() < 2 {
                    return Err(at(
                        0,
                        format!(
                            "{} measured line(s) in the header: at least two are needed \
                             (header `s_m,<y_1>,<y_2>,...`)",
                            ys.len()
                        ),
                    ));
                }
                return check_lines(&ys).map_err(|(_, col, m)| at(col + 1, m));
            }
            if cells.len() != ys.len() + 1 {
                return Err(at(
                    0,
                    format!(
                        "{} columns, expected {} as in the header",
                        cells.len(),
                        ys.len() + 1
                    ),
                ));
            }
            for (j, cell) in cells.iter().enumerate() {
                let v = crate::table::finite_number(cell).map_err(|m| at(j + 1, m))?;
                if j == 0 {
                    arcs.push(v);
                } else if v.abs() >= max_deviation_m {
                    return Err(at(
                        j + 1,
                        format!(
                            "radial deviation {v} m: expected less than {max_deviation_m} m in \
                             magnitude ({MAX_DEVIATION_OF_RADIUS} of the wheel radius {radius_m} m)"
                        ),
                    ));
                } else {
                    values.push(v);
                }
            }
            line_of_row.push(line);
            Ok(())
        })
        .map_err(|e| err(e.line, e.column, e.message))?;
        let Some(header_line) = header_line else {
            return Err(err(
                0,
                0,
                "empty file: expected a header `s_m,<y_1>,<y_2>,...`".into(),
            ));
        };
        if arcs.is_empty() {
            return Err(err(header_line, 0, "no data rows after the header".into()));
        }
        let mean = check_arcs(&arcs, circumference_m)
            .map_err(|(row, col, m)| err(row.map_or(header_line, |r| line_of_row[r]), col, m))?;
        Ok(Self::assemble(arcs, ys, values, circumference_m, mean))
    }

    /// The map in the CSV format, every value written with the shortest exact (round-trip)
    /// decimal representation, preceded by `comments` as `#` lines.
    pub fn to_csv(&self, comments: &[String]) -> String {
        use std::fmt::Write;
        let mut out = String::with_capacity(self.values.len() * 14);
        for c in comments {
            for l in c.lines() {
                let _ = writeln!(out, "# {l}");
            }
        }
        out.push_str("s_m");
        for y in &self.ys_m {
            let _ = write!(out, ",{y}");
        }
        out.push('\n');
        for (i, s) in self.arcs_m.iter().enumerate() {
            let _ = write!(out, "{s}");
            for v in self.row(i) {
                let _ = write!(out, ",{v}");
            }
            out.push('\n');
        }
        out
    }

    /// Arc positions of the samples in m.
    pub fn arcs_m(&self) -> &[f64] {
        &self.arcs_m
    }

    /// Transverse positions of the lines in m.
    pub fn ys_m(&self) -> &[f64] {
        &self.ys_m
    }

    /// Mean sampling step along the arc in m.
    pub fn step_m(&self) -> f64 {
        self.mean_step_m
    }

    /// Whether the map covers the whole circumference (and is interpolated periodically).
    pub fn is_periodic(&self) -> bool {
        self.periodic
    }

    /// The values of sample row `i` (one per line), in m.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.ys_m.len();
        &self.values[i * n..(i + 1) * n]
    }

    /// The samples of line `j` along the arc, in m.
    pub fn line(&self, j: usize) -> Vec<f64> {
        (0..self.arcs_m.len()).map(|i| self.row(i)[j]).collect()
    }

    /// Interpolation weights across the lines at transverse position `y_m` (linear between
    /// lines, the outermost line held beyond them).
    pub fn line_weights(&self, y_m: f64) -> LineWeights {
        let ys = &self.ys_m;
        let n = ys.len();
        if n == 1 || y_m <= ys[0] {
            return LineWeights {
                i0: 0,
                i1: 0,
                w: 0.0,
            };
        }
        if y_m >= ys[n - 1] {
            return LineWeights {
                i0: n - 1,
                i1: n - 1,
                w: 0.0,
            };
        }
        let i = ys.partition_point(|&v| v <= y_m) - 1;
        LineWeights {
            i0: i,
            i1: i + 1,
            w: (y_m - ys[i]) / (ys[i + 1] - ys[i]),
        }
    }

    /// r at sample rows `i0` and `i1` with the line weights `lw` (the two ends of an arc
    /// interval, [`ArcWeights::interval`]), in m.
    #[inline]
    pub fn row_pair(&self, i0: usize, i1: usize, lw: LineWeights) -> (f64, f64) {
        (self.at_row(i0, lw), self.at_row(i1, lw))
    }

    #[inline]
    fn at_row(&self, i: usize, lw: LineWeights) -> f64 {
        let n = self.ys_m.len();
        (1.0 - lw.w) * self.values[i * n + lw.i0] + lw.w * self.values[i * n + lw.i1]
    }

    /// The interval of arc length `s_m` (any real, taken periodically) and the weight within
    /// it (see the module documentation for the seam and the zero extension).
    pub fn arc_weights(&self, s_m: f64) -> ArcWeights {
        let arcs = &self.arcs_m;
        let n = arcs.len();
        let s0 = arcs[0];
        let s = if s_m >= s0 && s_m < s0 + self.circumference_m {
            s_m
        } else {
            s0 + (s_m - s0).rem_euclid(self.circumference_m)
        };
        let last = arcs[n - 1];
        if s > last {
            if !self.periodic {
                return ArcWeights::OUTSIDE;
            }
            let gap = s0 + self.circumference_m - last;
            let w = if gap > 0.0 {
                ((s - last) / gap).min(1.0)
            } else {
                0.0
            };
            return ArcWeights {
                i0: n - 1,
                i1: 0,
                w,
                len: gap,
                inside: true,
            };
        }
        if self.uniform {
            let t = (s - s0) * self.inv_step;
            let nearest = t.round();
            if (t - nearest).abs() < 1e-9 {
                // On a sample (to the grid's 1e-9 tolerance): its value, exactly.
                let i = (nearest as usize).min(n - 1);
                return ArcWeights {
                    i0: i,
                    i1: i,
                    w: 0.0,
                    len: self.mean_step_m,
                    inside: true,
                };
            }
            let i = (t as usize).min(n - 2);
            return ArcWeights {
                i0: i,
                i1: i + 1,
                w: (t - i as f64).clamp(0.0, 1.0),
                len: self.mean_step_m,
                inside: true,
            };
        }
        // Even sampling: the index guess is within one or two of the interval.
        let mut i = (((s - s0) * self.inv_step) as usize).min(n - 2);
        while i > 0 && arcs[i] > s {
            i -= 1;
        }
        while i + 1 < n - 1 && arcs[i + 1] <= s {
            i += 1;
        }
        let len = arcs[i + 1] - arcs[i];
        ArcWeights {
            i0: i,
            i1: i + 1,
            w: (s - arcs[i]) / len,
            len,
            inside: true,
        }
    }

    /// r in m from arc and line weights (bilinear).
    #[inline]
    pub fn value_at(&self, aw: ArcWeights, lw: LineWeights) -> f64 {
        if !aw.inside {
            return 0.0;
        }
        if aw.w == 0.0 {
            return self.at_row(aw.i0, lw);
        }
        (1.0 - aw.w) * self.at_row(aw.i0, lw) + aw.w * self.at_row(aw.i1, lw)
    }

    /// r(s, y) in m with precomputed line weights (see the module documentation).
    pub fn value_with(&self, s_m: f64, lw: LineWeights) -> f64 {
        self.value_at(self.arc_weights(s_m), lw)
    }

    /// r(s, y) in m: bilinear interpolation (see the module documentation).
    pub fn value_m(&self, s_m: f64, y_m: f64) -> f64 {
        self.value_with(s_m, self.line_weights(y_m))
    }
}
