//! `report.json`: the [`Report`]'s conclusions with their evidence (not its curves, which
//! are the CSV files). Keys are documented in `docs/analysis.md`; a non-finite figure is
//! `null` (JSON has no infinity), and "none" is always `null`.

use alloc::string::ToString;
use alloc::vec::Vec;

use serde_json::{Value, json};

use super::{
    CaseVerdict, Chosen, Judgement, Peak, Report, RobustStability, Robustness, SampledLoop,
    Settling, Warning,
};
use crate::analysis::modes::Mode;
use crate::analysis::robust::design::Bound;
use crate::analysis::robust::{Design, Points, Verdict};
use crate::analysis::stability::Stability;
use crate::spec::GainSource;

/// The axes' names.
const AXES: [&str; 3] = ["x", "y", "z"];

/// A figure, `null` when it is not finite.
fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn opt(x: Option<f64>) -> Value {
    x.map_or(Value::Null, num)
}

fn stability(s: &Stability) -> Value {
    json!({ "verdict": s.name(), "abscissa": num(s.abscissa()) })
}

fn controller(c: &Chosen) -> Value {
    let g = &c.gains;
    let source = match &c.source {
        None => Value::Null,
        Some(GainSource::Designed) => json!("designed"),
        Some(GainSource::Spec) => json!("spec"),
        Some(GainSource::Overridden(keys)) => json!({ "overridden": keys }),
    };
    json!({
        "position_hz": num(g.position_hz),
        "acceleration_hz": num(g.acceleration_hz),
        "leak_hz": num(g.leak_hz),
        "cancellation": num(g.cancellation),
        "source": source,
        "design": c.design.as_ref().map_or(Value::Null, design),
        "constraints": bounds(&c.constraints),
    })
}

fn warning(w: &Warning) -> Value {
    let kind = match w {
        Warning::UnusedParameter { .. } => "unused_parameter",
        Warning::NegativeUmbilical { .. } => "negative_umbilical",
        Warning::IllConditioned { .. } => "ill_conditioned",
        Warning::Unreached(_) => "unreached",
        Warning::AzimuthUnit { .. } => "azimuth_unit",
        Warning::UnstableOpenLoop { .. } => "unstable_open_loop",
    };
    json!({ "kind": kind, "message": w.to_string() })
}

fn mode(m: &Mode) -> Value {
    match *m {
        Mode::Oscillatory {
            frequency_hz,
            damping_ratio,
            eigenvalue,
        } => json!({
            "kind": "oscillatory",
            "frequency_hz": num(frequency_hz),
            "damping_ratio": num(damping_ratio),
            "eigenvalue": [num(eigenvalue.re), num(eigenvalue.im)],
        }),
        Mode::Real { eigenvalue } => json!({ "kind": "real", "eigenvalue": num(eigenvalue) }),
        Mode::Rigid { multiplicity } => json!({ "kind": "rigid", "multiplicity": multiplicity }),
    }
}

fn verdict(v: &Verdict) -> Value {
    match *v {
        Verdict::MeetsRobustly { margin_db } => {
            json!({ "kind": "meets_robustly", "margin_db": num(margin_db) })
        }
        Verdict::MeetsNominally { hz, by_db } => {
            json!({ "kind": "meets_nominally", "hz": num(hz), "by_db": num(by_db) })
        }
        Verdict::Misses { hz, by_db } => {
            json!({ "kind": "misses", "hz": num(hz), "by_db": num(by_db) })
        }
        Verdict::MissesConstraint {
            constraint,
            value,
            limit,
        } => json!({
            "kind": "misses_constraint",
            "constraint": constraint.key(),
            "value": num(value),
            "limit": num(limit),
        }),
    }
}

fn bounds(list: &[Bound]) -> Vec<Value> {
    crate::export::bounds_value(list)
}

fn design(d: &Design) -> Value {
    let bounds = bounds(&d.constraints);
    json!({
        "margin_db": num(d.margin_db),
        "nominal_margin_db": num(d.nominal_margin_db),
        "plants_checked": d.checked,
        "constraints": bounds,
        "active_bounds": d.active_bounds,
        "evaluations": d.evaluations,
        "capped": d.capped,
        "rounds": d.rounds,
    })
}

fn peak(p: &Peak) -> Value {
    match *p {
        Peak::At { hz, value } => json!({ "hz": num(hz), "value": num(value) }),
        Peak::NoTransmission => Value::Null,
    }
}

fn judgement(j: Judgement) -> Value {
    match j {
        Judgement::NotAvailable => Value::Null,
        j => json!(j.name()),
    }
}

fn robustness(r: &Robustness) -> Value {
    let a = &r.assessment;
    let ranges = &a.set.ranges;
    let sweep = |s: &crate::analysis::robust::Sweep| {
        json!({
            "count": s.count,
            "stable": s.stable,
            "worst_abscissa": num(s.worst_abscissa),
            "seed": match s.points { Points::MonteCarlo { seed } => json!(seed), Points::Vertices => Value::Null },
        })
    };
    json!({
        "set": {
            "parameters": a.set.len(),
            "stiffness": ranges.stiffness,
            "damping": ranges.damping,
            "actuator_gain": ranges.actuator_gain,
            "mass": ranges.mass,
            "cm_offset": num(ranges.cm_offset),
            "travel_limit": num(ranges.travel_limit),
        },
        "nominal": stability(&a.nominal_stability),
        "open_loop": stability(&a.open_stability),
        "mu": a.mu.as_ref().map(|m| json!({
            "peak_upper": num(m.peak_upper),
            "peak_lower": num(m.peak_lower),
            "peak_hz": num(m.peak_hz),
            "margin": num(m.margin()),
        })),
        "vertices": a.vertices.as_ref().map(sweep),
        "monte_carlo": sweep(&a.monte_carlo),
        "robust_stability": match &r.robust {
            RobustStability::Robust => json!({ "robust": true }),
            RobustStability::NotRobust { at } => json!({
                "robust": false,
                "destabilising": at.as_ref().map(|(values, re)| json!({
                    "at": a.set.describe(values),
                    "abscissa": num(*re),
                })),
            }),
        },
        "margins": crate::export::margins_value(&a.margins),
        "travel": match &r.travel {
            Ok(t) => json!({
                "limit_m": num(t.limit),
                "bias_m": num(t.bias),
                "bias_axis": AXES[t.bias_axis.min(2)],
                "bias_at_s": num(t.bias_at),
                "bias_within": t.bias_within,
                "base_m": num(t.base),
                "base_within": t.base_within,
            }),
            Err(e) => json!({ "error": e.to_string() }),
        },
        "transmissibility": r.decades.iter().map(|d| json!({
            "hz": num(d.hz),
            "goal_db": num(d.goal_db),
            "nominal": opt(d.nominal),
            "nominal_judgement": judgement(d.nominal_judgement),
            "envelope": opt(d.envelope),
            "envelope_judgement": judgement(d.envelope_judgement),
            "open": opt(d.open),
        })).collect::<Vec<_>>(),
        "open_peak": peak(&r.open_peak),
        "closed_peak": peak(&r.closed_peak),
        "nominal_margin": r.nominal_margin.as_ref().map(|m| json!({ "hz": num(m.hz), "margin_db": num(m.margin_db), "site": m.site, "base_direction": m.direction })),
        "verdict": verdict(&r.verdict),
    })
}

fn residual(r: &super::ResidualAcceleration) -> Value {
    match &r.result {
        Err(e) => json!({ "error": e.to_string() }),
        Ok(res) => {
            let v = res.verdict();
            json!({
                "custom_requirement": r.custom,
                "verdict": v.map(|v| json!({
                    "meets": v.meets,
                    "margin_db": num(v.margin_db),
                    "band_hz": num(v.band.centre_hz),
                    "site": res.sites[v.site].site.name,
                    "axis": AXES[v.axis.min(2)],
                    "rms": num(v.rms),
                    "limit": num(v.limit),
                    "dominant": v.dominant.name(),
                    "dominant_share": num(v.dominant_share),
                })),
                "bias_travel_m": num(res.bias_travel),
                "bias_within": r.bias_within(),
            })
        }
    }
}

fn sampled(s: &SampledLoop) -> Value {
    let cfg = &s.sampling;
    json!({
        "sample_hz": num(cfg.sample_hz),
        "delay_samples": cfg.delay_samples,
        "actuator_hz": cfg.actuator_hz.map_or(Value::Null, num),
        "prewarp_hz": cfg.prewarp_hz.map_or(Value::Null, num),
        "stability": match &s.stability {
            Ok(st) => json!({
                "stable": st.stable(),
                "max_modulus": num(st.max_modulus),
                "resolved": s.stability_resolved(),
            }),
            Err(e) => json!({ "error": e.to_string() }),
        },
        "comparison": match &s.comparison {
            Some(Ok(c)) => json!({
                "worst_below_tenth_db": num(c.worst_below_tenth.0),
                "at_hz": num(c.worst_below_tenth.1),
            }),
            Some(Err(e)) => json!({ "error": e.to_string() }),
            None => Value::Null,
        },
        "rate_search": match &s.rate {
            Some(Ok(r)) => json!({
                "stable_hz": num(r.stable_hz),
                "unstable_hz": r.unstable_hz.map_or(Value::Null, num),
                "nominal_hz": num(r.nominal_hz),
                "plants": r.plants,
                "resolved": s.rate_resolved(),
            }),
            Some(Err(e)) => json!({ "error": e.to_string() }),
            None => match s.skipped {
                Some(super::RateSkip::NominalUnstable) => json!({ "skipped": "nominal_unstable" }),
                Some(super::RateSkip::UnstableVertices { unstable, count }) => {
                    json!({ "skipped": "unstable_vertices", "unstable": unstable, "count": count })
                }
                None => Value::Null,
            },
        },
    })
}

impl Report {
    /// `report.json`: the conclusions, each with its evidence.
    pub fn to_json(&self) -> Value {
        let cases: Vec<Value> = self
            .cases
            .iter()
            .map(|c| {
                let verdict = match c.verdict {
                    CaseVerdict::Compared { worst_relative } => {
                        json!({ "kind": "compared", "worst_relative": num(worst_relative) })
                    }
                    CaseVerdict::Diverged { at, model } => {
                        json!({ "kind": "diverged", "at_s": num(at), "model": model.name() })
                    }
                    CaseVerdict::NoFiniteDifference => json!({ "kind": "no_finite_difference" }),
                };
                json!({
                    "case": c.case().number(),
                    "verdict": verdict,
                    "settling": match c.settling {
                        None => Value::Null,
                        Some(Settling::Settles { seconds }) => json!({ "settles": true, "seconds": num(seconds) }),
                        Some(Settling::DoesNotSettle) => json!({ "settles": false }),
                    },
                })
            })
            .collect();
        json!({
            "spec": self.name,
            "draws": self.options.draws,
            "seed": self.options.seed,
            "controller": controller(&self.controller),
            "warnings": self.warnings.iter().map(warning).collect::<Vec<_>>(),
            "modes": self.modes.as_ref().map(|m| m.iter().map(mode).collect::<Vec<_>>()),
            "cases": cases,
            "robustness": self.robustness.as_ref().map(robustness),
            "residual": self.residual.as_ref().map(residual),
            "sampled": self.sampled.as_ref().map(sampled),
        })
    }
}
