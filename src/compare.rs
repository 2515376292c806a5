//! `glimit design --reference` as text: the fixed-structure design and the model-based
//! reference side by side, and what limits the margin, all read from the library's
//! [`Comparison`].

use crate::cli::format::length_text;
use glimit::analysis::robust::Verdict;
use glimit::analysis::robust::design::Constraint;
use glimit::analysis::robust::design::compare::{Comparison, Limit, Row, STRUCTURE_TOLERANCE_DB};

/// The comparison's lines.
pub fn lines(c: &Comparison) -> Vec<String> {
    let d = &c.design;
    let w = &d.weights;
    let mut out = vec![
        format!(
            "model-based reference: weighted H2 of the whole plant (goal shape, travel, effort, unmodelled dynamics, delay and actuator lag, the set's uncertainty channels), order {} reduced from {} by balanced truncation",
            d.order(),
            d.synthesis.controller.order()
        ),
        format!(
            "  {} syntheses, {} within the screen's limits; taken ({}): travel weight {:.3}, noise {:.2} micro-m and {:.2} micro-g, uncertainty channels {}",
            d.candidates,
            d.feasible,
            if d.feasible > 0 {
                "the best nominal margin among them"
            } else {
                "none within the limits, the nearest to them"
            },
            w.travel,
            w.position_noise * 1e6,
            w.accel_noise / glimit::analysis::robust::design::reference::MICRO_G,
            w.robustness
        ),
    ];
    // The table: (name, fixed structure's cell, reference's cell), the first column as wide
    // as its longest cell and two spaces.
    let mut cells: Vec<(&str, String, String)> =
        vec![("", "fixed structure".into(), "model-based reference".into())];
    let mut row = |name: &'static str, f: &dyn Fn(&Row) -> String| {
        cells.push((name, f(&c.fixed), f(&c.reference)));
    };
    row("order (states)", &|r| r.order.to_string());
    row("admissible (robust, constraints)", &|r| {
        String::from(if r.admissible() { "yes" } else { "no" })
    });
    row("verdict", &|r| verdict_word(&r.verdict).into());
    row("smallest margin, every plant", &|r| dbs(r.margin_db));
    row("nominal margin", &|r| dbs(r.nominal_margin_db));
    row("mu's peak upper bound", &|r| {
        r.assessment
            .mu
            .as_ref()
            .map_or(String::from("none (unstable)"), |m| {
                format!("{:.3}", m.peak_upper)
            })
    });
    for (name, constraint) in [
        ("travel, worst plant", Constraint::Travel),
        ("delay margin, every actuator", Constraint::DelayMargin),
        ("sampled loop, largest modulus", Constraint::Sampled),
        ("unmodelled dynamics bound", Constraint::Unmodelled),
    ] {
        row(name, &|r| bound_cell(r, constraint));
    }
    let width = cells.iter().map(|(_, f, _)| f.len()).max().unwrap_or(0) + 2;
    for (name, fixed, reference) in cells {
        out.push(format!("  {name:<34}{fixed:<width$}{reference}"));
    }
    out.push(format!("finding: {}", limit_text(&c.limit())));
    out
}

fn dbs(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2} dB")
    } else {
        String::from("none (unbounded)")
    }
}

fn verdict_word(v: &Verdict) -> &'static str {
    match v {
        Verdict::MeetsRobustly { .. } => "meets robustly",
        Verdict::MeetsNominally { .. } => "meets nominally",
        Verdict::Misses { .. } => "misses",
        Verdict::MissesConstraint { .. } => "misses a constraint",
    }
}

fn bound_cell(r: &Row, constraint: Constraint) -> String {
    let Some(b) = r.bound(constraint) else {
        return String::from("not checked");
    };
    let flag = if b.violated() {
        // A value that rounds to its limit still says by how much it breaks it.
        format!(
            " VIOLATED by {:.1} %",
            100.0 * (b.value / b.limit - 1.0).abs()
        )
    } else {
        String::new()
    };
    match constraint {
        Constraint::Travel => format!(
            "{} (limit {}){flag}",
            length_text(b.value),
            length_text(b.limit)
        ),
        Constraint::DelayMargin if b.at_search_end() => format!(
            "{:.2} ms or more (search end; at least {:.2})",
            b.value * 1e3,
            b.limit * 1e3
        ),
        Constraint::DelayMargin => format!(
            "{:.2} ms (at least {:.2}){flag}",
            b.value * 1e3,
            b.limit * 1e3
        ),
        Constraint::Sampled => format!("{:.7}{flag}", b.value),
        _ => format!("{:.3} (below {:.0}){flag}", b.value, b.limit),
    }
}

fn limit_text(l: &Limit) -> String {
    match *l {
        Limit::Structure { by_db } if by_db.is_infinite() => String::from(
            "the structure limits the margin: the fixed structure misses a constraint or robust stability, the model-based reference meets them all",
        ),
        Limit::Structure { by_db } => format!(
            "the structure limits the margin: the model-based reference, under the same constraints, reaches {by_db:.2} dB more"
        ),
        Limit::ReferenceNoBetter { by_db } => format!(
            "the model-based reference does no better under the same constraints (the fixed structure's margin is {by_db:.2} dB above it; within {STRUCTURE_TOLERANCE_DB} dB counts as equal): no sign that the four-gain structure is what limits the margin (the reference minimises the goal's weighted mean square, so it bounds nothing)"
        ),
        Limit::Inconclusive { violated: None } => String::from(
            "inconclusive: the model-based reference is not robustly stable over the set, so it says nothing about the structure",
        ),
        Limit::Inconclusive { violated: Some(c) } => format!(
            "inconclusive: the model-based reference misses the {} constraint, so it says nothing about the structure",
            c.name()
        ),
    }
}
