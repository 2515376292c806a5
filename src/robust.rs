//! `glimit robust` and the robustness section of `glimit report`: which controller, how it
//! fares over the declared uncertainty set, and the verdict.

use std::fmt::Write as _;

use glimit::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use glimit::analysis::freq::{SiteResponse, db, goal, refine_peak};
use glimit::analysis::robust::assess::worst_excess;
use glimit::analysis::robust::{Assessment, DesignError, Ranges, Verdict};
use glimit::spec::{GainSource, Spec};
use glimit::{Config, Matrices};

/// The controller the analysis uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Chosen {
    /// Its gains.
    pub gains: Gains,
    /// Where they come from; `None` for no controller (only open-loop work,
    /// `simulate --case 1`).
    pub source: Option<GainSource>,
}

/// The controller of a spec ([`Spec::controller`]): `[control]` when it gives every gain,
/// otherwise the design over the declared set with any `[control]` values overriding it.
pub fn controller(spec: &Spec, config: &Config, ranges: &Ranges) -> Result<Chosen, DesignError> {
    let c = spec.controller(config, ranges)?;
    Ok(Chosen {
        gains: c.gains,
        source: Some(c.source),
    })
}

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

/// The value of a curve at the grid point nearest `f`.
fn at(grid: &[f64], values: &[f64], f: f64) -> Option<f64> {
    grid.iter()
        .zip(values)
        .min_by(|a, b| (a.0 / f).ln().abs().total_cmp(&(b.0 / f).ln().abs()))
        .map(|(_, v)| *v)
}

/// A dB figure: `-21.9`, `< -200` for zero (or less), `pole` where the response is
/// unbounded (a pole on the imaginary axis), `n/a` where there is none.
fn db_text(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() && db(v) > -200.0 => format!("{:7.1}", db(v)),
        Some(v) if v.is_finite() => format!("{:>7}", "< -200"),
        Some(_) => format!("{:>7}", "pole"),
        None => format!("{:>7}", "n/a"),
    }
}

/// The verdict line.
pub fn verdict_line(a: &Assessment) -> String {
    match a.verdict() {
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
            "verdict: misses the goal (the nominal closed loop misses by {by_db:.1} dB at {hz:.4} Hz)"
        ),
    }
}

/// The robustness summary of an assessment of `config`, whose model is `nominal`.
pub fn summary(a: &Assessment, config: &Config, nominal: &Matrices) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{}", set_line(a));
    let _ = writeln!(
        out,
        "nominal closed loop: {} (largest real part {:.3e} 1/s); open loop (A_p): {} (largest real part {:.3e} 1/s)",
        if a.nominal_abscissa < 0.0 {
            "stable"
        } else {
            "UNSTABLE"
        },
        a.nominal_abscissa,
        if a.open_abscissa < -1e-12 {
            "stable"
        } else if a.open_abscissa <= 1e-9 {
            "marginally stable (rigid-body modes at 0)"
        } else {
            "UNSTABLE"
        },
        a.open_abscissa
    );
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
        glimit::analysis::robust::Points::MonteCarlo { seed } => seed,
        glimit::analysis::robust::Points::Vertices => 0,
    };
    let _ = writeln!(
        out,
        "Monte Carlo (exact plants, {} draws, seed {seed}): {} stable ({:.2} %); worst largest real part {:.3e} 1/s",
        mc.count,
        mc.stable,
        100.0 * mc.stable as f64 / mc.count.max(1) as f64,
        mc.worst_abscissa
    );
    if a.robustly_stable() {
        let _ = writeln!(out, "robust stability: robust over the declared set");
    } else {
        match &a.destabilising {
            Some((values, re)) => {
                let _ = writeln!(
                    out,
                    "robust stability: NOT ROBUST: the closed loop is unstable at {} (largest real part {re:.3e} 1/s)",
                    a.set.describe(values)
                );
            }
            None => {
                let _ = writeln!(
                    out,
                    "robust stability: NOT ROBUST: mu reaches 1 (no sampled exact plant is unstable)"
                );
            }
        }
    }
    if !a.margins.is_empty() {
        let _ = writeln!(
            out,
            "classical margins of the nominal loop, broken at each actuator with the others closed:"
        );
        let names = glimit::export::control_names(a.margins.len() / 2);
        let factor_db = |g: f64| {
            if g.is_finite() && g > 0.0 {
                format!("{:+.1} dB", db(g))
            } else {
                String::from("none")
            }
        };
        let or_none = |x: f64, text: String| {
            if x.is_finite() {
                text
            } else {
                String::from("none")
            }
        };
        for m in &a.margins {
            let (lo, hi) = m.disk_gains();
            let disk_gain = if m.disk >= 2.0 - 1e-9 {
                String::from("any gain")
            } else {
                format!("gain {:+.1}/{:+.1} dB", db(lo), db(hi))
            };
            let _ = writeln!(
                out,
                "  {:<5} gain margin {} / {}, phase margin {}, delay margin {}, disk margin {:.3} ({disk_gain}, phase {:.1} deg)",
                names.get(m.channel).map_or("?", |s| s.as_str()),
                factor_db(m.gain_up.0),
                factor_db(m.gain_down.0),
                or_none(
                    m.phase.0,
                    format!("{:.1} deg at {:.4} Hz", m.phase.0, m.phase.1)
                ),
                or_none(m.delay, format!("{:.3} s", m.delay)),
                m.disk,
                m.disk_phase_deg()
            );
        }
    }
    let limit = a.set.ranges.travel_limit;
    match &a.travel {
        Ok(t) => {
            let verdict = |p: f64| if p <= limit { "within" } else { "EXCEEDS" };
            let _ = writeln!(
                out,
                "travel (limit {:.1} mm, relative displacement at the position sensors): 1 micro-g accelerometer bias {:.2} mm ({} the limit; axis {}, at {:.0} s); 1 micro-g quasi-steady base step {:.2} mm ({} the limit)",
                limit * 1e3,
                t.bias.peak * 1e3,
                verdict(t.bias.peak),
                ["x", "y", "z"][t.bias.axis],
                t.bias.at,
                t.base.peak * 1e3,
                verdict(t.base.peak)
            );
        }
        Err(e) => {
            let _ = writeln!(out, "travel: {e}");
        }
    }
    let _ = writeln!(
        out,
        "transmissibility, base to platform acceleration at the worst of the centre of mass and {} accelerometers (largest singular value, dB; envelope over the stable draws and vertices):",
        a.sites.len() - 1
    );
    let worst = a.nominal_worst();
    let envelope = a.envelope();
    for f in [0.01, 0.1, 1.0, 10.0] {
        let n = at(&a.grid, &worst, f);
        let e = at(&a.grid, &envelope, f);
        let g = db(goal(f));
        let judge = |x: Option<f64>| match x {
            Some(v) if v.is_finite() && db(v) <= g => "meets",
            Some(_) => "misses",
            None => "n/a",
        };
        let _ = writeln!(
            out,
            "  {f:>6} Hz: nominal {} ({}), envelope {} ({}), goal {g:6.1}, open loop {}",
            db_text(n),
            judge(n),
            db_text(e),
            judge(e),
            db_text(at(&a.grid, &a.open, f)),
        );
    }
    let peak = |cl: &SiteResponse, values: &[f64]| {
        refine_peak(&a.grid, values, &|f| {
            cl.at(f).map(|v| v.into_iter().fold(0.0, f64::max))
        })
    };
    let sites = glimit::analysis::freq::sites(config);
    let open_cl =
        Controller::design(nominal, &a.gains, Loops::OFF).map(|k| ClosedLoop::new(nominal, &k));
    let closed_cl = ClosedLoop::new(nominal, &a.controller);
    let mut parts = Vec::new();
    // A curve that is zero everywhere (no umbilical couples the base) has no peak.
    let text = |what: &str, p: Option<(f64, f64)>| match p {
        Some((f, v)) if v > 0.0 => {
            format!("{what} {} dB at {f:.4} Hz", db_text(Some(v)).trim())
        }
        _ => format!("{what}: no transmission"),
    };
    if let Ok(open_cl) = open_cl {
        parts.push(text(
            "open loop",
            peak(&SiteResponse::new(&open_cl, &sites), &a.open),
        ));
    }
    parts.push(text(
        "closed loop",
        peak(&SiteResponse::new(&closed_cl, &sites), &worst),
    ));
    let _ = writeln!(out, "peaks (worst site): {}", parts.join("; "));
    let (hz, excess) = worst_excess(&a.grid, &worst);
    if excess.is_finite() {
        let _ = writeln!(
            out,
            "nominal margin to the goal, 0.01-10 Hz: {:.1} dB (closest at {hz:.4} Hz)",
            -excess
        );
    }
    let _ = writeln!(out, "{}", verdict_line(a));
    out
}
