//! The summary `glimit report`, `simulate` and `freq` print (and write as `summary.txt`),
//! rendered from the library's [`Report`]: nothing here decides a verdict.

use std::fmt::Write as _;

use glimit::analysis::modes::Mode;
use glimit::analysis::report::{CaseOutcome, CaseVerdict, Report, Settling, Stage};
use glimit::analysis::robust::AssessStage;

use crate::cli::format::number;
use crate::report::noise::{residual_summary, sampled_summary};
use crate::robust;

/// What the progress bar says while `stage` of `parts` runs.
pub fn stage_text(stage: Stage) -> String {
    match stage {
        Stage::Design => String::from("controller design over the declared uncertainty set"),
        Stage::Modes => String::from("the open-loop modes"),
        Stage::Case(c) => format!("case {}: linear and nonlinear simulation", c.number()),
        Stage::Robustness(s) => String::from(match s {
            AssessStage::Nominal => "robustness: the nominal closed loop",
            AssessStage::Mu => "robustness: mu over the set",
            AssessStage::Vertices => "robustness: every vertex of the set",
            AssessStage::MonteCarlo => "robustness: the Monte Carlo",
            AssessStage::Margins => "robustness: transmissibility, travel and margins",
        }),
        Stage::Residual => String::from("residual acceleration"),
        Stage::RateSearch => String::from("the slowest robust rate over the set"),
        Stage::Sampled => String::from("the sampled loop"),
    }
}

/// The summary, from its first line (`NAME (FILE) -> DIR`) to the sampled loop's; the line
/// of files written follows it.
pub fn summary(report: &Report, file: &str, dir: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{} ({file}) -> {dir}", report.name);
    let _ = writeln!(out, "{}", robust::controller_lines(&report.controller));
    if let Some(modes) = &report.modes {
        modes_lines(&mut out, modes);
    }
    for c in &report.cases {
        out.push_str(&case_line(c));
    }
    if let Some(r) = &report.robustness {
        out.push_str(&robust::summary(r));
    }
    if let Some(r) = &report.residual {
        out.push_str(&residual_summary(r));
    }
    if let Some(s) = &report.sampled {
        out.push_str(&sampled_summary(s));
    }
    out
}

/// `real, tau = 2.0000 s`, `real, UNSTABLE, doubling time 0.5000 s`, or `real`.
pub fn real_mode_note(m: &Mode) -> String {
    match (m.time_constant(), m.doubling_time()) {
        (Some(tau), _) => format!("real, tau = {} s", number(tau, 4)),
        (_, Some(t2)) => format!("real, UNSTABLE, doubling time {} s", number(t2, 4)),
        _ => String::from("real"),
    }
}

fn modes_lines(out: &mut String, modes: &[Mode]) {
    let _ = writeln!(out, "open-loop modes:");
    for (i, m) in modes.iter().enumerate() {
        let what = match m {
            Mode::Oscillatory {
                frequency_hz,
                damping_ratio,
                ..
            } => format!("{} Hz, zeta {damping_ratio:.4}", number(*frequency_hz, 4)),
            Mode::Rigid { .. } => String::from("0.0000 Hz, zeta rigid"),
            Mode::Real { .. } => real_mode_note(m),
        };
        let _ = writeln!(out, "  {}: {what}", i + 1);
    }
}

/// `case N: linear vs nonlinear, ... (caseN.csv, caseN.svg, caseN.png)[; settles ...]`.
fn case_line(c: &CaseOutcome) -> String {
    let n = c.case().number();
    let verdict = match c.verdict {
        CaseVerdict::Diverged { at, model } => {
            format!("diverged at t = {at:.2} s ({} model)", model.name())
        }
        CaseVerdict::Compared { worst_relative } => {
            format!("worst relative difference {worst_relative:.2e}")
        }
        CaseVerdict::NoFiniteDifference => String::from("no finite difference"),
    };
    let mut line =
        format!("case {n}: linear vs nonlinear, {verdict} (case{n}.csv, case{n}.svg, case{n}.png)");
    match c.settling {
        Some(Settling::Settles { seconds }) => {
            let _ = write!(line, "; settles (2%) in {seconds:.1} s");
        }
        Some(Settling::DoesNotSettle) => line.push_str("; does not settle within the run"),
        None => {}
    }
    line.push('\n');
    line
}
