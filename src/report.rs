//! `glimit report`, `glimit simulate`, `glimit freq`: the TM's section 5 as files.
//!
//! Writes into a directory: the model (`model.json`, `model.m`), the three cases
//! (`case{1,2,3}.csv` and `.svg`: the 2N position-sensor and 2N accelerometer outputs of the
//! linear and of the nonlinear model), the transmissibility (`transmissibility.csv`,
//! `transmissibility.svg` with the g-LIMIT goal, `direct.svg`), and returns a summary.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::Path;

use glimit::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use glimit::analysis::freq::{Point, db, goal, log_grid, transmissibility};
use glimit::analysis::simulate::{Case, Comparison, run};
use glimit::truth::TruthModel;
use glimit::{Matrices, Reference};
use plotters::prelude::*;

type Error = Box<dyn std::error::Error>;

/// Progress on stderr, only when it is a terminal.
pub fn progress(step: usize, total: usize, what: &str) {
    if std::io::stderr().is_terminal() {
        eprintln!("[{step}/{total}] {what}");
    }
}

/// Everything the analysis needs of one spec.
pub struct Analysis {
    pub matrices: Matrices,
    pub truth: TruthModel,
    pub gains: Gains,
    /// The plant with every umbilical 20 % stiffer than modelled (TM section 4's
    /// uncertainty), for the robustness of the model-based stiffness cancellation.
    pub stiffer: Matrices,
}

/// Runs one case and writes its CSV and SVG into `dir`.
pub fn case(a: &Analysis, c: Case, dir: &Path) -> Result<Comparison, Error> {
    let cmp = run(&a.matrices, &a.truth, &a.gains, c)?;
    let n = a.matrices.module_count();
    let names: Vec<String> = glimit::export::position_names(n)
        .into_iter()
        .chain(glimit::export::accel_names(n))
        .collect();
    let mut csv = String::from("t");
    for prefix in ["linear", "truth"] {
        for name in &names {
            let _ = write!(csv, ",{prefix}_{name}");
        }
    }
    csv.push('\n');
    for (k, t) in cmp.linear.time.iter().enumerate() {
        let _ = write!(csv, "{t}");
        for trace in [&cmp.linear, &cmp.truth] {
            for v in trace.sensors.row(k).iter() {
                let _ = write!(csv, ",{v:e}");
            }
        }
        csv.push('\n');
    }
    std::fs::write(dir.join(format!("case{}.csv", c.number())), csv)?;
    plot_case(&cmp, &names, &dir.join(format!("case{}.svg", c.number())))?;
    Ok(cmp)
}

fn plot_case(cmp: &Comparison, names: &[String], path: &Path) -> Result<(), Error> {
    let root = SVGBackend::new(path, (1100, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 1));
    let ns = cmp.linear.sensors.ncols();
    let t_end = *cmp.linear.time.last().unwrap_or(&1.0);
    let title = match cmp.case {
        Case::DirectForce => "case 1: direct force pulse, controllers off",
        Case::BaseSine => "case 2: sinusoidal base acceleration, acceleration loop on",
        Case::InitialDisplacement => {
            "case 3: initial displacement, acceleration and position loops on"
        }
    };
    for (p, (range, unit, scale)) in panels.iter().zip([
        (0..ns / 2, "position sensors (mm)", 1e3),
        (ns / 2..ns, "accelerometers (micro-g)", 1e6 / 9.80665),
    ]) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for j in range.clone() {
            for v in cmp
                .linear
                .sensors
                .column(j)
                .iter()
                .chain(cmp.truth.sensors.column(j).iter())
            {
                lo = lo.min(v * scale);
                hi = hi.max(v * scale);
            }
        }
        if hi <= lo {
            hi = lo + 1.0;
        }
        let pad = 0.05 * (hi - lo);
        let caption = if range.start == 0 {
            title.to_string()
        } else {
            String::new()
        };
        let mut chart = ChartBuilder::on(p)
            .caption(caption, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(unit)
            .draw()?;
        for (c, j) in range.enumerate() {
            let color = Palette99::pick(c).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    points(&cmp.linear, j, scale),
                    color.stroke_width(2),
                ))?
                .label(format!("{} (linear)", names[j]))
                .legend(legend_mark(color.stroke_width(2)));
            let grey = BLACK.mix(0.5).stroke_width(1);
            chart.draw_series(LineSeries::new(points(&cmp.truth, j, scale), grey))?;
        }
        draw_legend(&mut chart)?;
    }
    root.present()?;
    Ok(())
}

/// The frequency analysis: open- and closed-loop transmissibility, and the real parts of
/// the closed loop's eigenvalues.
pub struct Freq {
    pub open: Vec<Point>,
    pub closed: Vec<Point>,
    /// Closed loop on the 20 % stiffer plant, controller designed on the nominal one.
    pub stiffer: Vec<Point>,
    pub eigen_re: Vec<f64>,
}

/// One sensor output of a trace, scaled, as plot points (t, value).
fn points(trace: &glimit::analysis::simulate::Trace, output: usize, scale: f64) -> Vec<(f64, f64)> {
    trace
        .time
        .iter()
        .zip(trace.sensors.column(output).iter())
        .map(|(t, v)| (*t, v * scale))
        .collect()
}

/// The legend's sample line in a series' style.
fn legend_mark(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style)
}

/// The legend box, as every plot of the report draws it.
fn draw_legend<'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, CT>,
) -> Result<(), Error> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// The open- and closed-loop transmissibility, written as CSV and SVG.
pub fn freq(a: &Analysis, dir: &Path) -> Result<Freq, Error> {
    let grid = log_grid(1e-3, 1e2, 25);
    let open = ClosedLoop::new(
        &a.matrices,
        &Controller::design(&a.matrices, &a.gains, Loops::OFF)?,
    );
    let closed = ClosedLoop::new(
        &a.matrices,
        &Controller::design(&a.matrices, &a.gains, Loops::BOTH)?,
    );
    let t_open = transmissibility(&open, &grid);
    let t_closed = transmissibility(&closed, &grid);
    let nominal = Controller::design(&a.matrices, &a.gains, Loops::BOTH)?;
    let t_stiffer = transmissibility(&ClosedLoop::new(&a.stiffer, &nominal), &grid);
    let mut csv = String::from(
        "hz,open_max_sv,closed_max_sv,closed_x,closed_y,closed_z,goal,direct_open_max_sv,direct_closed_max_sv\n",
    );
    for (o, c) in t_open.iter().zip(&t_closed) {
        let _ = writeln!(
            csv,
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            o.hz,
            o.max_sv,
            c.max_sv,
            c.axes[0],
            c.axes[1],
            c.axes[2],
            goal(o.hz),
            o.direct_max_sv,
            c.direct_max_sv
        );
    }
    std::fs::write(dir.join("transmissibility.csv"), csv)?;
    plot_freq(&t_open, &t_closed, &dir.join("transmissibility.svg"), false)?;
    plot_freq(&t_open, &t_closed, &dir.join("direct.svg"), true)?;
    let eigen_re: Vec<f64> = closed.eigenvalues()?.iter().map(|l| l.re).collect();
    Ok(Freq {
        open: t_open,
        closed: t_closed,
        stiffer: t_stiffer,
        eigen_re,
    })
}

fn plot_freq(open: &[Point], closed: &[Point], path: &Path, direct: bool) -> Result<(), Error> {
    let root = SVGBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let value = |p: &Point| db(if direct { p.direct_max_sv } else { p.max_sv });
    let all: Vec<f64> = open.iter().chain(closed).map(value).collect();
    let lo = all
        .iter()
        .fold(f64::INFINITY, |a, b| a.min(*b))
        .min(if direct { 0.0 } else { -80.0 });
    let hi = all.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b)) + 5.0;
    let (caption, ydesc) = if direct {
        (
            "direct force f_d to platform acceleration (largest singular value)",
            "dB re 1 (m/s^2)/N",
        )
    } else {
        (
            "transmissibility: base to platform acceleration (largest singular value)",
            "|T| (dB)",
        )
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((1e-3f64..1e2f64).log_scale(), lo.floor()..hi.ceil())?;
    chart
        .configure_mesh()
        .x_desc("frequency (Hz)")
        .y_desc(ydesc)
        .draw()?;
    for (label, points, color) in [("open loop", open, RED), ("closed loop", closed, BLUE)] {
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|p| (p.hz, value(p))),
                color.stroke_width(2),
            ))?
            .label(label)
            .legend(legend_mark(color.stroke_width(2)));
    }
    if !direct {
        let g = log_grid(1e-3, 1e2, 25);
        chart
            .draw_series(LineSeries::new(
                g.iter().map(|f| (*f, db(goal(*f)))),
                BLACK.stroke_width(1),
            ))?
            .label("g-LIMIT goal (Calhoun & Hampton 2002)")
            .legend(legend_mark(BLACK.into()));
    }
    draw_legend(&mut chart)?;
    root.present()?;
    Ok(())
}

/// The summary lines for the attenuation at the report's frequencies.
pub fn attenuation_lines(open: &[Point], closed: &[Point], stiffer: &[Point]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "transmissibility, closed loop (largest singular value), against the g-LIMIT goal:"
    );
    for f in [0.01, 0.1, 1.0, 10.0] {
        let nearest = |pts: &[Point]| {
            pts.iter()
                .min_by(|a, b| (a.hz / f).ln().abs().total_cmp(&(b.hz / f).ln().abs()))
                .cloned()
        };
        if let (Some(p), Some(o), Some(k)) = (nearest(closed), nearest(open), nearest(stiffer)) {
            let (t, g) = (db(p.max_sv), db(goal(p.hz)));
            let verdict = if t <= g { "meets" } else { "misses" };
            let _ = writeln!(
                out,
                "  {:>6} Hz: {t:7.1} dB   goal {g:6.1} dB   margin {:5.1} dB ({verdict});   open loop {:6.1} dB;   umbilicals +20 %: {:6.1} dB",
                f,
                g - t,
                db(o.max_sv),
                db(k.max_sv)
            );
        }
    }
    out
}

/// Loads a spec for the analysis.
pub fn analysis(spec: &glimit::spec::Spec, config: glimit::Config) -> Result<Analysis, Error> {
    let reference = Reference::new(config.clone())?;
    let mut stiffer = config.clone();
    for u in &mut stiffer.umbilicals {
        u.stiffness *= 1.2;
    }
    Ok(Analysis {
        matrices: Matrices::from_reference(&reference),
        truth: TruthModel::new(config)?,
        gains: Gains::from_spec(spec),
        stiffer: Matrices::from_reference(&Reference::new(stiffer)?),
    })
}
