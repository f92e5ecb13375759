//! Line charts as PNG and SVG with a bundled font (DejaVu Sans), so no system font library is
//! needed. One description ([`LineChart`]) renders to both formats; axes may be logarithmic.

use crate::atomic::produce_atomic;
use crate::contact::PressureField;
use crate::signal::ThirdOctaveBand;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// The font family name every chart uses.
pub const FONT: &str = "sans-serif";

static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Register the bundled font with plotters (idempotent). Call before drawing any text with
/// plotters directly; the functions of this module call it themselves.
pub fn ensure_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The bundled TTF is a valid font; failure here would be a build defect.
        if plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_err() {
            panic!("bundled font assets/DejaVuSans.ttf is not a valid TTF");
        }
    });
}

/// Colours of successive series: the colour-blind-safe Okabe–Ito palette (first six), then
/// six of Paul Tol's "muted" colours, twelve distinguishable colours in all (the measured
/// wheel maps have twelve lines).
pub const PALETTE: [RGBColor; 12] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(136, 34, 85),
    RGBColor(153, 153, 51),
    RGBColor(68, 170, 153),
    RGBColor(170, 68, 153),
    RGBColor(51, 34, 136),
];

/// Line width of every series in pixels ([`Mark::Thick`]: twice this).
pub const LINE_WIDTH: u32 = 2;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A continuous line.
    Line,
    /// A line with a circle at each point.
    LinePoints,
    /// A dashed line (also dashed in the legend).
    Dashed,
    /// A continuous line twice as wide: the series to emphasise.
    Thick,
}

/// One named data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text; empty = no legend entry (e.g. a marker or a further segment of a curve
    /// already named).
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Drawing style.
    pub mark: Mark,
    /// Index into [`PALETTE`]; `None` = the series' own position in the chart.
    pub colour: Option<usize>,
}

impl Series {
    /// A line series.
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            mark: Mark::Line,
            colour: None,
        }
    }

    /// The same series drawn with another mark.
    pub fn with_mark(mut self, mark: Mark) -> Self {
        self.mark = mark;
        self
    }

    /// The same series drawn in colour `PALETTE[index % 12]` (series that belong together,
    /// such as a curve and its marker, share one).
    pub fn with_colour(mut self, index: usize) -> Self {
        self.colour = Some(index);
        self
    }
}

/// A labelled tick mark (with a grid line) at a given axis value.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// Position on the axis.
    pub value: f64,
    /// Text under the tick, e.g. "31.5" or "1k".
    pub label: String,
}

impl Tick {
    /// Labelled ticks at the octave bands among `bands` (every third one-third-octave band,
    /// 31.5, 63, 125, ... Hz, IEC 61260 nominal labels).
    pub fn octaves(bands: &[ThirdOctaveBand]) -> Vec<Tick> {
        bands
            .iter()
            .filter(|b| b.index.rem_euclid(3) == 0)
            .map(|b| Tick {
                value: b.centre_hz(),
                label: b.label(),
            })
            .collect()
    }
}

/// An axis: label (with unit), scale, optional fixed range, optional explicit ticks.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Axis label including the unit, e.g. "Frequency (Hz)".
    pub label: String,
    /// Logarithmic scale.
    pub log: bool,
    /// Fixed range; `None` fits the data.
    pub range: Option<(f64, f64)>,
    /// Explicit labelled ticks; empty = chosen automatically (on a logarithmic axis: the
    /// decades, with 2 and 5 times them when the axis spans less than three decades, and
    /// light grid lines at 2..9 times each decade). Supported on logarithmic axes only
    /// (e.g. one-third-octave band centres); refused on a linear axis when rendering.
    pub ticks: Vec<Tick>,
    /// Positions of light grid lines without labels, used with `ticks`.
    pub minor_ticks: Vec<f64>,
}

impl Axis {
    /// A linear axis fitted to the data.
    pub fn linear(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            log: false,
            range: None,
            ticks: Vec::new(),
            minor_ticks: Vec::new(),
        }
    }

    /// A logarithmic axis fitted to the data.
    pub fn log(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            log: true,
            range: None,
            ticks: Vec::new(),
            minor_ticks: Vec::new(),
        }
    }

    /// The same axis with a fixed range.
    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }

    /// The same axis with explicit labelled ticks and unlabelled light grid lines.
    pub fn with_ticks(mut self, ticks: Vec<Tick>, minor_ticks: Vec<f64>) -> Self {
        self.ticks = ticks;
        self.minor_ticks = minor_ticks;
        self
    }
}

/// A chart of line series.
#[derive(Debug, Clone)]
pub struct LineChart {
    /// Title above the plot.
    pub title: String,
    /// Second, smaller title line (the case: speed, flat, models); empty = none.
    pub subtitle: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The data.
    pub series: Vec<Series>,
}

/// Pixel size of rendered charts.
pub const SIZE: (u32, u32) = (1000, 640);

impl LineChart {
    /// Render to `path` as PNG or SVG, chosen by its extension (`.png` / `.svg`), atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        ensure_font();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        produce_atomic(path, |tmp| match ext.as_deref() {
            Some("png") => {
                let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
                self.render(&root)?;
                root.present().map_err(|e| anyhow!("{e}"))
            }
            Some("svg") => {
                let root = SVGBackend::new(tmp, SIZE).into_drawing_area();
                self.render(&root)?;
                root.present().map_err(|e| anyhow!("{e}"))
            }
            _ => Err(anyhow!(
                "unknown plot format for {}: use .png or .svg",
                path.display()
            )),
        })
    }

    /// Render as both `stem.png` and `stem.svg` in `dir` (the two in parallel; each file is
    /// the same as rendered alone).
    pub fn save_png_and_svg(&self, dir: &Path, stem: &str) -> Result<()> {
        let (png, svg) = rayon::join(
            || self.save(&dir.join(format!("{stem}.png"))),
            || self.save(&dir.join(format!("{stem}.svg"))),
        );
        png.and(svg)
    }

    /// Render `charts` side by side, `columns` per row, into one `stem.png` and `stem.svg`
    /// in `dir` (each panel [`SIZE`]; the two files in parallel).
    pub fn save_panels_png_and_svg(
        charts: &[LineChart],
        columns: usize,
        dir: &Path,
        stem: &str,
    ) -> Result<()> {
        ensure_font();
        let columns = columns.clamp(1, charts.len().max(1));
        let rows = charts.len().div_ceil(columns).max(1);
        let size = (SIZE.0 * columns as u32, SIZE.1 * rows as u32);
        fn draw<DB: DrawingBackend>(
            root: DrawingArea<DB, Shift>,
            charts: &[LineChart],
            rows: usize,
            columns: usize,
        ) -> Result<()>
        where
            DB::ErrorType: 'static,
        {
            root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
            for (chart, area) in charts.iter().zip(root.split_evenly((rows, columns))) {
                chart.render(&area)?;
            }
            root.present().map_err(|e| anyhow!("{e}"))
        }
        let (png, svg) = rayon::join(
            || {
                produce_atomic(&dir.join(format!("{stem}.png")), |tmp| {
                    draw(
                        BitMapBackend::new(tmp, size).into_drawing_area(),
                        charts,
                        rows,
                        columns,
                    )
                })
            },
            || {
                produce_atomic(&dir.join(format!("{stem}.svg")), |tmp| {
                    draw(
                        SVGBackend::new(tmp, size).into_drawing_area(),
                        charts,
                        rows,
                        columns,
                    )
                })
            },
        );
        png.and(svg)
    }

    /// The data range of an axis: fixed, or the span of the finite (positive, for log) data
    /// with a margin.
    fn range(&self, axis: &Axis, pick: impl Fn(&Series) -> &[f64]) -> Result<(f64, f64)> {
        if let Some(r) = axis.range {
            return Ok(r);
        }
        let values = self
            .series
            .iter()
            .flat_map(|s| pick(s).iter().copied())
            .filter(|v| v.is_finite() && (!axis.log || *v > 0.0));
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(anyhow!(
                "chart '{}': no finite data for '{}'",
                self.title,
                axis.label
            ));
        }
        Ok(if axis.log {
            let (lo, hi) = if hi > lo {
                (lo, hi)
            } else {
                (lo / 2.0, hi * 2.0)
            };
            (lo / 1.1, hi * 1.1)
        } else {
            let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
            (lo - 0.05 * span, hi + 0.05 * span)
        })
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
        root.fill(&WHITE).map_err(err)?;
        let (x0, x1) = self.range(&self.x, |s| &s.x)?;
        let (y0, y1) = self.range(&self.y, |s| &s.y)?;
        for axis in [&self.x, &self.y] {
            if !axis.ticks.is_empty() && !axis.log {
                return Err(anyhow!(
                    "chart '{}': explicit ticks are supported on logarithmic axes only",
                    self.title
                ));
            }
        }
        let mut area = root
            .margin(10, 0, 0, 0)
            .titled(&self.title, (FONT, 26))
            .map_err(err)?;
        if !self.subtitle.is_empty() {
            area = area.titled(&self.subtitle, (FONT, 18)).map_err(err)?;
        }
        let (xt, xm) = log_axis_ticks(&self.x, x0, x1);
        let (yt, ym) = log_axis_ticks(&self.y, y0, y1);
        let keyed = |lo: f64, hi: f64, t: &[Tick], m: &[f64]| {
            (lo..hi)
                .log_scale()
                .with_key_points(t.iter().map(|t| t.value).collect())
                .with_light_points(m.iter().copied())
        };
        let (xl, yl) = ((xt.as_slice(), x1 - x0), (yt.as_slice(), y1 - y0));
        match (self.x.log, self.y.log) {
            (false, false) => self.render_in(&area, x0..x1, y0..y1, xl, yl),
            (true, false) => self.render_in(&area, keyed(x0, x1, &xt, &xm), y0..y1, xl, yl),
            (false, true) => self.render_in(&area, x0..x1, keyed(y0, y1, &yt, &ym), xl, yl),
            (true, true) => self.render_in(
                &area,
                keyed(x0, x1, &xt, &xm),
                keyed(y0, y1, &yt, &ym),
                xl,
                yl,
            ),
        }
    }

    fn render_in<DB, X, Y>(
        &self,
        area: &DrawingArea<DB, Shift>,
        xr: X,
        yr: Y,
        (x_ticks, x_span): (&[Tick], f64),
        (y_ticks, y_span): (&[Tick], f64),
    ) -> Result<()>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
        let mut chart = ChartBuilder::on(area)
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(90)
            .build_cartesian_2d(xr, yr)
            .map_err(err)?;
        let x_label = |v: &f64| axis_label(x_ticks, x_span, *v);
        let y_label = |v: &f64| axis_label(y_ticks, y_span, *v);
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(&self.x.label)
            .y_desc(&self.y.label)
            .label_style((FONT, 17))
            .axis_desc_style((FONT, 20))
            .max_light_lines(4)
            .bold_line_style(RGBColor(205, 205, 205))
            .light_line_style(RGBColor(242, 242, 242))
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label);
        mesh.draw().map_err(err)?;
        let mut pixels: Vec<(i32, i32)> = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[s.colour.unwrap_or(i) % PALETTE.len()];
            let points: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(&s.y)
                    .filter(|(x, y)| {
                        x.is_finite()
                            && y.is_finite()
                            && (!self.x.log || **x > 0.0)
                            && (!self.y.log || **y > 0.0)
                    })
                    .map(|(x, y)| (*x, *y))
                    .collect();
            // Where the series runs on screen (points and segment midpoints), to keep the
            // legend off the curves.
            for w in points.windows(2) {
                let (a, b) = (chart.backend_coord(&w[0]), chart.backend_coord(&w[1]));
                for k in 0..4 {
                    pixels.push((a.0 + (b.0 - a.0) * k / 4, a.1 + (b.1 - a.1) * k / 4));
                }
            }
            if let Some(last) = points.last() {
                pixels.push(chart.backend_coord(last));
            }
            let width = if s.mark == Mark::Thick {
                2 * LINE_WIDTH
            } else {
                LINE_WIDTH
            };
            let style = color.stroke_width(width);
            let anno = match s.mark {
                Mark::Line | Mark::Thick => chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(err)?,
                Mark::Dashed => chart
                    .draw_series(DashedLineSeries::new(points, 8, 5, style))
                    .map_err(err)?,
                Mark::LinePoints => {
                    chart
                        .draw_series(
                            points
                                .iter()
                                .map(|&(x, y)| Circle::new((x, y), 3, color.filled())),
                        )
                        .map_err(err)?;
                    chart
                        .draw_series(LineSeries::new(points, style))
                        .map_err(err)?
                }
            };
            if s.label.is_empty() {
                continue;
            }
            let dashed = s.mark == Mark::Dashed;
            anno.label(s.label.clone()).legend(move |(x, y)| {
                // The legend sample drawn like the series: dashed, or a line of its width.
                let [(a0, b0), (a1, b1), (a2, b2)] = if dashed {
                    [(0, 8), (13, 21), (26, 30)]
                } else {
                    [(0, 10), (10, 20), (20, 30)]
                };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(a0, 0), (b0, 0)], style)
                    + PathElement::new(vec![(a1, 0), (b1, 0)], style)
                    + PathElement::new(vec![(a2, 0), (b2, 0)], style)
            });
        }
        let position = self.legend_position(&chart.plotting_area().get_pixel_range(), &pixels);
        chart
            .configure_series_labels()
            .label_font((FONT, 18))
            .legend_area_size(42)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(120, 120, 120))
            .position(position)
            .draw()
            .map_err(err)?;
        Ok(())
    }

    /// The corner of the plotting area (pixel ranges `area`) whose legend-sized box covers
    /// the fewest of the series' screen points; upper right on a tie.
    fn legend_position(
        &self,
        area: &(std::ops::Range<i32>, std::ops::Range<i32>),
        pixels: &[(i32, i32)],
    ) -> SeriesLabelPosition {
        let longest = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .max()
            .unwrap_or(0) as i32;
        let entries = self.series.iter().filter(|s| !s.label.is_empty()).count() as i32;
        // 18 px font: ~9 px per character, 24 px per row, plus the sample and padding.
        let (w, h) = (9 * longest + 70, 24 * entries + 20);
        let (xs, ys) = area;
        let corners = [
            (SeriesLabelPosition::UpperRight, xs.end - w, ys.start),
            (SeriesLabelPosition::UpperLeft, xs.start, ys.start),
            (SeriesLabelPosition::LowerRight, xs.end - w, ys.end - h),
            (SeriesLabelPosition::LowerLeft, xs.start, ys.end - h),
        ];
        let covered = |x0: i32, y0: i32| {
            pixels
                .iter()
                .filter(|(x, y)| (x0..x0 + w).contains(x) && (y0..y0 + h).contains(y))
                .count()
        };
        let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
        for (position, x0, y0) in corners {
            let n = covered(x0, y0);
            if n < best.1 {
                best = (position, n);
            }
        }
        best.0
    }
}

/// The labelled ticks and light grid lines of an axis on `[lo, hi]`: its explicit ones, or
/// for a logarithmic axis without them the decades (and 2 and 5 times them when the axis
/// spans less than three decades) with light lines at 2..9 times each decade; none for a
/// linear axis (plotters chooses them).
fn log_axis_ticks(axis: &Axis, lo: f64, hi: f64) -> (Vec<Tick>, Vec<f64>) {
    if !axis.log || !axis.ticks.is_empty() {
        return (axis.ticks.clone(), axis.minor_ticks.clone());
    }
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let labelled: &[f64] = if last - first <= 3 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let (mut ticks, mut minor) = (Vec::new(), Vec::new());
    for e in first..=last {
        let decade = 10f64.powi(e);
        for m in 1..10 {
            let v = m as f64 * decade;
            if v < lo * (1.0 - 1e-9) || v > hi * (1.0 + 1e-9) {
                continue;
            }
            if labelled.contains(&(m as f64)) {
                ticks.push(Tick {
                    value: v,
                    label: number_label(m as f64, e),
                });
            } else {
                minor.push(v);
            }
        }
    }
    (ticks, minor)
}

/// `m` x 10^`e` as a tick label: plain digits between 1e-3 and 1e5 ("0.05", "200",
/// "5000"), otherwise "m×10ⁿ" with a superscript exponent ("10⁻⁹", "2×10⁻⁹").
fn number_label(m: f64, e: i32) -> String {
    if (-3..=4).contains(&e) {
        return tidy(m * 10f64.powi(e));
    }
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits: String = e
        .unsigned_abs()
        .to_string()
        .chars()
        .map(|c| SUP[c.to_digit(10).unwrap_or(0) as usize])
        .collect();
    let power = format!("10{}{digits}", if e < 0 { "⁻" } else { "" });
    if m == 1.0 {
        power
    } else {
        format!("{}×{power}", tidy(m))
    }
}

/// A tick value without spurious decimals: "140" not "140.0", "0.25", "-1.5", "1e-7" for
/// values too small for six decimals.
pub fn tidy(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() < 1e-4 || v.abs() >= 1e7 {
        let s = format!("{v:e}");
        return s;
    }
    // Rounded to 6 significant digits, trailing zeros and point removed.
    let decimals = (5 - v.abs().log10().floor() as i32).clamp(0, 10) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// The label of an axis value: the explicit tick's when there are ticks, else the value
/// rounded to the precision the axis span `span` calls for (plotters steps by 1, 2 or 5 times
/// a power of ten, at least span / 20) and written by [`tidy`], so that float noise in the
/// tick positions ("5.55e-17" for 0) does not show.
fn axis_label(ticks: &[Tick], span: f64, v: f64) -> String {
    if ticks.is_empty() {
        let decimals = -(span / 20.0).log10().floor();
        if span > 0.0 && decimals.is_finite() && decimals.abs() < 15.0 {
            let scale = 10f64.powi(decimals as i32);
            return tidy((v * scale).round() / scale);
        }
        return tidy(v);
    }
    ticks
        .iter()
        .find(|t| (t.value - v).abs() <= 1e-9 * t.value.abs())
        .map_or_else(String::new, |t| t.label.clone())
}

/// Perceptually ordered colour ramp (viridis anchors) for t in [0, 1].
fn viridis(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * (ANCHORS.len() - 1) as f64;
    let k = (t.floor() as usize).min(ANCHORS.len() - 2);
    let f = t - k as f64;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    let mix = |u: f64, v: f64| (u + f * (v - u)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Heat map of an element pressure field (one filled rectangle per element, loaded
/// elements on the viridis ramp scaled to the largest pressure, unloaded ones light grey)
/// with a colour bar in MPa, as PNG, written atomically. A field without positive pressure
/// is an error (nothing to scale the colours to).
pub fn plot_pressure_map(path: &Path, p: &PressureField, title: &str) -> Result<()> {
    ensure_font();
    let pmax = p.pressure_pa.iter().copied().fold(0.0, f64::max);
    if pmax <= 0.0 {
        return Err(anyhow!(
            "no pressure to plot (zero force at the largest approach)"
        ));
    }
    let mm = 1e3;
    let x_lo = (p.x0_m - 0.5 * p.dx_m) * mm;
    let x_hi = (p.x0_m + (p.nx as f64 - 0.5) * p.dx_m) * mm;
    let y_lo = (p.y0_m - 0.5 * p.dy_m) * mm;
    let y_hi = (p.y0_m + (p.ny as f64 - 0.5) * p.dy_m) * mm;
    produce_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1000, 640)).into_drawing_area();
        let err = |e: &dyn std::fmt::Display| anyhow!("{e}");
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (main, bar) = root.split_horizontally(880);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, (FONT, 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("x along the rail (mm)")
            .y_desc("y across the rail (mm)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .disable_mesh()
            .draw()
            .map_err(|e| err(&e))?;
        chart
            .draw_series((0..p.ny).flat_map(|j| {
                (0..p.nx).map(move |i| {
                    let x = (p.x0_m + (i as f64 - 0.5) * p.dx_m) * mm;
                    let y = (p.y0_m + (j as f64 - 0.5) * p.dy_m) * mm;
                    let v = p.pressure_pa[j * p.nx + i];
                    let colour = if v > 0.0 {
                        viridis(v / pmax)
                    } else {
                        RGBColor(235, 235, 235)
                    };
                    Rectangle::new(
                        [(x, y), (x + p.dx_m * mm, y + p.dy_m * mm)],
                        colour.filled(),
                    )
                })
            }))
            .map_err(|e| err(&e))?;
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(50)
            .margin_bottom(57)
            .margin_right(10)
            .y_label_area_size(60)
            .caption("MPa", (FONT, 16))
            .build_cartesian_2d(0.0..1.0, 0.0..pmax * 1e-6)
            .map_err(|e| err(&e))?;
        scale
            .configure_mesh()
            .disable_x_axis()
            .disable_mesh()
            .label_style((FONT, 14))
            .draw()
            .map_err(|e| err(&e))?;
        let steps = 100;
        scale
            .draw_series((0..steps).map(|k| {
                let lo = pmax * 1e-6 * k as f64 / steps as f64;
                let hi = pmax * 1e-6 * (k + 1) as f64 / steps as f64;
                Rectangle::new(
                    [(0.0, lo), (1.0, hi)],
                    viridis((k as f64 + 0.5) / steps as f64).filled(),
                )
            }))
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart(log: bool) -> LineChart {
        let x: Vec<f64> = (1..100).map(|i| i as f64 * 10.0).collect();
        let y: Vec<f64> = x.iter().map(|v| 1.0 / v).collect();
        LineChart {
            title: "test".into(),
            subtitle: "case".into(),
            x: if log {
                Axis::log("f (Hz)")
            } else {
                Axis::linear("f (Hz)")
            },
            y: if log {
                Axis::log("y (m/N)")
            } else {
                Axis::linear("y (m/N)")
            },
            series: vec![Series::line("a", x.clone(), y.clone()), {
                Series::line("b", x, y.iter().map(|v| v * 2.0).collect()).with_mark(Mark::Dashed)
            }],
        }
    }

    #[test]
    fn writes_valid_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        for log in [false, true] {
            chart(log).save_png_and_svg(dir.path(), "c").unwrap();
            let png = std::fs::read(dir.path().join("c.png")).unwrap();
            assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
            assert!(
                png.len() > 5_000,
                "a chart with text is more than a blank image"
            );
            let svg = std::fs::read_to_string(dir.path().join("c.svg")).unwrap();
            assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
            assert!(svg.contains("f (Hz)"));
        }
        // No temporary files left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn explicit_ticks_label_a_log_axis() {
        let dir = tempfile::tempdir().unwrap();
        let ticks = vec![
            Tick {
                value: 31.6228,
                label: "31.5".into(),
            },
            Tick {
                value: 1000.0,
                label: "1k".into(),
            },
        ];
        let mut c = chart(true);
        c.x = c.x.with_ticks(ticks.clone(), vec![50.0, 500.0]);
        c.save(&dir.path().join("t.svg")).unwrap();
        let svg = std::fs::read_to_string(dir.path().join("t.svg")).unwrap();
        // The SVG backend writes each text on its own line.
        assert!(svg.contains("\n31.5\n") && svg.contains("\n1k\n"));
        // Only the given labels: the automatic ones (e.g. "100") are gone.
        assert!(!svg.contains("\n100\n"));
        let mut linear = chart(false);
        linear.x = linear.x.with_ticks(ticks, vec![]);
        assert!(linear.save(&dir.path().join("l.svg")).is_err());
    }

    #[test]
    fn tick_labels_have_no_spurious_decimals() {
        for (v, label) in [
            (140.0, "140"),
            (0.30000000000000004, "0.3"),
            (-1.5, "-1.5"),
            (0.0, "0"),
            (2.5e-3, "0.0025"),
            (4e-6, "4e-6"),
            (33000.0, "33000"),
        ] {
            assert_eq!(tidy(v), label, "{v}");
        }
        assert_eq!(number_label(1.0, -9), "10⁻⁹");
        assert_eq!(number_label(2.0, -10), "2×10⁻¹⁰");
        assert_eq!(number_label(5.0, 2), "500");
        assert_eq!(number_label(1.0, 3), "1000");
        // Float noise of a tick position is rounded away at the axis' precision.
        assert_eq!(axis_label(&[], 0.8, -5.551115123125783e-17), "0");
        assert_eq!(axis_label(&[], 0.8, -0.30000000000000004), "-0.3");
        assert_eq!(axis_label(&[], 150.0, 140.00000000000003), "140");
    }

    /// A log axis over 50..5000 is labelled at 1, 2, 5 x the decades with light lines at the
    /// other integers; over 1e-11..1e-7 only the decades are labelled.
    #[test]
    fn log_axes_get_labelled_decades_and_minor_ticks() {
        let (t, m) = log_axis_ticks(&Axis::log("f"), 50.0, 5000.0);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["50", "100", "200", "500", "1000", "2000", "5000"]);
        assert!(m.contains(&60.0) && m.contains(&3000.0) && !m.contains(&100.0));
        let (t, m) = log_axis_ticks(&Axis::log("r"), 1e-11, 1e-7);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["10⁻¹¹", "10⁻¹⁰", "10⁻⁹", "10⁻⁸", "10⁻⁷"]);
        assert_eq!(m.len(), 4 * 8);
    }

    #[test]
    fn unknown_extension_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        assert!(chart(false).save(&dir.path().join("c.jpg")).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
