//! `glimit report`, `glimit simulate`, `glimit freq`: the TM's section 5 as files.
//!
//! Writes into a directory (`docs/analysis.md`, "The files `glimit report` writes", lists
//! every file with its columns and units):
//!
//! - the three cases: `case{1,2,3}.csv` (the 2N position-sensor and 2N accelerometer outputs
//!   y_s = [dP; A] of eqs. (74) and (69), linear and nonlinear model) and `case{1,2,3}.svg`
//!   and `.png` (both models per sensor group, and their difference below each);
//! - the frequency response: `transmissibility.csv`, `.svg`, `.png` (the largest singular
//!   value of the base-to-platform transmissibility against the g-LIMIT goal, with the Monte
//!   Carlo envelope), `bode.csv`, `.svg`, `.png` (magnitude and phase per axis at the centre
//!   of mass), `direct.svg`, `.png` (f_d to platform acceleration) and `mu.csv`.

mod decimate;
pub mod noise;
mod plot;
pub mod tradeoff;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::cli::format::{significant, time_cell};
use glimit::Matrices;
use glimit::analysis::cases::{Case, Comparison};
use glimit::analysis::freq::{CmResponse, db, goal_line};
use glimit::analysis::report::{FrequencyCurves, Parts, Report};
use glimit::analysis::robust::Assessment;
use nalgebra::Complex;
use plotters::coord::Shift;
use plotters::prelude::*;

use plot::{
    ACCEL_UNITS, Curve, Entry, Figure, FreqAxis, FreqPanel, LENGTH_UNITS, Scale, Trace, Unit,
    YRange, colour,
};

pub(crate) type Error = Box<dyn std::error::Error>;

/// Why the files of a report could not be written.
pub enum WriteError {
    /// This output (a file, or the directory for a file it names in the message) cannot
    /// be written.
    Output(PathBuf, Box<dyn std::error::Error>),
    /// The model cannot be exported (non-finite matrices).
    Export(glimit::export::ExportError),
}

/// The files a run of `parts` writes into its directory: those named in an error (`true`)
/// and those whose error names the directory (`false`, the CSVs and plots).
fn outputs(parts: Parts) -> Vec<(String, bool)> {
    let plots = |stem: &str, csv: bool| {
        let exts: &[&str] = if csv {
            &["csv", "svg", "png"]
        } else {
            &["svg", "png"]
        };
        exts.iter()
            .map(|e| (format!("{stem}.{e}"), false))
            .collect::<Vec<_>>()
    };
    let mut out = Vec::new();
    let freq = |out: &mut Vec<(String, bool)>| {
        for (stem, csv) in [
            ("transmissibility", true),
            ("bode", true),
            ("direct", false),
        ] {
            out.extend(plots(stem, csv));
        }
        out.push(("mu.csv".into(), false));
        out.push(("controller.json".into(), true));
        out.extend(plots("sampled", true));
    };
    match parts {
        Parts::Report => {
            out.push(("model.json".into(), true));
            out.push(("model.m".into(), true));
            for c in Case::ALL {
                out.extend(plots(&format!("case{}", c.number()), true));
            }
            freq(&mut out);
            out.extend(plots("residual", true));
        }
        Parts::Case(c) => out.extend(plots(&format!("case{}", c.number()), true)),
        Parts::Freq => freq(&mut out),
        Parts::Robust => return out,
    }
    out.push(("report.json".into(), true));
    out.push(("summary.txt".into(), true));
    out
}

/// Before the analysis runs: every output of `parts` that exists in `dir` but is not a
/// writable file is the error it would be after (a directory standing in its place, a
/// read-only file), so that a run does not compute for a minute to fail at its first write.
pub fn preflight(parts: Parts, dir: &Path) -> Result<(), WriteError> {
    for (name, named) in outputs(parts) {
        let path = dir.join(&name);
        if !path.exists() {
            continue;
        }
        if let Err(e) = std::fs::OpenOptions::new().append(true).open(&path) {
            let at = if named { path } else { dir.to_path_buf() };
            return Err(WriteError::Output(at, Box::new(e)));
        }
    }
    Ok(())
}

/// Writes every file of `report` into `dir`: `model.json` and `model.m` (`report`), each
/// case's files, the frequency files and `controller.json` (with robustness), the residual
/// and sampled files, then `report.json` and `summary.txt` (`summary`, the printed text).
pub fn write_all(
    report: &Report,
    meta: &glimit::export::Meta,
    summary: &str,
    dir: &Path,
) -> Result<(), WriteError> {
    let named = |path: PathBuf, text: String| {
        std::fs::write(&path, text).map_err(|e| WriteError::Output(path, Box::new(e)))
    };
    // Plot and CSV errors name the directory; anything else is not an output error.
    let in_dir = |e: Error| WriteError::Output(dir.to_path_buf(), e);
    // Every figure says which spec and which controller it shows.
    let caption = format!(
        "{}: {}",
        report.name,
        crate::robust::controller_line(&report.controller)
    );
    if report.modes.is_some() {
        let json =
            glimit::export::json_with_meta(&report.matrices, meta).map_err(WriteError::Export)?;
        named(dir.join("model.json"), json + "\n")?;
        // The script with the report's controller (designed by glimit or from `[control]`)
        // and its closed loop, as `glimit model SPEC --matlab` writes a `[control]` spec's.
        let controller = report
            .robustness
            .as_ref()
            .and_then(|r| Some((r.assessment.gains.as_ref()?, &r.assessment.controller)));
        let systems = glimit::export::Systems::new(&report.matrices, controller);
        let m =
            glimit::export::matlab_systems(&report.matrices, &systems, &report.name, Some(meta))
                .map_err(WriteError::Export)?;
        named(dir.join("model.m"), m)?;
    }
    for c in &report.cases {
        write_case(&c.comparison, report.matrices.module_count(), dir, &caption).map_err(in_dir)?;
    }
    if let Some(r) = &report.robustness {
        freq(&report.matrices, &r.assessment, dir, &caption).map_err(in_dir)?;
        let json = glimit::export::controller_json(
            &r.assessment,
            &report.name,
            &report.controller.constraints,
        );
        named(dir.join("controller.json"), json + "\n")?;
    }
    if let Some(r) = &report.residual {
        noise::write_residual(r, dir, &caption).map_err(in_dir)?;
    }
    if let Some(s) = &report.sampled {
        noise::write_sampled(s, dir, &caption).map_err(in_dir)?;
    }
    // A JSON value's pretty form (`{:#}`) cannot fail.
    named(dir.join("report.json"), format!("{:#}\n", report.to_json()))?;
    named(dir.join("summary.txt"), summary.to_string())
}

/// Writes one case's CSV, SVG and PNG into `dir`.
pub fn write_case(
    cmp: &Comparison,
    module_count: usize,
    dir: &Path,
    caption: &str,
) -> Result<(), Error> {
    // The sensor outputs y_s = [dP; A] (4N): names and SI units, from the contract.
    let signals = glimit::contract::sensor_outputs(module_count);
    let stem = format!("case{}", cmp.case.number());
    std::fs::write(dir.join(format!("{stem}.csv")), case_csv(cmp, &signals))?;
    plot::write(
        &CaseFigure {
            cmp,
            signals: &signals,
        },
        dir,
        &stem,
        caption,
    )?;
    Ok(())
}

/// The case's CSV: `t (s)`, then every sensor output of the linear model and of the
/// nonlinear (truth) model with its unit, one row per time step.
///
/// The outputs carry seven significant digits (`{:.6e}`): single precision, below any
/// sensor's resolution (a 24-bit converter resolves 6e-8 of its full scale), and enough
/// that the nonlinear-minus-linear difference, 1e-4 to 1e-2 of a trace on the reference
/// spec, keeps three digits or more. Every time step stays: case 3's accelerometer transient
/// lasts two steps.
fn case_csv(cmp: &Comparison, signals: &[(String, &str)]) -> String {
    let mut csv = String::from("t (s)");
    for prefix in ["linear", "truth"] {
        for (name, unit) in signals {
            let _ = write!(csv, ",{prefix}_{name} ({unit})");
        }
    }
    csv.push('\n');
    let rows = cmp
        .linear
        .time
        .len()
        .min(cmp.truth.time.len())
        .min(cmp.linear.sensors.nrows())
        .min(cmp.truth.sensors.nrows());
    for (k, t) in cmp.linear.time.iter().take(rows).enumerate() {
        csv.push_str(&time_cell(*t));
        for trace in [&cmp.linear, &cmp.truth] {
            for v in trace.sensors.row(k).iter() {
                let _ = write!(csv, ",{v:.6e}");
            }
        }
        csv.push('\n');
    }
    csv
}

/// A case's figure: per sensor group (position sensors, accelerometers) a panel with both
/// models and, below it, their difference.
struct CaseFigure<'a> {
    cmp: &'a Comparison,
    signals: &'a [(String, &'static str)],
}

impl CaseFigure<'_> {
    fn title(&self) -> &'static str {
        match self.cmp.case {
            Case::DirectForce => "case 1: direct force pulse f_d, controllers off",
            Case::BaseSine => "case 2: sinusoidal base acceleration, acceleration loop on",
            Case::InitialDisplacement => {
                "case 3: initial displacement, acceleration and position loops on"
            }
        }
    }

    /// The run's length (s); a run that diverged at once has none: a second.
    fn t_end(&self) -> f64 {
        self.cmp
            .linear
            .time
            .last()
            .copied()
            .filter(|t| t.is_finite() && *t > 0.0)
            .unwrap_or(1.0)
    }

    /// Output `j` of `trace`, SI, over the rows both runs have.
    fn column(&self, trace: &glimit::analysis::simulate::Trace, j: usize) -> Vec<f64> {
        let rows = self.rows();
        trace.sensors.column(j).iter().take(rows).copied().collect()
    }

    fn rows(&self) -> usize {
        let (l, t) = (&self.cmp.linear, &self.cmp.truth);
        l.time.len().min(l.sensors.nrows()).min(t.sensors.nrows())
    }
}

/// The width of the legend strip right of each chart (pixels).
const LEGEND_WIDTH: u32 = 230;

impl Figure for CaseFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1280, 1440)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, s: Scale) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let area = plot::titled(root, self.title(), s)?;
        let (_, h) = area.dim_in_pixel();
        let h = h as i32;
        let panels = area.split_by_breakpoints(
            [] as [i32; 0],
            [
                (0.31 * h as f64) as i32,
                (0.50 * h as f64) as i32,
                (0.81 * h as f64) as i32,
            ],
        );
        let ns = self.signals.len();
        let groups = [
            (0..ns / 2, &LENGTH_UNITS, "position sensors dP"),
            (ns / 2..ns, &ACCEL_UNITS, "accelerometers a"),
        ];
        for (g, (outputs, units, what)) in groups.into_iter().enumerate() {
            let group = Group {
                linear: outputs
                    .clone()
                    .map(|j| self.column(&self.cmp.linear, j))
                    .collect(),
                truth: outputs
                    .clone()
                    .map(|j| self.column(&self.cmp.truth, j))
                    .collect(),
                names: outputs.map(|j| self.signals[j].0.as_str()).collect(),
                units,
                what,
            };
            self.models_panel(&panels[2 * g], &group, s)?;
            self.difference_panel(&panels[2 * g + 1], &group, s)?;
        }
        Ok(())
    }
}

/// One sensor group of a case figure: both models' outputs (SI), their names and units.
struct Group<'a> {
    linear: Vec<Vec<f64>>,
    truth: Vec<Vec<f64>>,
    names: Vec<&'a str>,
    units: &'static [Unit],
    what: &'static str,
}

impl CaseFigure<'_> {
    /// Both models' outputs of `group` on `area`, the legend beside them.
    fn models_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        group: &Group<'_>,
        s: Scale,
    ) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let (linear, truth, names, units) =
            (&group.linear, &group.truth, &group.names, group.units);
        let what = group.what;
        let (w, _) = area.dim_in_pixel();
        let time = &self.cmp.linear.time[..self.rows()];
        let t_end = self.t_end();
        // Both models.
        let all: Vec<f64> = linear
            .iter()
            .chain(truth.iter())
            .flatten()
            .copied()
            .collect();
        let range = YRange::of(&all);
        let unit = axis_unit(&range, units);
        let range = range.scaled(unit.factor);
        let (chart, side) = area.split_horizontally(w - s.u(LEGEND_WIDTH));
        // The linear model in colour, the nonlinear model thin and black on top.
        let styles = (0..linear.len())
            .map(|k| colour(k).stroke_width(3))
            .chain(truth.iter().map(|_| BLACK.stroke_width(1)));
        let traces: Vec<Trace<'_>> = linear
            .iter()
            .chain(truth.iter())
            .zip(styles)
            .map(|(v, style)| Trace {
                xs: time,
                ys: v.iter().map(|x| x * unit.factor).collect(),
                style,
            })
            .collect();
        let clipped = range.clipped.map_or("", |_| ", axis clipped");
        plot::time_panel(
            &chart,
            &traces,
            t_end,
            range,
            &format!("{what} ({}){clipped}", unit.symbol),
            None,
            s,
        )?;
        plot::legend(
            &side,
            &models_legend(names, range.clipped, &unit, units),
            18,
            s,
        )?;
        Ok(())
    }

    /// The nonlinear-minus-linear difference of `group` on `area`, each output's largest
    /// difference in the legend.
    fn difference_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        group: &Group<'_>,
        s: Scale,
    ) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let (linear, truth, names, units) =
            (&group.linear, &group.truth, &group.names, group.units);
        let (w, _) = area.dim_in_pixel();
        let time = &self.cmp.linear.time[..self.rows()];
        let t_end = self.t_end();
        // Their difference.
        let diff: Vec<Vec<f64>> = truth
            .iter()
            .zip(linear.iter())
            .map(|(t, l)| t.iter().zip(l).map(|(t, l)| t - l).collect())
            .collect();
        let all: Vec<f64> = diff.iter().flatten().copied().collect();
        let range = YRange::of(&all);
        let unit = axis_unit(&range, units);
        let range = range.scaled(unit.factor);
        let (chart, side) = area.split_horizontally(w - s.u(LEGEND_WIDTH));
        let traces: Vec<Trace<'_>> = diff
            .iter()
            .enumerate()
            .map(|(k, v)| Trace {
                xs: time,
                ys: v.iter().map(|x| x * unit.factor).collect(),
                style: colour(k).stroke_width(1),
            })
            .collect();
        let clipped = range.clipped.map_or("", |_| ", clipped");
        plot::time_panel(
            &chart,
            &traces,
            t_end,
            range,
            &format!("nonlinear − linear ({}){clipped}", unit.symbol),
            Some("time (s)"),
            s,
        )?;
        let legend = difference_legend(names, &diff, range.clipped, &unit, units);
        plot::legend(&side, &legend, 14, s)?;
        Ok(())
    }
}

/// The legend of a case's models panel: the linear model's colour per output, the nonlinear
/// model's line, and the span of the samples when the axis is clipped.
fn models_legend(
    names: &[&str],
    clipped: Option<(f64, f64)>,
    unit: &Unit,
    units: &[Unit],
) -> Vec<Entry> {
    let mut entries = vec![Entry::note("linear model (colour):")];
    for (k, name) in names.iter().enumerate() {
        entries.push(Entry::line(*name, colour(k).stroke_width(3)));
    }
    entries.push(Entry::note("nonlinear model:"));
    entries.push(Entry::line("each output", BLACK.stroke_width(1)));
    if let Some((lo, hi)) = clipped {
        entries.push(Entry::note("axis clipped; the samples"));
        entries.push(Entry::note(format!(
            "span {}",
            span_text(lo, hi, unit, units)
        )));
    }
    entries
}

/// The legend of a case's difference panel: each output's largest |difference|, in the
/// axis's unit so that the legend and the axis read alike, and the span when clipped.
fn difference_legend(
    names: &[&str],
    diff: &[Vec<f64>],
    clipped: Option<(f64, f64)>,
    unit: &Unit,
    units: &[Unit],
) -> Vec<Entry> {
    let mut entries = vec![
        Entry::note("nonlinear − linear,"),
        Entry::note("largest |difference|:"),
    ];
    for (k, (name, d)) in names.iter().zip(diff).enumerate() {
        let peak = d
            .iter()
            .filter(|v| v.is_finite())
            .fold(0.0f64, |a, v| a.max(v.abs()));
        entries.push(Entry::line(
            format!(
                "{name}: {} {}",
                significant(peak * unit.factor, 3),
                unit.symbol
            ),
            colour(k).stroke_width(2),
        ));
    }
    if let Some((lo, hi)) = clipped {
        entries.push(Entry::note(format!(
            "span {}",
            span_text(lo, hi, unit, units)
        )));
    }
    entries
}

/// `lo to hi unit` for a span given in `unit`, in the unit of `units` that suits it.
fn span_text(lo: f64, hi: f64, unit: &Unit, units: &[Unit]) -> String {
    let (lo, hi) = (lo / unit.factor, hi / unit.factor);
    let u = plot::unit_for(lo.abs().max(hi.abs()), units);
    format!(
        "{} to {} {}",
        significant(lo * u.factor, 3),
        significant(hi * u.factor, 3),
        u.symbol
    )
}

/// The unit of `units` in which the axis `range` (SI) reads at least 1.
fn axis_unit(range: &YRange, units: &[Unit]) -> Unit {
    plot::unit_for(range.lo.abs().max(range.hi.abs()) / 1.05, units)
}

/// The dB of a magnitude, floored at -200 dB (a zero transmissibility is -inf dB).
fn db_floored(x: f64) -> f64 {
    if x > 0.0 {
        db(x).max(FLOOR_DB)
    } else {
        FLOOR_DB
    }
}

/// The lowest dB written or drawn.
const FLOOR_DB: f64 = -200.0;

/// The phase (deg) of a sampled response, wrapped to one turn, (-180, 180]; blank (NaN)
/// where there is no response and where the magnitude is below the [`FLOOR_DB`] floor the
/// magnitude is drawn at (a phase there is rounding, not a response).
fn phase_deg(values: &[Option<Complex<f64>>]) -> Vec<f64> {
    let floor = 10f64.powf(FLOOR_DB / 20.0);
    values
        .iter()
        .map(|v| {
            v.filter(|z| z.norm() > floor && z.re.is_finite() && z.im.is_finite())
                .map_or(f64::NAN, |z| {
                    let p = z.arg().to_degrees();
                    // atan2 gives [-180, 180]; -180 is the same angle as 180.
                    if p <= -180.0 { p + 360.0 } else { p }
                })
        })
        .collect()
}

/// The points of a wrapped phase curve, with a break (NaN) wherever it wraps from one side
/// of +-180 deg to the other, so that no vertical line joins them.
fn broken_at_wraps(grid: &[f64], phase: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(phase.len());
    for (k, (&f, &p)) in grid.iter().zip(phase).enumerate() {
        if k > 0 && (p - phase[k - 1]).abs() > 180.0 {
            out.push((f, f64::NAN));
        }
        out.push((f, p));
    }
    out
}

/// The magnitude, dB and phase (deg) cells of a complex response (`{:e}`, `{:.4}`, `{:.3}`),
/// all empty where there is none and the phase empty where it is undefined (zero).
fn complex_cells(csv: &mut String, z: Option<Complex<f64>>, phase: f64) {
    match z {
        Some(z) => {
            let _ = write!(csv, ",{:e},{:.4},", z.norm(), db_floored(z.norm()));
            if phase.is_finite() {
                let _ = write!(csv, "{phase:.3}");
            }
        }
        None => csv.push_str(",,,"),
    }
}

/// The translational and rotational axes' names.
const AXES: [&str; 3] = ["x", "y", "z"];

/// The transmissibility of the robustness assessment (open loop, nominal closed loop at every
/// site, the Monte Carlo envelope, the goal), the Bode plots per axis at the centre of mass,
/// mu, and the direct force response, as CSV, SVG and PNG.
pub fn freq(matrices: &Matrices, r: &Assessment, dir: &Path, caption: &str) -> Result<(), Error> {
    let curves = FrequencyCurves::new(matrices, r);
    let (nominal, open_cm) = (&curves.nominal_cm, &curves.open_cm);
    let (worst, envelope) = (r.nominal_worst(), r.envelope());
    std::fs::write(
        dir.join("transmissibility.csv"),
        transmissibility_csv(r, &worst, &envelope, &curves),
    )?;
    std::fs::write(dir.join("bode.csv"), bode_csv(&r.grid, nominal, open_cm))?;
    write_mu(r, dir)?;
    plot::write(
        &SingularValues {
            r,
            worst: &worst,
            envelope: &envelope,
        },
        dir,
        "transmissibility",
        caption,
    )?;
    plot::write(
        &BodeFigure {
            grid: &r.grid,
            nominal,
            open: open_cm,
        },
        dir,
        "bode",
        caption,
    )?;
    plot::write(
        &Direct {
            open: &curves.direct_open,
            closed: &curves.direct_closed,
        },
        dir,
        "direct",
        caption,
    )?;
    Ok(())
}

/// `mu.csv`: mu's bounds on its grid; for an unstable nominal loop, which has no mu, no stale
/// file from an earlier run either.
fn write_mu(r: &Assessment, dir: &Path) -> Result<(), Error> {
    let Some(mu) = &r.mu else {
        std::fs::remove_file(dir.join("mu.csv")).ok();
        return Ok(());
    };
    let mut csv = String::from("f (Hz),mu_upper (1),mu_lower (1)\n");
    for ((f, u), l) in mu.grid.iter().zip(&mu.upper).zip(&mu.lower) {
        let _ = writeln!(csv, "{f},{u:e},{l:e}");
    }
    std::fs::write(dir.join("mu.csv"), csv)?;
    Ok(())
}

/// `transmissibility.csv`: every singular-value curve as a ratio and in dB (`worst` and
/// `envelope` those of `r`), and the nominal closed loop's diagonal at the centre of mass as a
/// ratio, in dB and in degrees.
fn transmissibility_csv(
    r: &Assessment,
    worst: &[f64],
    envelope: &[f64],
    curves: &FrequencyCurves,
) -> String {
    let nominal = &curves.nominal_cm;
    let mut csv = String::from("f (Hz)");
    let mut columns: Vec<String> = vec!["open_loop_worst".into()];
    columns.extend(
        r.sites
            .iter()
            .map(|s| format!("nominal_{}", s.name.replace(' ', "_"))),
    );
    columns.extend(["nominal_worst".into(), "envelope".into(), "goal".into()]);
    for c in &columns {
        let _ = write!(csv, ",{c} (1),{c} (dB)");
    }
    for axis in AXES {
        let c = format!("nominal_cm_T{axis}{axis}");
        let _ = write!(csv, ",{c} (1),{c} (dB),{c} (deg)");
    }
    csv.push('\n');
    let phases: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            phase_deg(
                &nominal
                    .iter()
                    .map(|p| p.map(|p| p.translation[i]))
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    for (i, f) in r.grid.iter().enumerate() {
        let mut values = vec![r.open[i]];
        values.extend(r.nominal[i].iter().copied());
        values.push(worst[i]);
        values.push(envelope.get(i).copied().unwrap_or(f64::NAN));
        values.push(curves.goal[i]);
        let _ = write!(csv, "{f}");
        for v in values {
            // A value that does not exist (no stable draw for the envelope) is an empty cell.
            if v.is_nan() {
                csv.push_str(",,");
            } else {
                let _ = write!(csv, ",{v:e},{:.4}", db_floored(v));
            }
        }
        for (axis, phase) in phases.iter().enumerate() {
            let z = nominal
                .get(i)
                .copied()
                .flatten()
                .map(|p| p.translation[axis]);
            complex_cells(&mut csv, z, phase[i]);
        }
        csv.push('\n');
    }
    csv
}

/// `bode.csv`: per frequency, the nominal closed loop's and the open loop's response at the
/// centre of mass, every entry as magnitude, dB and unwrapped phase.
fn bode_csv(grid: &[f64], nominal: &[Option<CmResponse>], open: &[Option<CmResponse>]) -> String {
    let mut csv = String::from("f (Hz)");
    let mut series: Vec<Vec<Option<Complex<f64>>>> = Vec::new();
    for (name, set) in [("closed", nominal), ("open", open)] {
        for (i, axis) in AXES.iter().enumerate() {
            let c = format!("{name}_T{axis}{axis}");
            let _ = write!(csv, ",{c} (1),{c} (dB),{c} (deg)");
            series.push(set.iter().map(|p| p.map(|p| p.translation[i])).collect());
        }
        for (i, axis) in AXES.iter().enumerate() {
            for (j, base) in AXES.iter().enumerate() {
                let c = format!("{name}_alpha_{axis}_per_a0_{base}");
                let _ = write!(
                    csv,
                    ",{c} ((rad/s^2)/(m/s^2)),{c} (dB re 1 (rad/s^2)/(m/s^2)),{c} (deg)"
                );
                series.push(set.iter().map(|p| p.map(|p| p.rotation[i][j])).collect());
            }
        }
    }
    csv.push('\n');
    let phases: Vec<Vec<f64>> = series.iter().map(|s| phase_deg(s)).collect();
    for (k, f) in grid.iter().enumerate() {
        let _ = write!(csv, "{f}");
        for (s, p) in series.iter().zip(&phases) {
            complex_cells(&mut csv, s[k], p[k]);
        }
        csv.push('\n');
    }
    csv
}

/// The frequency range of every frequency plot (Hz).
const HZ: (f64, f64) = (1e-3, 1e2);

/// The g-LIMIT goal (dB) over [`HZ`], 25 points a decade.
fn goal_curve(style: ShapeStyle) -> Curve {
    Curve::new(goal_line(HZ.0, HZ.1, 25), style)
}

/// `transmissibility.svg`: the largest singular value, worst site, with the envelope and
/// the goal.
struct SingularValues<'a> {
    r: &'a Assessment,
    worst: &'a [f64],
    envelope: &'a [f64],
}

impl Figure for SingularValues<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, s: Scale) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let db_of = |v: &[f64]| -> Vec<(f64, f64)> {
            self.r
                .grid
                .iter()
                .zip(v)
                .map(|(f, x)| (*f, if x.is_nan() { f64::NAN } else { db_floored(*x) }))
                .collect()
        };
        let curves = [
            (
                "open loop",
                Curve::new(db_of(&self.r.open), colour(3).stroke_width(2)),
            ),
            (
                "closed loop, nominal",
                Curve::new(db_of(self.worst), colour(0).stroke_width(3)),
            ),
            (
                "closed loop, envelope",
                Curve::new(db_of(self.envelope), colour(2).stroke_width(2)),
            ),
            ("g-LIMIT goal", goal_curve(BLACK.stroke_width(2))),
        ];
        let drawn: Vec<Curve> = curves.iter().map(|(_, c)| c.clone()).collect();
        let mut entries: Vec<Entry> = curves
            .iter()
            .map(|(label, c)| Entry::line(*label, c.style))
            .collect();
        entries.push(Entry::note(""));
        // The wording of the summary, the CSV's header and docs/analysis.md.
        entries.push(Entry::note("envelope: over the stable"));
        entries.push(Entry::note(format!(
            "draws ({}) and vertices ({})",
            self.r.monte_carlo.stable,
            self.r.vertices.as_ref().map_or(0, |v| v.stable)
        )));
        entries.push(Entry::note("goal: Calhoun & Hampton 2002"));
        let panel = FreqPanel {
            curves: &drawn,
            hz: HZ,
            axis: FreqAxis::Db { floor: FLOOR_DB },
            y_desc: "largest singular value of T (dB)",
            x_desc: Some("frequency (Hz)"),
        };
        plot::freq_figure(
            root,
            "transmissibility: base to platform acceleration, worst of the centre of mass and the accelerometers",
            280,
            &panel,
            &entries,
            s,
        )
    }
}

/// `direct.svg`: f_d to the platform origin's acceleration, largest singular value.
struct Direct<'a> {
    open: &'a [(f64, f64)],
    closed: &'a [(f64, f64)],
}

impl Figure for Direct<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, s: Scale) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let to_db = |v: &[(f64, f64)]| {
            v.iter()
                .map(|(f, x)| (*f, db_floored(*x)))
                .collect::<Vec<_>>()
        };
        let open = Curve::new(to_db(self.open), colour(3).stroke_width(2));
        let closed = Curve::new(to_db(self.closed), colour(0).stroke_width(3));
        let entries = [
            Entry::line("open loop", open.style),
            Entry::line("closed loop", closed.style),
        ];
        let panel = FreqPanel {
            curves: &[open, closed],
            hz: HZ,
            axis: FreqAxis::Db { floor: FLOOR_DB },
            y_desc: "dB re 1 (m/s²)/N",
            x_desc: Some("frequency (Hz)"),
        };
        plot::freq_figure(
            root,
            "direct force f_d to platform acceleration (largest singular value)",
            280,
            &panel,
            &entries,
            s,
        )
    }
}

/// `bode.svg`: magnitude and phase per axis at the centre of mass. Translations: the
/// diagonal T_xx, T_yy, T_zz of the base-to-platform transmissibility, closed and open loop,
/// with the goal. Rotations: the base does not rotate in the TM's model (w = [R0''; f_d],
/// eq. 76), so a rotational axis has no diagonal: its rows are the angular acceleration per
/// base acceleration along x, y and z (the coupling through the centre-of-mass offset and
/// the umbilicals), closed loop.
struct BodeFigure<'a> {
    grid: &'a [f64],
    nominal: &'a [Option<CmResponse>],
    open: &'a [Option<CmResponse>],
}

impl BodeFigure<'_> {
    /// Magnitude (dB) and phase (deg, one turn) curves of one entry.
    fn curves(
        &self,
        set: &[Option<CmResponse>],
        pick: impl Fn(&CmResponse) -> Complex<f64>,
        style: ShapeStyle,
    ) -> (Curve, Curve) {
        let z: Vec<Option<Complex<f64>>> = set.iter().map(|p| p.as_ref().map(&pick)).collect();
        let phase = phase_deg(&z);
        let mag = self
            .grid
            .iter()
            .zip(&z)
            .map(|(f, z)| (*f, z.map_or(f64::NAN, |z| db_floored(z.norm()))));
        (
            Curve::new(mag, style),
            Curve::new(broken_at_wraps(self.grid, &phase), style),
        )
    }
}

impl Figure for BodeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1500, 1380)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, s: Scale) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let area = plot::titled(
            root,
            "base acceleration R0'' to platform acceleration at the centre of mass: Bode plots per axis",
            s,
        )?;
        let (_, h) = area.dim_in_pixel();
        let (top, bottom) = area.split_vertically(h / 2);

        self.translations(&top, s)?;
        self.rotations(&bottom, s)
    }
}

impl BodeFigure<'_> {
    /// The top half: per translational axis, |T_ii| (closed, open, the goal) and its phase.
    fn translations<DB: DrawingBackend>(
        &self,
        top: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let closed_style = colour(0).stroke_width(3);
        let open_style = colour(3).stroke_width(2);
        let goal = goal_curve(BLACK.stroke_width(1));
        // Translations.
        let top = plot::heading(
            top,
            "translation: T_xx, T_yy, T_zz, the diagonal of the 3x3 transmissibility (m/s²)/(m/s²)",
            s,
        )?;
        let (legend, top) = top.split_vertically(s.u(26));
        draw_strip_legend(
            &legend,
            &[
                Entry::line("closed loop, nominal", closed_style),
                Entry::line("open loop", open_style),
                Entry::line(
                    "g-LIMIT goal (on the largest singular value)",
                    BLACK.stroke_width(1),
                ),
            ],
            s,
        )?;
        let cells = top.split_evenly((2, 3));
        for (i, axis) in AXES.iter().enumerate() {
            let (cm, cp) = self.curves(self.nominal, |p| p.translation[i], closed_style);
            let (om, op) = self.curves(self.open, |p| p.translation[i], open_style);
            plot::freq_panel(
                &cells[i],
                &FreqPanel {
                    curves: &[om, cm, goal.clone()],
                    hz: HZ,
                    axis: FreqAxis::Db { floor: FLOOR_DB },
                    y_desc: &format!("|T_{axis}{axis}| (dB)"),
                    x_desc: None,
                },
                s,
            )?;
            plot::freq_panel(
                &cells[3 + i],
                &FreqPanel {
                    curves: &[op, cp],
                    hz: HZ,
                    axis: FreqAxis::Phase,
                    y_desc: &format!("phase of T_{axis}{axis} (deg)"),
                    x_desc: Some("frequency (Hz)"),
                },
                s,
            )?;
        }
        Ok(())
    }

    /// The bottom half: per rotational axis, the angular acceleration per base acceleration
    /// along x, y and z, and its phase.
    fn rotations<DB: DrawingBackend>(
        &self,
        bottom: &DrawingArea<DB, Shift>,
        s: Scale,
    ) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        // Rotations.
        let bottom = plot::heading(
            bottom,
            "rotation: angular acceleration per base acceleration, (rad/s²)/(m/s²), closed loop (the base does not rotate, TM eq. 76)",
            s,
        )?;
        let (legend, bottom) = bottom.split_vertically(s.u(26));
        let from: Vec<ShapeStyle> = (0..3).map(|j| colour(4 + j).stroke_width(2)).collect();
        draw_strip_legend(
            &legend,
            &AXES
                .iter()
                .zip(&from)
                .map(|(b, style)| Entry::line(format!("per base acceleration along {b}"), *style))
                .collect::<Vec<_>>(),
            s,
        )?;
        let cells = bottom.split_evenly((2, 3));
        for (i, axis) in ["θx", "θy", "θz"].iter().enumerate() {
            let (mags, phases): (Vec<Curve>, Vec<Curve>) = (0..3)
                .map(|j| self.curves(self.nominal, |p| p.rotation[i][j], from[j]))
                .unzip();
            plot::freq_panel(
                &cells[i],
                &FreqPanel {
                    curves: &mags,
                    hz: HZ,
                    axis: FreqAxis::Db { floor: FLOOR_DB },
                    y_desc: &format!("{axis}'' (dB re 1 (rad/s²)/(m/s²))"),
                    x_desc: None,
                },
                s,
            )?;
            plot::freq_panel(
                &cells[3 + i],
                &FreqPanel {
                    curves: &phases,
                    hz: HZ,
                    axis: FreqAxis::Phase,
                    y_desc: &format!("phase of {axis}'' (deg)"),
                    x_desc: Some("frequency (Hz)"),
                },
                s,
            )?;
        }
        Ok(())
    }
}

/// A one-line legend across `area`.
fn draw_strip_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    s: Scale,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let font = plot::left_centred(s.u(15));
    let (mut x, y) = (s.px(70), s.px(13));
    for e in entries {
        if let Some(style) = e.style {
            area.draw(&PathElement::new(
                vec![(x, y), (x + s.px(28), y)],
                s.style(style),
            ))?;
            x += s.px(36);
        }
        area.draw(&Text::new(e.text.clone(), (x, y), font.clone()))?;
        let (tw, _) = area.estimate_text_size(&e.text, &font)?;
        x += tw as i32 + s.px(30);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_plain_decimals() {
        assert_eq!(time_cell(0.35000000000000003), "0.35");
        assert_eq!(time_cell(0.0), "0");
        assert_eq!(time_cell(600.0), "600");
        assert_eq!(time_cell(0.05 * 3.0), "0.15");
    }

    #[test]
    fn phase_is_one_turn_blank_where_there_is_none_and_broken_at_wraps() {
        // A lag growing through -180 deg: -170, then -190 read as +170; a gap; a zero; a
        // magnitude under the floor.
        let z = |deg: f64| Some(Complex::from_polar(1.0, deg.to_radians()));
        let zero = Some(Complex::new(0.0, 0.0));
        let tiny = Some(Complex::from_polar(1e-11, 0.3));
        let p = phase_deg(&[z(-170.0), z(-190.0), None, z(-210.0), zero, tiny, z(180.0)]);
        assert!(
            (p[0] + 170.0).abs() < 1e-9 && (p[1] - 170.0).abs() < 1e-9,
            "{p:?}"
        );
        assert!((p[3] - 150.0).abs() < 1e-9, "{p:?}");
        assert!(p[2].is_nan() && p[4].is_nan() && p[5].is_nan(), "{p:?}");
        assert!((p[6] - 180.0).abs() < 1e-9, "{p:?}");
        // The wrap from -170 to +170 is a break in the drawn curve, not a vertical line.
        let drawn = broken_at_wraps(&[1.0, 2.0, 3.0], &[-170.0, 170.0, 160.0]);
        assert_eq!(drawn.len(), 4, "{drawn:?}");
        assert!(drawn[1].1.is_nan() && drawn[2] == (2.0, 170.0), "{drawn:?}");
    }

    #[test]
    fn significant_digits() {
        assert_eq!(significant(0.17443, 3), "0.174");
        assert_eq!(significant(126.77, 4), "126.8");
        assert_eq!(significant(-0.0599, 2), "-0.060");
    }
}
