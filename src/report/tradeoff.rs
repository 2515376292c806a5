//! `glimit design --tradeoff`: the library's trade-off fronts rendered as text lines,
//! `tradeoff.csv` and `tradeoff.svg`/`.png`.

use std::fmt::Write as _;
use std::path::Path;

use glimit::analysis::robust::design::tradeoff::{Axis, Front, Point, Reachable};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::Error;
use super::plot::{self, Entry, Figure, Scale, colour};
use crate::cli::format::significant;

/// The files [`write`] writes.
pub const FILES: [&str; 3] = ["tradeoff.csv", "tradeoff.svg", "tradeoff.png"];

/// The axis' values as shown: mm for the travel limit, Hz for the frequency.
fn shown(axis: Axis, value: f64) -> f64 {
    match axis {
        Axis::TravelLimit => value * 1e3,
        Axis::UnmodelledHz => value,
    }
}

/// The axis' display unit.
fn unit(axis: Axis) -> &'static str {
    match axis {
        Axis::TravelLimit => "mm",
        Axis::UnmodelledHz => "Hz",
    }
}

/// `7.3 mm`.
fn with_unit(axis: Axis, value: f64) -> String {
    format!("{} {}", significant(shown(axis, value), 3), unit(axis))
}

/// A margin as text: `-1.23 dB`, or why there is none (a design that keeps nothing stable).
fn margin_text(db: f64) -> String {
    if db.is_finite() {
        format!("{db:.2} dB")
    } else {
        "no stable design".into()
    }
}

/// What the front says, in one line: the key, its declared value and where the goal is
/// reachable.
fn reachable_line(front: &Front) -> String {
    let head = format!(
        "{} (declared {})",
        front.axis.key(),
        with_unit(front.axis, front.declared)
    );
    match front.reachable {
        Reachable::From { value, below: None } => format!(
            "{head}: meets the goal robustly across the range, from {} (the tightest tried)",
            with_unit(front.axis, value)
        ),
        Reachable::From {
            value,
            below: Some(below),
        } => format!(
            "{head}: meets the goal robustly from {} (misses at {})",
            with_unit(front.axis, value),
            with_unit(front.axis, below)
        ),
        Reachable::Nowhere { best_db: Some(db) } => format!(
            "{head}: misses the goal over the whole range (best {} at {})",
            margin_text(db),
            with_unit(
                front.axis,
                front.points.last().map_or(f64::NAN, |p| p.value)
            )
        ),
        Reachable::Nowhere { best_db: None } => {
            format!("{head}: no design meets the constraints over the whole range")
        }
    }
}

/// The constraints that hold a point back, `travel, delay margin`, or `none`.
fn binding_text(p: &Point) -> String {
    if p.binding.is_empty() {
        "none".into()
    } else {
        p.binding
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The lines `glimit design --tradeoff` prints: per axis, the verdict, then each design.
pub fn lines(fronts: &[Front]) -> Vec<String> {
    let mut out = vec![format!(
        "trade-off ({} designs, each checked on the whole set like the design itself):",
        fronts.iter().map(|f| f.points.len()).sum::<usize>()
    )];
    for f in fronts {
        out.push(format!("  {}", reachable_line(f)));
        for (p, front) in f.points.iter().zip(f.front()) {
            out.push(format!(
                "    {:>9}  {:>9}  {:<10}  front {:>9}  binding: {}{}",
                with_unit(f.axis, p.value),
                margin_text(p.margin_db),
                if p.meets() {
                    "meets"
                } else if p.feasible {
                    "misses"
                } else {
                    "infeasible"
                },
                front.map_or("none".into(), margin_text),
                binding_text(p),
                if p.bisection { " (bisection)" } else { "" }
            ));
        }
    }
    out
}

/// `tradeoff.csv`: one row per design.
pub fn csv(fronts: &[Front]) -> String {
    let mut csv = String::from(
        "axis,value,unit,margin_db,feasible,meets,front_db,binding,position_hz,acceleration_hz,leak_hz,cancellation,bisection\n",
    );
    let cell = |v: f64| {
        if v.is_finite() {
            format!("{v:e}")
        } else {
            String::new()
        }
    };
    for f in fronts {
        for (p, front) in f.points.iter().zip(f.front()) {
            let g = p.gains;
            let binding: Vec<&str> = p.binding.iter().map(|c| c.key()).collect();
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                f.axis.key(),
                cell(shown(f.axis, p.value)),
                unit(f.axis),
                cell(p.margin_db),
                p.feasible,
                p.meets(),
                front.map_or(String::new(), cell),
                binding.join(" "),
                cell(g.position_hz),
                cell(g.acceleration_hz),
                cell(g.leak_hz),
                cell(g.cancellation),
                p.bisection
            );
        }
    }
    csv
}

/// Writes [`FILES`] into `dir`.
pub fn write(fronts: &[Front], dir: &Path, caption: &str) -> Result<(), Error> {
    std::fs::write(dir.join(FILES[0]), csv(fronts))?;
    plot::write(&TradeoffFigure { fronts }, dir, "tradeoff", caption)
}

/// `tradeoff.svg`: per axis, the margin of each design and the front against the value.
struct TradeoffFigure<'a> {
    fronts: &'a [Front],
}

impl Figure for TradeoffFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 420 * self.fronts.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, s: Scale) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let area = plot::titled(
            root,
            "trade-off: the design's smallest margin to the goal over the set, one constraint moved",
            s,
        )?;
        let panels = area.split_evenly((self.fronts.len().max(1), 1));
        for (f, panel) in self.fronts.iter().zip(panels) {
            let panel = plot::heading(&panel, &reachable_line(f), s)?;
            let (w, _) = panel.dim_in_pixel();
            let (chart_area, side) = panel.split_horizontally(w - s.u(300));
            draw_front(f, &chart_area, s)?;
            let design = colour(0).stroke_width(2);
            let front = colour(3).stroke_width(3);
            let entries = [
                Entry::line("each design", design),
                Entry::note("(hollow: misses a constraint)"),
                Entry::line("front (best so far)", front),
                Entry::line("the goal (0 dB)", BLACK.stroke_width(1)),
                Entry::note(""),
                Entry::note(format!("declared {}", with_unit(f.axis, f.declared))),
            ];
            plot::legend(&side, &entries, 24, s)?;
        }
        Ok(())
    }
}

/// `10^v` to two significant digits (`400`, not `398`), as a tick label.
fn tick(v: f64) -> String {
    let x = 10f64.powf(v);
    let unit = 10f64.powi(x.log10().floor() as i32 - 1);
    let rounded = (x / unit).round() * unit;
    if rounded >= 10.0 {
        format!("{rounded:.0}")
    } else {
        significant(rounded, 2)
    }
}

/// One panel: margin (dB) against the axis' value, log scale.
fn draw_front<DB: DrawingBackend>(
    f: &Front,
    area: &DrawingArea<DB, Shift>,
    s: Scale,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    // The x axis in decades of the value, labelled with the value itself (a log axis of
    // plotters labels only the decades, and the sweep spans about one).
    let xs: Vec<f64> = f
        .points
        .iter()
        .map(|p| shown(f.axis, p.value).log10())
        .collect();
    let (x_lo, x_hi) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min) - 0.05,
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 0.05,
    );
    let margins: Vec<f64> = f
        .points
        .iter()
        .map(|p| p.margin_db)
        .filter(|m| m.is_finite())
        .collect();
    let y_lo = margins.iter().copied().fold(0.0, f64::min).floor() - 1.0;
    let y_hi = margins.iter().copied().fold(0.0, f64::max).ceil() + 1.0;
    let mut chart = ChartBuilder::on(area)
        .margin_top(s.u(8))
        .margin_right(s.u(14))
        .margin_left(s.u(8))
        .x_label_area_size(s.u(44))
        .y_label_area_size(s.u(80))
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)?;
    let label = |v: &f64| tick(*v);
    let x_desc = format!("{} ({}, log scale)", f.axis.key(), unit(f.axis));
    chart
        .configure_mesh()
        .x_labels(10)
        .y_labels(8)
        .x_label_formatter(&label)
        .y_label_formatter(&|v: &f64| format!("{v:.0}"))
        .x_desc(x_desc)
        .y_desc("smallest margin to the goal (dB)")
        .label_style((plot::SANS, s.u(14)))
        .axis_desc_style((plot::SANS, s.u(15)))
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(x_lo, 0.0), (x_hi, 0.0)],
        s.style(BLACK.stroke_width(1)),
    ))?;
    draw_points(f, &xs, &mut chart, s)
}

/// The designs (filled where they meet every constraint) and the front, at `xs`.
fn draw_points<DB: DrawingBackend>(
    f: &Front,
    xs: &[f64],
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    s: Scale,
) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    let design = colour(0).stroke_width(2);
    let points: Vec<(f64, f64, bool)> = f
        .points
        .iter()
        .zip(xs)
        .filter(|(p, _)| p.margin_db.is_finite())
        .map(|(p, x)| (*x, p.margin_db, p.feasible))
        .collect();
    chart.draw_series(LineSeries::new(
        points.iter().map(|(x, y, _)| (*x, *y)),
        s.style(design),
    ))?;
    // Filled: the design meets every constraint; hollow: it misses one.
    chart.draw_series(points.iter().map(|(x, y, feasible)| {
        let style = if *feasible {
            design.filled()
        } else {
            WHITE.filled()
        };
        Circle::new((*x, *y), s.u(5), s.style(style))
    }))?;
    chart.draw_series(
        points
            .iter()
            .map(|(x, y, _)| Circle::new((*x, *y), s.u(5), s.style(design))),
    )?;
    let front: Vec<(f64, f64)> = f
        .front()
        .into_iter()
        .zip(xs)
        .filter_map(|(m, x)| m.filter(|m| m.is_finite()).map(|m| (*x, m)))
        .collect();
    chart.draw_series(LineSeries::new(front, s.style(colour(3).stroke_width(3))))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glimit::analysis::control::Gains;
    use glimit::analysis::robust::design::Constraint;

    fn point(value: f64, margin_db: f64, feasible: bool) -> Point {
        Point {
            value,
            margin_db,
            feasible,
            binding: vec![Constraint::Travel],
            gains: Gains::default(),
            bisection: false,
        }
    }

    fn front(points: Vec<Point>, reachable: Reachable) -> Front {
        Front {
            axis: Axis::TravelLimit,
            declared: 0.010,
            points,
            reachable,
        }
    }

    #[test]
    fn each_outcome_reads_as_what_the_library_decided() {
        let points = vec![point(0.005, -1.0, true), point(0.010, 2.0, true)];
        let from = Reachable::From {
            value: 0.010,
            below: Some(0.005),
        };
        assert_eq!(
            reachable_line(&front(points.clone(), from)),
            "robustness.travel_limit (declared 10.0 mm): meets the goal robustly from 10.0 mm (misses at 5.00 mm)"
        );
        let first = Reachable::From {
            value: 0.005,
            below: None,
        };
        assert!(
            reachable_line(&front(points.clone(), first))
                .ends_with("from 5.00 mm (the tightest tried)")
        );
        let nowhere = Reachable::Nowhere {
            best_db: Some(-0.5),
        };
        assert!(
            reachable_line(&front(points.clone(), nowhere))
                .ends_with("misses the goal over the whole range (best -0.50 dB at 10.0 mm)")
        );
        let none = Reachable::Nowhere { best_db: None };
        assert!(
            reachable_line(&front(points, none))
                .ends_with("no design meets the constraints over the whole range")
        );
    }

    #[test]
    fn a_design_with_no_stable_plant_prints_no_infinity() {
        let points = vec![
            point(0.001, f64::NEG_INFINITY, false),
            point(0.010, 1.0, true),
        ];
        let f = [front(
            points,
            Reachable::From {
                value: 0.010,
                below: Some(0.001),
            },
        )];
        let text = lines(&f).join("\n");
        assert!(text.contains("no stable design"), "{text}");
        let non_finite = |t: &str| {
            t.split(|c: char| !c.is_ascii_alphanumeric())
                .any(|w| matches!(w, "inf" | "NaN"))
        };
        assert!(!non_finite(&text), "{text}");
        let csv = csv(&f);
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(rows.len(), 3);
        assert!(rows[0].starts_with("axis,value,unit,margin_db,feasible,meets,front_db"));
        assert!(
            rows[1].starts_with("robustness.travel_limit,1e0,mm,,false,false,,travel,"),
            "{}",
            rows[1]
        );
        assert!(
            rows[2].starts_with("robustness.travel_limit,1e1,mm,1e0,true,true,1e0,travel,"),
            "{}",
            rows[2]
        );
        assert!(!non_finite(&csv), "{csv}");
    }

    #[test]
    fn ticks_read_with_two_significant_digits() {
        assert_eq!(tick(398.1f64.log10()), "400");
        assert_eq!(tick(6.31f64.log10()), "6.3");
        assert_eq!(tick(25.0f64.log10()), "25");
    }
}
