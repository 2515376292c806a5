//! The report's figures, each drawn twice from one description: as SVG and as PNG.
//!
//! The PNG's text is drawn with DejaVu Sans, bundled in the binary (`assets/fonts/`), through
//! plotters' `ab_glyph` rasterizer: no system font library is needed. The SVG's text is left
//! to the viewer's sans-serif font and laid out with the same font's metrics.

use std::path::Path;
use std::sync::OnceLock;

use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::coord::ranged1d::Ranged;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::Error;
use super::decimate::{Frame, for_drawing};

/// The family every text of the figures uses.
pub const SANS: &str = "sans-serif";

/// DejaVu Sans 2.37 (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font as [`SANS`], once per process.
fn register_font() -> Result<(), Error> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(SANS, FontStyle::Normal, DEJAVU_SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the bundled font assets/fonts/DejaVuSans.ttf cannot be read".into())
    }
}

/// Backend pixels per figure pixel. A figure is laid out in figure pixels (its [`Figure::size`])
/// and drawn at a scale: plotters places everything on whole backend pixels, so the SVG is
/// drawn at [`SVG_SCALE`] (quarter-pixel coordinates, no stair-steps when zoomed) and shown at
/// the figure's size through its `viewBox`, and the PNG at [`PNG_SCALE`] and averaged down
/// (supersampling: anti-aliased lines and evenly spaced glyphs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scale(pub u32);

impl Scale {
    /// `v` figure pixels in backend pixels.
    pub fn px(self, v: i32) -> i32 {
        v * self.0 as i32
    }

    /// `v` figure pixels in backend pixels.
    pub fn u(self, v: u32) -> u32 {
        v * self.0
    }

    /// `style` with its width in backend pixels.
    pub fn style(self, style: ShapeStyle) -> ShapeStyle {
        ShapeStyle {
            stroke_width: style.stroke_width * self.0,
            ..style
        }
    }
}

/// The SVG's scale.
pub const SVG_SCALE: Scale = Scale(4);
/// The PNG's supersampling.
pub const PNG_SCALE: Scale = Scale(3);

/// A figure: its size and how to draw it on any backend.
pub trait Figure {
    /// Width and height (figure pixels: the PNG's pixels, the SVG's displayed size).
    fn size(&self) -> (u32, u32);
    /// Draws the figure on `root`, a drawing area of `size()` times `s` backend pixels.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), Error>
    where
        DB::ErrorType: 'static;
}

/// The height of the caption strip above every figure (figure pixels).
const CAPTION: u32 = 24;

/// Draws `caption` (the spec and the controller) in a strip across the top of `root`, then
/// `figure` below it.
fn draw_captioned<DB: DrawingBackend>(
    figure: &impl Figure,
    caption: &str,
    root: &DrawingArea<DB, Shift>,
    s: Scale,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (top, rest) = root.split_vertically(s.u(CAPTION));
    top.draw(&Text::new(
        caption.to_string(),
        (s.px(12), s.px(CAPTION as i32 / 2 + 2)),
        left_centred(s.u(TICK)),
    ))?;
    figure.draw(&rest, s)
}

/// Writes `figure` as `dir/stem.svg` and `dir/stem.png`, with `caption` (the spec's name
/// and the controller) in a strip above it. A file that cannot be written is an
/// [`std::io::Error`] that names it.
pub fn write(figure: &impl Figure, dir: &Path, stem: &str, caption: &str) -> Result<(), Error> {
    register_font()?;
    let unwritable = |path: &Path, e: &dyn std::fmt::Display| -> Error {
        Box::new(std::io::Error::other(format!("{}: {e}", path.display())))
    };
    let (w, h) = figure.size();
    let h = h + CAPTION;
    let svg = dir.join(format!("{stem}.svg"));
    let mut text = String::new();
    {
        let s = SVG_SCALE;
        let root = SVGBackend::with_string(&mut text, (s.u(w), s.u(h))).into_drawing_area();
        draw_captioned(figure, caption, &root, s)?;
        root.present()?;
    }
    // Shown at the figure's size; the viewBox keeps the drawing's coordinates.
    let text = text.replacen(
        &format!("width=\"{}\" height=\"{}\"", SVG_SCALE.u(w), SVG_SCALE.u(h)),
        &format!("width=\"{w}\" height=\"{h}\""),
        1,
    );
    std::fs::write(&svg, text).map_err(|e| unwritable(&svg, &e))?;

    let png = dir.join(format!("{stem}.png"));
    let s = PNG_SCALE;
    let (bw, bh) = (s.u(w), s.u(h));
    let mut big = vec![0u8; 3 * bw as usize * bh as usize];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
        draw_captioned(figure, caption, &root, s)?;
        root.present()?;
    }
    let small = downsample(&big, (w, h), s.0);
    let mut backend = BitMapBackend::new(&png, (w, h));
    backend
        .blit_bitmap((0, 0), (w, h), &small)
        .map_err(|e| unwritable(&png, &e))?;
    backend.present().map_err(|e| unwritable(&png, &e))?;
    Ok(())
}

/// An RGB image of `size` from one `k` times larger in each direction: each pixel the mean of
/// its `k x k` block (a box filter).
fn downsample(big: &[u8], (w, h): (u32, u32), k: u32) -> Vec<u8> {
    let (w, h, k) = (w as usize, h as usize, k as usize);
    let stride = 3 * w * k;
    let mut out = vec![0u8; 3 * w * h];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..k {
                    for dx in 0..k {
                        sum += u32::from(big[(y * k + dy) * stride + 3 * (x * k + dx) + c]);
                    }
                }
                out[3 * (y * w + x) + c] = ((sum + (k * k / 2) as u32) / (k * k) as u32) as u8;
            }
        }
    }
    out
}

/// The colours of the outputs and curves: matplotlib's "tab10", which stays distinct in
/// print and for the common colour-vision deficiencies better than a rainbow.
pub const TAB10: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The `k`-th colour of [`TAB10`], cycling.
pub fn colour(k: usize) -> RGBColor {
    TAB10[k % TAB10.len()]
}

/// Text sizes (pixels).
const TITLE: u32 = 22;
const LABEL: u32 = 15;
const TICK: u32 = 13;

/// How many tick labels an axis asks for.
const Y_TICKS: usize = 7;
const X_TICKS: usize = 11;

/// A tick label for `v` on an axis whose ticks are `step` apart: as many decimals as the
/// step needs and no more, and never `-0` (a tick at zero computed as `-1e-17`).
pub fn tick_label(v: f64, step: f64) -> String {
    let mut decimals = 0usize;
    while decimals < 12 {
        let scaled = step.abs() * 10f64.powi(decimals as i32);
        if (scaled - scaled.round()).abs() <= 1e-6 * scaled.max(1.0) {
            break;
        }
        decimals += 1;
    }
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// The step between the ticks `axis` draws for `n` labels (1 with fewer than two ticks).
fn tick_step<R: Ranged<ValueType = f64>>(axis: &R, n: usize) -> f64 {
    let points = axis.key_points(n);
    match points.as_slice() {
        [a, b, ..] => b - a,
        _ => 1.0,
    }
}

/// A frequency tick: `0.001`, `0.01`, ..., `100` (three significant digits at most).
pub fn hz_label(f: f64) -> String {
    if !(f.is_finite() && f > 0.0) {
        return String::new();
    }
    let digits = (2 - f.log10().floor() as i32).max(0) as usize;
    let s = format!("{f:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A display unit: the factor from SI and its symbol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Display value = SI value * `factor`.
    pub factor: f64,
    /// `mm`, `µg`, ...
    pub symbol: &'static str,
}

/// Standard gravity (m/s^2), for accelerations in g: the CGPM's g_n = 9.80665 m/s^2.
pub const G: f64 = 9.80665;

/// Length units, largest first.
pub const LENGTH_UNITS: [Unit; 4] = [
    Unit {
        factor: 1e3,
        symbol: "mm",
    },
    Unit {
        factor: 1e6,
        symbol: "µm",
    },
    Unit {
        factor: 1e9,
        symbol: "nm",
    },
    Unit {
        factor: 1e12,
        symbol: "pm",
    },
];

/// Acceleration units (in g), largest first.
pub const ACCEL_UNITS: [Unit; 4] = [
    Unit {
        factor: 1e3 / G,
        symbol: "mg",
    },
    Unit {
        factor: 1e6 / G,
        symbol: "µg",
    },
    Unit {
        factor: 1e9 / G,
        symbol: "ng",
    },
    Unit {
        factor: 1e12 / G,
        symbol: "pg",
    },
];

/// The first of `units` in which `peak` (SI) reads at least 1, or the last.
pub fn unit_for(peak: f64, units: &[Unit]) -> Unit {
    units
        .iter()
        .copied()
        .find(|u| peak * u.factor >= 1.0)
        .unwrap_or(units[units.len() - 1])
}

/// The y range of a panel: the range of its values, or, when a few samples reach far beyond
/// the rest (case 3's accelerometers at t = 0), the range of the rest, with the samples
/// beyond drawn at its edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YRange {
    /// The axis' bottom and top.
    pub lo: f64,
    /// The axis' top.
    pub hi: f64,
    /// `Some((min, max))`, the range of all the values, when the axis is clipped.
    pub clipped: Option<(f64, f64)>,
}

/// How far a sample must reach beyond the 99.5th percentile of |values| to be clipped.
const OUTLIER: f64 = 2.5;

impl YRange {
    /// The axis for `values`: the range of the finite ones with 5% padding; clipped to the
    /// range of the samples within [`OUTLIER`] times the 99.5th percentile of |value| when
    /// any lies beyond it.
    pub fn of(values: &[f64]) -> YRange {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let (lo, hi) = span(finite.iter().copied());
        if finite.is_empty() {
            return YRange {
                lo: -1.0,
                hi: 1.0,
                clipped: None,
            };
        }
        let mut abs: Vec<f64> = finite.iter().map(|v| v.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let p995 = abs[((abs.len() - 1) as f64 * 0.995) as usize];
        let limit = OUTLIER * p995;
        let clipped = p995 > 0.0 && abs[abs.len() - 1] > limit;
        let (a, b) = if clipped {
            span(finite.iter().copied().filter(|v| v.abs() <= limit))
        } else {
            (lo, hi)
        };
        let (a, b) = padded(a, b);
        YRange {
            lo: a,
            hi: b,
            clipped: clipped.then_some((lo, hi)),
        }
    }

    /// The same axis in a unit `factor` times SI.
    pub fn scaled(&self, factor: f64) -> YRange {
        YRange {
            lo: self.lo * factor,
            hi: self.hi * factor,
            clipped: self.clipped.map(|(a, b)| (a * factor, b * factor)),
        }
    }

    /// `v` drawn on this axis: within it.
    pub fn clamp(&self, v: f64) -> f64 {
        v.clamp(self.lo, self.hi)
    }
}

/// min and max of `values` (`(inf, -inf)` for none).
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    })
}

/// `[lo, hi]` with 5% padding, a width for an empty or a flat range, within +-1e300.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = if lo > hi {
        (-1.0, 1.0)
    } else if hi == lo {
        let half = if lo == 0.0 { 1.0 } else { 0.5 * lo.abs() };
        (lo - half, hi + half)
    } else {
        (lo, hi)
    };
    let pad = 0.05 * (hi - lo);
    ((lo - pad).max(-1e300), (hi + pad).min(1e300))
}

/// One legend entry: a line sample of `style` and its text (no sample: a note).
pub struct Entry {
    /// The text.
    pub text: String,
    /// The sample line, if any.
    pub style: Option<ShapeStyle>,
}

impl Entry {
    /// An entry with a line sample.
    pub fn line(text: impl Into<String>, style: ShapeStyle) -> Entry {
        Entry {
            text: text.into(),
            style: Some(style),
        }
    }

    /// A line of text.
    pub fn note(text: impl Into<String>) -> Entry {
        Entry {
            text: text.into(),
            style: None,
        }
    }
}

/// The text style anchored at its left end, centred vertically.
pub fn left_centred(size: u32) -> TextStyle<'static> {
    TextStyle::from((SANS, size).into_font()).pos(Pos::new(HPos::Left, VPos::Center))
}

/// Draws `entries` top-down in `area` (the strip beside a chart).
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    top: i32,
    s: Scale,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let font = left_centred(s.u(LABEL));
    let mut y = s.px(top);
    for e in entries {
        let x = match e.style {
            Some(style) => {
                area.draw(&PathElement::new(
                    vec![(s.px(6), y), (s.px(34), y)],
                    s.style(style),
                ))?;
                s.px(42)
            }
            None => s.px(6),
        };
        area.draw(&Text::new(e.text.clone(), (x, y), font.clone()))?;
        y += s.px(21);
    }
    Ok(())
}

/// A line of a time-series panel: samples `ys` (display units) at times `xs`.
pub struct Trace<'a> {
    /// t (s).
    pub xs: &'a [f64],
    /// The values (display units).
    pub ys: Vec<f64>,
    /// Colour and width.
    pub style: ShapeStyle,
}

/// The look every panel's mesh shares: the tick and axis-description fonts, a faint grid at
/// the labelled ticks only, black axes, and the axis descriptions.
fn styled<'m, 'a, 'b, X: Ranged, Y: Ranged, DB: DrawingBackend>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
    y_desc: &str,
    x_desc: Option<&str>,
    s: Scale,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB> {
    mesh.label_style((SANS, s.u(TICK)))
        .axis_desc_style((SANS, s.u(LABEL)))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.12).stroke_width(s.0))
        .axis_style(BLACK.stroke_width(s.0))
        .set_all_tick_mark_size(s.u(5))
        .y_desc(y_desc);
    if let Some(d) = x_desc {
        mesh.x_desc(d);
    }
    mesh
}

/// Draws a time-series panel in `area`: the traces over `[0, t_end]` s on the y axis
/// `range`, each decimated for drawing ([`for_drawing`]) and clamped to the axis.
pub fn time_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    traces: &[Trace<'_>],
    t_end: f64,
    range: YRange,
    y_desc: &str,
    x_desc: Option<&str>,
    s: Scale,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .margin_top(s.u(8))
        .margin_right(s.u(16))
        .margin_left(s.u(4))
        .x_label_area_size(s.u(if x_desc.is_some() { 48 } else { 26 }))
        .y_label_area_size(s.u(86))
        .build_cartesian_2d(0.0..t_end, range.lo..range.hi)?;
    let xs = tick_step(chart.as_coord_spec().x_spec(), X_TICKS);
    let ys = tick_step(chart.as_coord_spec().y_spec(), Y_TICKS);
    let x_fmt = |v: &f64| tick_label(*v, xs);
    let y_fmt = |v: &f64| tick_label(*v, ys);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt);
    styled(&mut mesh, y_desc, x_desc, s).draw()?;
    // Decimated for the figure's pixels, not the backend's.
    let (w, h) = chart.plotting_area().dim_in_pixel();
    let frame = Frame {
        x: (0.0, t_end),
        y: (range.lo, range.hi),
        pixels: (w.div_ceil(s.0), h.div_ceil(s.0)),
    };
    for t in traces {
        let ys: Vec<f64> = t.ys.iter().map(|v| range.clamp(*v)).collect();
        let n = t.xs.len().min(ys.len());
        let keep = for_drawing(&t.xs[..n], &ys[..n], &frame);
        chart.draw_series(LineSeries::new(
            keep.iter().map(|&i| (t.xs[i], ys[i])),
            s.style(t.style),
        ))?;
    }
    Ok(())
}

#[derive(Clone)]
/// A curve of a frequency plot: `(f, value)` segments (a gap where the response does not
/// exist, at a pole).
pub struct Curve {
    /// The segments of `(f (Hz), value)` points.
    pub segments: Vec<Vec<(f64, f64)>>,
    /// Colour and width.
    pub style: ShapeStyle,
}

impl Curve {
    /// A curve from `(f, value)` points, split at every non-finite value.
    pub fn new(points: impl IntoIterator<Item = (f64, f64)>, style: ShapeStyle) -> Curve {
        let mut segments = vec![Vec::new()];
        for (f, v) in points {
            if v.is_finite() && f.is_finite() && f > 0.0 {
                segments.last_mut().expect("one segment").push((f, v));
            } else if !segments.last().expect("one segment").is_empty() {
                segments.push(Vec::new());
            }
        }
        segments.retain(|s| !s.is_empty());
        Curve { segments, style }
    }
}

/// The y axis of a frequency panel.
#[derive(Clone, Copy, Debug)]
pub enum FreqAxis {
    /// Magnitude in dB: the range of the values (within `floor`), ticks every 10 or 20 dB.
    Db {
        /// The lowest dB shown.
        floor: f64,
    },
    /// Phase in degrees: ticks every 45 or 90 degrees.
    Phase,
}

/// What a frequency panel shows.
pub struct FreqPanel<'a> {
    /// The curves.
    pub curves: &'a [Curve],
    /// The frequency range (Hz), on a log axis.
    pub hz: (f64, f64),
    /// The y axis.
    pub axis: FreqAxis,
    /// The y axis' description.
    pub y_desc: &'a str,
    /// The x axis' description (`None` for a panel with another below it: no description,
    /// less room).
    pub x_desc: Option<&'a str>,
}

/// The figure of one frequency panel: `title` across the top, the panel, and `entries` in a
/// legend strip `legend_width` wide (unscaled pixels) on its right.
pub fn freq_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend_width: u32,
    panel: &FreqPanel<'_>,
    entries: &[Entry],
    s: Scale,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let area = titled(root, title, s)?;
    let (w, _) = area.dim_in_pixel();
    let (chart, side) = area.split_horizontally(w - s.u(legend_width));
    freq_panel(&chart, panel, s)?;
    legend(&side, entries, 24, s)
}

/// A frequency panel's y range and tick step for the values' span `(lo, hi)` (empty:
/// `lo > hi`): whole steps of 10 or 20 dB above the floor, or of 45 or 90 degrees.
fn y_axis(axis: FreqAxis, (lo, hi): (f64, f64)) -> (f64, f64, f64) {
    let (lo, hi, step) = match axis {
        FreqAxis::Db { floor } => {
            let (lo, hi) = if lo > hi {
                (-80.0, 20.0)
            } else {
                (lo.max(floor), hi.max(lo.max(floor)))
            };
            (lo, hi, if hi - lo > 100.0 { 20.0 } else { 10.0 })
        }
        FreqAxis::Phase => {
            let (lo, hi) = if lo > hi { (-180.0, 180.0) } else { (lo, hi) };
            (lo, hi, if hi - lo > 360.0 { 90.0 } else { 45.0 })
        }
    };
    let lo = (lo / step).floor() * step;
    let hi = ((hi / step).ceil() * step).max(lo + step);
    (lo, hi, step)
}

/// Draws a frequency panel: its curves over its frequency range on its y axis.
pub fn freq_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &FreqPanel<'_>,
    s: Scale,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let FreqPanel {
        curves,
        hz,
        axis,
        y_desc,
        x_desc,
    } = *panel;
    let values = curves
        .iter()
        .flat_map(|c| c.segments.iter().flatten())
        .filter(|p| p.0 >= hz.0 && p.0 <= hz.1)
        .map(|p| p.1);
    let (lo, hi, step) = y_axis(axis, span(values));
    let n_y = ((hi - lo) / step).round() as usize + 1;
    let mut chart = ChartBuilder::on(area)
        .margin_top(s.u(8))
        .margin_right(s.u(14))
        .margin_left(s.u(4))
        .x_label_area_size(s.u(if x_desc.is_some() { 44 } else { 24 }))
        .y_label_area_size(s.u(70))
        .build_cartesian_2d((hz.0..hz.1).log_scale(), lo..hi)?;
    let x_fmt = |v: &f64| {
        // Label the decades only; the minor grid lines stay unlabelled.
        let l = v.log10();
        if (l - l.round()).abs() < 1e-9 {
            hz_label(*v)
        } else {
            String::new()
        }
    };
    let y_fmt = |v: &f64| tick_label(*v, step);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(40)
        .y_labels(n_y.clamp(2, 13))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt);
    styled(&mut mesh, y_desc, x_desc, s).draw()?;
    for c in curves {
        for segment in &c.segments {
            chart.draw_series(LineSeries::new(
                segment
                    .iter()
                    .filter(|p| p.0 >= hz.0 && p.0 <= hz.1)
                    .map(|p| (p.0, p.1.clamp(lo, hi))),
                s.style(c.style),
            ))?;
        }
    }
    Ok(())
}

/// A figure title across the top of `root`, and the area below it.
pub fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    s: Scale,
) -> Result<DrawingArea<DB, Shift>, Error>
where
    DB::ErrorType: 'static,
{
    // The glyphs reach above the text's box: a margin keeps the title whole.
    let root = root.margin(s.u(6), 0, 0, 0);
    Ok(root.titled(title, (SANS, s.u(TITLE)))?)
}

/// A sub-heading at the top-left of `area`, and the area below it.
pub fn heading<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    s: Scale,
) -> Result<DrawingArea<DB, Shift>, Error>
where
    DB::ErrorType: 'static,
{
    let (top, rest) = area.split_vertically(s.u(26));
    top.draw(&Text::new(
        text.to_string(),
        (s.px(12), s.px(13)),
        left_centred(s.u(LABEL + 1)),
    ))?;
    Ok(rest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_the_steps_decimals_and_no_negative_zero() {
        assert_eq!(tick_label(-1e-17, 0.5), "0.0");
        assert_eq!(tick_label(-0.0, 1.0), "0");
        assert_eq!(tick_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(tick_label(0.25, 0.25), "0.25");
        assert_eq!(tick_label(-40.0, 20.0), "-40");
        assert_eq!(tick_label(-0.0004, 0.002), "0.000");
        assert_eq!(tick_label(-0.0006, 0.002), "-0.001");
    }

    #[test]
    fn hz_labels_read_plainly() {
        let labels: Vec<String> = [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0]
            .iter()
            .map(|f| hz_label(*f))
            .collect();
        assert_eq!(labels, ["0.001", "0.01", "0.1", "1", "10", "100"]);
    }

    #[test]
    fn a_spike_of_a_few_samples_is_clipped_and_a_sine_is_not() {
        let sine: Vec<f64> = (0..3000).map(|k| (k as f64 * 0.01).sin()).collect();
        let r = YRange::of(&sine);
        assert!(r.clipped.is_none());
        assert!(r.lo < -1.0 && r.hi > 1.0 && r.hi < 1.2);
        // Case 3's accelerometer: 2000 times the rest at t = 0, decaying within 3 samples.
        let mut spike: Vec<f64> = (0..12_000)
            .map(|k| -0.06 * (-(k as f64) / 4000.0).exp())
            .collect();
        spike[0] = 127.0;
        spike[1] = 10.0;
        spike[2] = 0.8;
        let r = YRange::of(&spike);
        let (min, max) = r.clipped.expect("clipped");
        assert!(max == 127.0 && (-0.06..-0.059).contains(&min), "{r:?}");
        assert!(r.hi < 0.1 && r.lo < -0.06, "{r:?}");
        assert_eq!(r.clamp(127.0), r.hi);
        // Nothing finite: a default axis.
        assert_eq!(YRange::of(&[f64::NAN]).clipped, None);
    }

    #[test]
    fn units_read_at_least_one() {
        assert_eq!(unit_for(1.2e-3, &LENGTH_UNITS).symbol, "mm");
        assert_eq!(unit_for(3.6e-4, &LENGTH_UNITS).symbol, "µm");
        assert_eq!(unit_for(1.7e-7, &LENGTH_UNITS).symbol, "nm");
        assert_eq!(unit_for(3e-7, &ACCEL_UNITS).symbol, "ng");
        assert_eq!(unit_for(0.0, &ACCEL_UNITS).symbol, "pg");
    }
}
