//! The robustness section as text (`glimit robust`, and the robustness part of `glimit
//! report`): which controller, how it fares over the declared uncertainty set, and the
//! verdict, all read from the library's [`Robustness`].

use std::fmt::Write as _;

use crate::cli::format::{db_text, length_text, number_down};
use glimit::analysis::control::Gains;
use glimit::analysis::freq::db;
use glimit::analysis::report::{Chosen, GoalMargin, Peak, RobustStability, Robustness};
use glimit::analysis::robust::design::{Bound, Constraint};
use glimit::analysis::robust::margins::PhaseCrossover;
use glimit::analysis::robust::{Assessment, Design, Points, Verdict};
use glimit::analysis::stability::Stability;
use glimit::spec::GainSource;

/// `position corner 0.008 Hz, acceleration loop 8 Hz, leak 0.005 Hz, cancellation 0.75`.
pub fn gains_text(g: &Gains) -> String {
    format!(
        "position corner {} Hz, acceleration loop {} Hz, leak {} Hz, stiffness cancellation {}",
        g.position_hz, g.acceleration_hz, g.leak_hz, g.cancellation
    )
}

/// The controller line of the summaries.
pub fn controller_line(c: &Chosen) -> String {
    let g = gains_text(&c.gains);
    match &c.source {
        Some(GainSource::Designed)
            if c.design.as_ref().is_some_and(|d| !d.shortfall().is_empty()) =>
        {
            format!("controller (designed by glimit, missing some of its constraints, below): {g}")
        }
        Some(GainSource::Designed) => {
            format!("controller (designed by glimit, robust over the set): {g}")
        }
        Some(GainSource::Spec) => format!("controller (from [control]): {g}"),
        None => String::from("controller: none (the loops are open in this case)"),
        Some(GainSource::Overridden(keys)) => format!(
            "controller (designed by glimit, then [control] {} from the spec): {g}",
            keys.join(", ")
        ),
    }
}

/// A design constraint with its value and limit: `travel 9.60 mm (limit 10.00 mm)`.
pub fn bound_text(b: &Bound) -> String {
    match b.constraint {
        Constraint::Stability if b.value == 0.0 => String::from("every plant checked stable"),
        Constraint::Stability => format!(
            "stability ({} plant{} checked unstable)",
            b.value,
            if b.value == 1.0 { "" } else { "s" }
        ),
        Constraint::Mu if b.violated() => format!(
            "mu's upper bound reaches {:.2} (the design's limit) on its grid",
            b.limit
        ),
        Constraint::Mu => format!("mu's upper bound below {:.2} on its grid", b.limit),
        Constraint::Travel => format!(
            "travel {} (limit {})",
            length_text(b.value),
            length_text(b.limit)
        ),
        Constraint::DelayMargin if b.at_search_end() => format!(
            "delay margin {:.2} ms or more, every actuator at once (at least {:.2} ms)",
            b.value * 1e3,
            b.limit * 1e3
        ),
        Constraint::DelayMargin => format!(
            "delay margin {:.2} ms, every actuator at once (at least {:.2} ms)",
            b.value * 1e3,
            b.limit * 1e3
        ),
        Constraint::Sampled => format!(
            "sampled loop {} (largest modulus {:.7})",
            if b.violated() { "UNSTABLE" } else { "stable" },
            b.value
        ),
        Constraint::Unmodelled => format!(
            "unmodelled dynamics small-gain bound {:.2} (below {:.0})",
            b.value, b.limit
        ),
    }
}

/// The design line's two figures: what the search reached over the set, and the nominal
/// margin (or why there is none).
fn reached_text(d: &Design, unstable: bool) -> (String, String) {
    let reached = if unstable {
        format!(
            "no candidate keeps every plant of the set stable ({} plants checked; the other constraints are not checked then)",
            d.checked
        )
    } else {
        format!(
            "smallest margin {:.2} dB to the goal over {} plants of the set",
            d.margin_db, d.checked
        )
    };
    // The nominal loop of a candidate that keeps nothing stable has no margin (-inf).
    let nominal = if d.nominal_margin_db.is_finite() {
        format!("nominal {:.2} dB", d.nominal_margin_db)
    } else {
        String::from("the nominal loop has no margin: unstable or a pole on the axis")
    };
    (reached, nominal)
}

/// The design's lines: what it reached, what holds it back, what it met.
pub fn design_lines(d: &Design) -> Vec<String> {
    let list = |bounds: Vec<&Bound>| {
        if bounds.is_empty() {
            String::from("none")
        } else {
            bounds
                .into_iter()
                .map(bound_text)
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let unstable = d
        .constraints
        .iter()
        .any(|b| b.constraint == Constraint::Stability && b.violated());
    let (reached, nominal) = reached_text(d, unstable);
    let mut out = vec![format!(
        "design: {reached} ({nominal}); {} evaluations in {} round{}{}",
        d.evaluations,
        d.rounds,
        if d.rounds == 1 { "" } else { "s" },
        if d.capped {
            ", a local search stopped at its evaluation cap"
        } else {
            ""
        }
    )];
    let shortfall: Vec<&Bound> = d.constraints.iter().filter(|b| b.violated()).collect();
    if !shortfall.is_empty() {
        out.push(format!("design misses: {}", list(shortfall)));
    }
    if unstable {
        return out;
    }
    let binding: Vec<&Bound> = d
        .constraints
        .iter()
        .filter(|b| b.binding() && !b.violated())
        .collect();
    out.push(format!("design held back by: {}", list(binding)));
    let met: Vec<&Bound> = d
        .constraints
        .iter()
        .filter(|b| !b.binding() && !b.violated())
        .collect();
    out.push(format!("design also meets: {}", list(met)));
    if !d.active_bounds.is_empty() {
        out.push(format!(
            "design at the edge of its search box: {}",
            d.active_bounds.join(", ")
        ));
    }
    out
}

/// The gains as a `[control]` table to paste into a spec (every gain, so that the spec's
/// analyses use them instead of designing again).
pub fn control_table(g: &Gains) -> String {
    format!(
        "[control]\nposition_hz = {}\nacceleration_hz = {}\nleak_hz = {}\ncancellation = {}\n",
        g.position_hz, g.acceleration_hz, g.leak_hz, g.cancellation
    )
}

/// The controller line, then the design's lines when glimit designed it, then, for gains
/// `[control]` gives, the constraints as that controller meets them.
pub fn controller_lines(c: &Chosen) -> String {
    let mut out = controller_line(c);
    if let Some(d) = &c.design {
        for line in design_lines(d) {
            out.push('\n');
            out.push_str(&line);
        }
    }
    if !matches!(c.source, Some(GainSource::Designed)) && !c.constraints.is_empty() {
        let (missed, met): (Vec<&Bound>, Vec<&Bound>) =
            c.constraints.iter().partition(|b| b.violated());
        let list = |b: Vec<&Bound>| b.into_iter().map(bound_text).collect::<Vec<_>>().join(", ");
        out.push_str("\nconstraints of the controller used (the design's, checked on the set):");
        if !missed.is_empty() {
            out.push_str(&format!(" MISSES {}", list(missed)));
            if !met.is_empty() {
                out.push(';');
            }
        }
        if !met.is_empty() {
            out.push_str(&format!(" meets {}", list(met)));
        }
    }
    out
}

/// The set, in one line.
fn set_line(a: &Assessment) -> String {
    let r = &a.set.ranges;
    let range = |[lo, hi]: [f64; 2]| format!("x{lo:.2}-{hi:.2}");
    format!(
        "uncertainty set ({} parameters): umbilical stiffness {} and damping {} per umbilical, actuator gain {} per module, centre of mass +-{:.1} mm per axis, mass and inertia {}",
        a.set.len(),
        range(r.stiffness),
        range(r.damping),
        range(r.actuator_gain),
        r.cm_offset * 1e3,
        range(r.mass)
    )
}

/// The verdict line.
pub fn verdict_line(v: &Verdict, worst: Option<&GoalMargin>) -> String {
    match *v {
        Verdict::MeetsRobustly { margin_db } => format!(
            "verdict: meets the goal robustly (0.01-10 Hz: the envelope of every draw stays under the goal, smallest margin {margin_db:.1} dB)"
        ),
        Verdict::MeetsNominally { hz, by_db } if by_db.is_finite() => format!(
            "verdict: meets the goal nominally, not robustly (the envelope misses by {by_db:.1} dB at {hz:.4} Hz)"
        ),
        Verdict::MeetsNominally { .. } => String::from(
            "verdict: meets the goal nominally, not robustly (the closed loop is not robustly stable over the set)",
        ),
        Verdict::Misses { by_db, .. } if by_db.is_infinite() => {
            String::from("verdict: misses the goal (the nominal closed loop is unstable)")
        }
        Verdict::Misses { hz, by_db } => format!(
            "verdict: misses the goal (the nominal closed loop misses by {by_db:.1} dB at {hz:.4} Hz{})",
            worst.map_or(String::new(), |m| format!(", {}", where_text(m)))
        ),
        Verdict::MissesConstraint {
            constraint,
            value,
            limit,
        } => format!(
            "verdict: misses the goal (the controller misses the {} constraint: {})",
            constraint.name(),
            bound_text(&Bound {
                constraint,
                value,
                limit
            })
        ),
    }
}

/// `stable`, `marginally stable (...)` or `UNSTABLE`; `marginal` says why a marginal loop is.
fn stability_text(s: &Stability, marginal: &'static str) -> String {
    match s {
        Stability::Stable { .. } => String::from("stable"),
        Stability::Marginal { .. } => format!("marginally stable ({marginal})"),
        Stability::Unstable { .. } => String::from("UNSTABLE"),
    }
}

/// The robustness summary.
pub fn summary(r: &Robustness) -> String {
    let a = &r.assessment;
    let mut out = String::new();
    let _ = writeln!(out, "{}", set_line(a));
    let _ = writeln!(
        out,
        "nominal closed loop: {} (largest real part {:.3e} 1/s); open loop (A_p): {} (largest real part {:.3e} 1/s)",
        stability_text(
            &a.nominal_stability,
            "an eigenvalue at 0 or on the imaginary axis to rounding"
        ),
        a.nominal_stability.abscissa(),
        stability_text(&a.open_stability, "rigid-body modes at 0"),
        a.open_stability.abscissa()
    );
    stability_lines(&mut out, r);
    margin_lines(&mut out, a);
    travel_line(&mut out, r);
    transmissibility_lines(&mut out, r);
    let _ = writeln!(
        out,
        "{}",
        verdict_line(&r.verdict, r.nominal_margin.as_ref())
    );
    out
}

/// mu, the vertices, the Monte Carlo and robust stability.
fn stability_lines(out: &mut String, r: &Robustness) {
    let a = &r.assessment;
    match &a.mu {
        Some(m) => {
            let _ = writeln!(
                out,
                "mu (structured singular value, one full complex block per parameter): peak upper bound {:.4}, lower bound {:.4}, at {:.4} Hz; robust stability margin {:.3} (the set can grow {:.3}x before mu reaches 1)",
                m.peak_upper,
                m.peak_lower,
                m.peak_hz,
                m.margin(),
                m.margin()
            );
        }
        None => {
            let _ = writeln!(
                out,
                "mu: not computed (the nominal closed loop is unstable)"
            );
        }
    }
    if let Some(v) = &a.vertices {
        let _ = writeln!(
            out,
            "vertices: {} of {} stable; worst largest real part {:.3e} 1/s",
            v.stable, v.count, v.worst_abscissa
        );
    } else {
        let _ = writeln!(
            out,
            "vertices: 2^{} is more than 4096; the Monte Carlo stands in for them",
            a.set.len()
        );
    }
    let mc = &a.monte_carlo;
    let seed = match mc.points {
        Points::MonteCarlo { seed } => seed,
        Points::Vertices => 0,
    };
    let _ = writeln!(
        out,
        "Monte Carlo (exact plants, {} draws, seed {seed}): {} stable ({:.2} %); worst largest real part {:.3e} 1/s",
        mc.count,
        mc.stable,
        100.0 * mc.stable as f64 / mc.count.max(1) as f64,
        mc.worst_abscissa
    );
    robust_stability_line(out, r);
}

/// `robust stability: ...`: robust, or the destabilising point, or mu's word alone.
fn robust_stability_line(out: &mut String, r: &Robustness) {
    let a = &r.assessment;
    let _ = match &r.robust {
        RobustStability::Robust => {
            writeln!(out, "robust stability: robust over the declared set")
        }
        RobustStability::NotRobust {
            at: Some((values, re)),
        } => writeln!(
            out,
            "robust stability: NOT ROBUST: the closed loop is unstable at {} (largest real part {re:.3e} 1/s)",
            a.set.describe(values)
        ),
        RobustStability::NotRobust { at: None } => writeln!(
            out,
            "robust stability: NOT ROBUST: mu reaches 1 (no sampled exact plant is unstable)"
        ),
    };
}

/// The classical margins, one line per channel.
fn margin_lines(out: &mut String, a: &Assessment) {
    if a.margins.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "classical margins of the nominal loop, broken at each actuator with the others closed:"
    );
    let names = glimit::export::control_names(a.margins.len() / 2);
    let gain = |c: Option<&PhaseCrossover>| {
        c.map_or(String::from("none"), |c| {
            format!("{:+.1} dB at {:.4} Hz", db(c.gain_margin), c.hz)
        })
    };
    for m in &a.margins {
        let phase = m.phase().map_or(String::from("none"), |c| {
            let mut text = format!("{:.1} deg at {:.4} Hz", c.phase_margin_deg, c.hz);
            if c.phase_margin_deg < 0.0 && a.nominal_stability.is_stable() {
                let _ = write!(
                    text,
                    " (negative, yet the loop is stable: its phase leads there, arg l = {:+.1} deg)",
                    c.phase_margin_deg + 180.0
                );
            }
            text
        });
        let delay = m.delay().map_or(String::from("none"), |c| {
            format!("{:.3} s at {:.4} Hz", c.delay_margin_s, c.hz)
        });
        let (lo, hi) = m.disk_gains();
        let disk_gain = if m.disk.alpha >= 2.0 {
            String::from("any gain")
        } else {
            format!("gain {:+.1}/{:+.1} dB", db(lo), db(hi))
        };
        let _ = writeln!(
            out,
            "  {:<5} gain margin {} / {}, phase margin {phase}, delay margin {delay}, disk margin {} ({disk_gain}, phase {:.1} deg)",
            names.get(m.channel).map_or("?", |s| s.as_str()),
            gain(m.gain_up()),
            gain(m.gain_down()),
            // Truncated, not rounded: a margin is never printed larger than it is (1.9996 is
            // 1.999, not the 2.000 of a loop that tolerates any gain).
            number_down(m.disk.alpha, 3),
            m.disk_phase_deg()
        );
    }
}

/// The travel line.
fn travel_line(out: &mut String, r: &Robustness) {
    let within = |ok: bool| if ok { "within" } else { "EXCEEDS" };
    let _ = match &r.travel {
        Ok(t) => writeln!(
            out,
            "travel (limit {:.1} mm, relative displacement at the position sensors): 1 micro-g accelerometer bias {:.2} mm ({} the limit; axis {}, at {:.0} s); 1 micro-g quasi-steady base step {:.2} mm ({} the limit)",
            t.limit * 1e3,
            t.bias * 1e3,
            within(t.bias_within),
            ["x", "y", "z"][t.bias_axis],
            t.bias_at,
            t.base * 1e3,
            within(t.base_within)
        ),
        Err(e) => writeln!(out, "travel: {e}"),
    };
}

/// The transmissibility table, the peaks and the nominal margin.
fn transmissibility_lines(out: &mut String, r: &Robustness) {
    let _ = writeln!(
        out,
        "transmissibility, base to platform acceleration at the worst of the centre of mass and {} accelerometers (largest singular value, dB; envelope over the stable draws and vertices):",
        r.assessment.sites.len() - 1
    );
    for d in &r.decades {
        let _ = writeln!(
            out,
            "  {:>6} Hz: nominal {} ({}), envelope {} ({}), goal {:6.1}, open loop {}",
            d.hz,
            db_text(d.nominal),
            d.nominal_judgement.name(),
            db_text(d.envelope),
            d.envelope_judgement.name(),
            d.goal_db,
            db_text(d.open),
        );
    }
    let text = |what: &str, p: &Peak| match *p {
        Peak::At { hz, value } => {
            format!("{what} {} dB at {hz:.4} Hz", db_text(Some(value)).trim())
        }
        Peak::NoTransmission => format!("{what}: no transmission"),
    };
    let _ = writeln!(
        out,
        "peaks (worst site): {}; {}",
        text("open loop", &r.open_peak),
        text("closed loop", &r.closed_peak)
    );
    match &r.nominal_margin {
        Some(m) => {
            // A negative margin is a miss: where it misses most, not where it comes closest.
            let at = if m.margin_db < 0.0 {
                "misses most at"
            } else {
                "closest at"
            };
            let _ = writeln!(
                out,
                "nominal margin to the goal, 0.01-10 Hz: {:.1} dB ({at} {:.4} Hz, {})",
                m.margin_db,
                m.hz,
                where_text(m)
            );
        }
        None => {
            let _ = writeln!(
                out,
                "nominal margin to the goal, 0.01-10 Hz: none (the nominal closed loop's \
                 response is not finite at some frequency of the grid: a pole on the \
                 imaginary axis there)"
            );
        }
    }
}

/// `at accelerometer 3, base acceleration along z`: the worst site and the base direction
/// (`mostly along` below 99 % of the direction, the components beside it below 90 %).
fn where_text(m: &GoalMargin) -> String {
    let (axis, share) = m.main_axis();
    let axis = ["x", "y", "z"][axis];
    let along = if share >= 0.99 {
        format!("along {axis}")
    } else if share >= 0.9 {
        format!("mostly along {axis}")
    } else {
        let [x, y, z] = m.direction;
        format!("along |x, y, z| = {x:.2}, {y:.2}, {z:.2}")
    };
    format!("{}, base acceleration {along}", m.site)
}
