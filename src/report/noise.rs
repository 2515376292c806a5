//! The residual acceleration and the sampled-data loop of the report
//! ([`ResidualAcceleration`], [`SampledLoop`]) as text and files: their summary lines,
//! `residual.csv`/`.svg`/`.png` and `sampled.csv`/`.svg`/`.png`.
//!
//! Neither part stops the report: a part that cannot be computed (an unstable closed loop,
//! a sample rate too slow to discretize) says why on its line and writes no file.

use std::fmt::Write as _;
use std::path::Path;

use glimit::analysis::freq::db;
use glimit::analysis::noise::{BAND_RANGE, Residual, Source, Verdict};
use glimit::analysis::report::{
    RateSkip, ResidualAcceleration, SAMPLED_LO_HZ, SampledLoop, UNRESOLVED,
};
use glimit::analysis::robust::Points;
use glimit::analysis::robust::travel::MICRO_G;
use glimit::analysis::sampled::Comparison;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::Error;
use super::plot::{self, Curve, Entry, Figure, FreqAxis, FreqPanel, Scale, colour};
use crate::cli::format::{micro_g, modulus_text, short};

/// The axes' names.
const AXES: [&str; 3] = ["x", "y", "z"];

/// The requirement's name in the summary.
fn requirement_name(part: &ResidualAcceleration) -> String {
    if part.custom {
        format!(
            "the [noise] requirement ({} points, {} - {} Hz)",
            part.requirement.points().len(),
            short(part.requirement.points()[0].0),
            short(part.requirement.points()[part.requirement.points().len() - 1].0)
        )
    } else {
        String::from("the ISS requirement")
    }
}

/// The summary lines: the assumed figures, the verdict with the largest contributor, and
/// the bias travel.
pub fn residual_summary(part: &ResidualAcceleration) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "residual acceleration, noise figures (the TM gives none; [noise] overrides): {}",
        part.noise.describe().join("; ")
    );
    let requirement = if part.custom {
        requirement_name(part)
    } else {
        String::from(
            "the ISS requirement, one-third-octave band RMS at most 1.6 micro-g from 0.01 to 0.1 Hz and f x 16 micro-g from 0.1 to 100 Hz",
        )
    };
    let _ = writeln!(
        out,
        "residual acceleration requirement: {requirement}; judged at the centre of mass and every accelerometer, per axis"
    );
    let r = match &part.result {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(out, "residual acceleration: not computed: {e}");
            return out;
        }
    };
    residual_verdict_text(&mut out, part, r);
    let _ = writeln!(
        out,
        "residual accelerometer bias {} micro-g: {:.2} mm of travel at the position sensors ({} the {:.1} mm limit)",
        short(part.noise.accelerometer_bias / MICRO_G),
        r.bias_travel * 1e3,
        if part.bias_within() == Some(true) {
            "within"
        } else {
            "EXCEEDS"
        },
        part.travel_limit * 1e3
    );
    out
}

/// The residual verdict line: the worst band, site and axis against the requirement, and
/// the source with the largest share there.
fn residual_verdict_text(out: &mut String, part: &ResidualAcceleration, r: &Residual) {
    let Some(v) = r.verdict() else {
        let _ = writeln!(
            out,
            "residual acceleration: no band of {} - {} Hz has a requirement; nothing judged",
            short(BAND_RANGE[0]),
            short(BAND_RANGE[1])
        );
        return;
    };
    let site = &r.sites[v.site].site.name;
    let margin = if v.margin_db.is_finite() {
        format!("margin {:.1} dB", v.margin_db)
    } else {
        String::from("margin unbounded: no residual at all")
    };
    let _ = write!(
        out,
        "residual acceleration: {} {} (worst band {} Hz, {site} {}: {} micro-g RMS against {} micro-g, {margin})",
        if v.meets { "MEETS" } else { "EXCEEDS" },
        requirement_name(part),
        short(v.band.centre_hz),
        AXES[v.axis],
        micro_g(v.rms),
        micro_g(v.limit),
    );
    if v.rms > 0.0 {
        let _ = write!(
            out,
            "; largest contributor there: {} ({:.0} % of the band's mean square)",
            v.dominant.name(),
            100.0 * v.dominant_share
        );
    }
    out.push('\n');
}

/// Writes `residual.csv`, `.svg` and `.png` (or removes stale ones when there is no
/// residual).
pub fn write_residual(part: &ResidualAcceleration, dir: &Path, caption: &str) -> Result<(), Error> {
    let Ok(r) = &part.result else {
        for ext in ["csv", "svg", "png"] {
            std::fs::remove_file(dir.join(format!("residual.{ext}"))).ok();
        }
        return Ok(());
    };
    std::fs::write(dir.join("residual.csv"), residual_csv(r))?;
    plot::write(
        &ResidualFigure {
            r,
            name: requirement_name(part),
        },
        dir,
        "residual",
        caption,
    )?;
    Ok(())
}

/// A column name: lower case, spaces and dashes as underscores.
fn column(s: &str) -> String {
    s.replace([' ', '-'], "_")
}

/// `residual.csv`: per band, the requirement and, per site and axis, the total and every
/// source's band RMS.
fn residual_csv(r: &Residual) -> String {
    let mut csv = String::from(
        "band centre (Hz),band lower edge (Hz),band upper edge (Hz),requirement (m/s^2 RMS)",
    );
    for s in &r.sites {
        for axis in AXES {
            let prefix = format!("{}_{axis}", column(&s.site.name));
            let _ = write!(csv, ",{prefix}_total (m/s^2 RMS)");
            for src in Source::ALL {
                let _ = write!(csv, ",{prefix}_{} (m/s^2 RMS)", column(src.name()));
            }
        }
    }
    csv.push('\n');
    let totals: Vec<[Vec<f64>; 3]> = r
        .sites
        .iter()
        .map(|s| std::array::from_fn(|axis| s.total_band_rms(axis)))
        .collect();
    for (b, band) in r.bands.iter().enumerate() {
        let _ = write!(csv, "{},{},{},", band.centre_hz, band.lo_hz, band.hi_hz);
        // No requirement in the band: an empty cell.
        if let Some(limit) = r.limits[b] {
            let _ = write!(csv, "{limit:e}");
        }
        for (s, total) in r.sites.iter().zip(&totals) {
            for (axis, t) in total.iter().enumerate() {
                let _ = write!(csv, ",{:e}", t[b]);
                for src in Source::ALL {
                    let _ = write!(csv, ",{:e}", s.band_rms[src.index()][axis][b]);
                }
            }
        }
        csv.push('\n');
    }
    csv
}

/// Band RMS in dB re 1 micro-g; no value (a gap) for zero.
fn db_micro_g(x: f64) -> f64 {
    if x > 0.0 { db(x / MICRO_G) } else { f64::NAN }
}

/// `residual.svg`: the one-third-octave band RMS at the worst site and axis, per source and
/// in total, against the requirement.
struct ResidualFigure<'a> {
    r: &'a Residual,
    name: String,
}

/// The residual figure's legend: each curve (or `none` for an empty one), the verdict and
/// its margin, and how the sources combine.
fn residual_legend(curves: &[(String, Curve)], verdict: Option<&Verdict>) -> Vec<Entry> {
    let mut entries: Vec<Entry> = curves
        .iter()
        .map(|(label, c)| {
            if c.segments.is_empty() {
                Entry::note(format!("{label}: none"))
            } else {
                Entry::line(label.clone(), c.style)
            }
        })
        .collect();
    entries.push(Entry::note(""));
    if let Some(v) = verdict {
        entries.push(Entry::note(if v.meets { "meets" } else { "exceeds" }));
        if v.margin_db.is_finite() {
            entries.push(Entry::note(format!(
                "margin {:.1} dB at {} Hz",
                v.margin_db,
                short(v.band.centre_hz)
            )));
        }
    }
    entries.push(Entry::note("sources independent:"));
    entries.push(Entry::note("mean squares add"));
    entries
}

impl Figure for ResidualFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, s: Scale) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let r = self.r;
        // The verdict's site and axis (the centre of mass, x, when nothing is judged).
        let (site, axis, verdict) = match r.verdict() {
            Some(v) => (v.site, v.axis, Some(v)),
            None => (0, 0, None),
        };
        let sr = &r.sites[site];
        let centres: Vec<f64> = r.bands.iter().map(|b| b.centre_hz).collect();
        let curve = |values: &[f64], style: ShapeStyle| {
            Curve::new(
                centres
                    .iter()
                    .zip(values)
                    .map(|(f, x)| (*f, db_micro_g(*x))),
                style,
            )
        };
        let limits: Vec<f64> = r.limits.iter().map(|l| l.unwrap_or(f64::NAN)).collect();
        let mut curves = vec![
            (
                "total".to_string(),
                curve(&sr.total_band_rms(axis), colour(0).stroke_width(3)),
            ),
            (self.name.clone(), curve(&limits, BLACK.stroke_width(2))),
        ];
        for (i, src) in Source::ALL.iter().enumerate() {
            curves.push((
                src.name().to_string(),
                curve(
                    &sr.band_rms[src.index()][axis],
                    colour(2 + i).stroke_width(2),
                ),
            ));
        }
        let drawn: Vec<Curve> = curves.iter().map(|(_, c)| c.clone()).collect();
        let entries = residual_legend(&curves, verdict.as_ref());
        let panel = FreqPanel {
            curves: &drawn,
            hz: (BAND_RANGE[0], BAND_RANGE[1]),
            axis: FreqAxis::Db { floor: -120.0 },
            y_desc: "band RMS (dB re 1 µg)",
            x_desc: Some("one-third-octave band centre (Hz)"),
        };
        let title = format!(
            "residual acceleration at {}, axis {} (the worst site and axis): one-third-octave band RMS",
            sr.site.name, AXES[axis]
        );
        plot::freq_figure(root, &title, 300, &panel, &entries, s)
    }
}

/// How the loop is sampled, in words.
fn setup(part: &SampledLoop) -> String {
    let s = &part.sampling;
    format!(
        "{} Hz, {} sample{} of delay, actuator lag {}, Tustin prewarped at {} Hz",
        short(s.sample_hz),
        s.delay_samples,
        if s.delay_samples == 1 { "" } else { "s" },
        s.actuator_hz
            .map_or(String::from("none"), |f| format!("{} Hz", short(f))),
        short(s.prewarp_hz.unwrap_or(f64::NAN)),
    )
}

/// The summary line.
pub fn sampled_summary(part: &SampledLoop) -> String {
    let mut out = format!("sampled loop: {}: ", setup(part));
    sampled_stability_text(&mut out, part);
    sampled_comparison_text(&mut out, part);
    rate_search_text(&mut out, part);
    if let Some(why) = &part.skipped {
        let why = match why {
            RateSkip::NominalUnstable => {
                String::from("the continuous nominal closed loop is unstable")
            }
            RateSkip::UnstableVertices { unstable, count } => format!(
                "{unstable} of the {count} vertices are unstable in continuous time, which sampling faster only approaches"
            ),
        };
        let _ = write!(out, "; slowest robust rate not searched: {why}");
    }
    out.push('\n');
    out
}

/// The sampled loop's stability at `[control]` `sample_hz`, and whether it is resolved.
fn sampled_stability_text(out: &mut String, part: &SampledLoop) {
    match &part.stability {
        Err(e) => {
            let _ = write!(out, "not computed: {e}");
        }
        Ok(st) => {
            let _ = write!(
                out,
                "{} (largest |z| {})",
                if st.stable() { "STABLE" } else { "UNSTABLE" },
                modulus_text(st.max_modulus)
            );
            if part.stability_resolved() == Some(false) {
                let _ = write!(
                    out,
                    " (within {UNRESOLVED:e} of the unit circle, the eigenvalues' rounding at this rate: the verdict is not resolved)"
                );
            }
        }
    }
}

/// How far the sampled loop is from the continuous one below fs/10.
fn sampled_comparison_text(out: &mut String, part: &SampledLoop) {
    match &part.comparison {
        Some(Ok(c)) => {
            let (diff, hz) = c.worst_below_tenth;
            if hz.is_nan() {
                let _ = write!(
                    out,
                    "; no frequency of the comparison lies below fs/10 = {} Hz",
                    short(0.1 * part.sampling.sample_hz)
                );
            } else {
                let _ = write!(
                    out,
                    "; within {diff:.2} dB of the continuous loop below fs/10 = {} Hz (largest difference at {} Hz)",
                    short(0.1 * part.sampling.sample_hz),
                    short(hz)
                );
            }
        }
        Some(Err(e)) => {
            let _ = write!(out, "; no comparison with the continuous loop: {e}");
        }
        None => {}
    }
}

/// The slowest robust rate the search found, or why it found none.
fn rate_search_text(out: &mut String, part: &SampledLoop) {
    match &part.rate {
        Some(Ok(r)) => {
            let over = match r.points {
                Points::Vertices => {
                    format!("over the nominal plant and {} vertices", r.plants - 1)
                }
                Points::MonteCarlo { seed } => format!(
                    "over the nominal plant and {} Monte Carlo draws, seed {seed:#x}",
                    r.plants - 1
                ),
            };
            // The answer's margin, when rounding could have decided it.
            let (worst, _) = &r.stable_worst;
            let unresolved = if part.rate_resolved() == Some(false) {
                format!(
                    "; largest |z| there {}, within {UNRESOLVED:e} of the unit circle: not resolved",
                    modulus_text(*worst)
                )
            } else {
                String::new()
            };
            match r.unstable_hz {
                Some(lo) => {
                    let _ = write!(
                        out,
                        "; slowest robust rate {} Hz ({over}; unstable at {} Hz; the nominal plant alone {} Hz{unresolved})",
                        short(r.stable_hz),
                        short(lo),
                        short(r.nominal_hz)
                    );
                }
                None => {
                    let _ = write!(
                        out,
                        "; robustly stable at every rate searched, down to {} Hz ({over}{unresolved})",
                        short(r.stable_hz)
                    );
                }
            }
        }
        Some(Err(e)) => {
            let _ = write!(
                out,
                "; slowest robust rate not found in {} - {} Hz: {e}",
                short(part.range[0]),
                short(part.range[1])
            );
        }
        None => {}
    }
}

/// Writes `sampled.csv`, `.svg` and `.png` (or removes stale ones when the comparison
/// was not made).
pub fn write_sampled(part: &SampledLoop, dir: &Path, caption: &str) -> Result<(), Error> {
    let Some(Ok(c)) = &part.comparison else {
        for ext in ["csv", "svg", "png"] {
            std::fs::remove_file(dir.join(format!("sampled.{ext}"))).ok();
        }
        return Ok(());
    };
    std::fs::write(dir.join("sampled.csv"), sampled_csv(c))?;
    plot::write(
        &SampledFigure {
            c,
            setup: setup(part),
            sample_hz: part.sampling.sample_hz,
        },
        dir,
        "sampled",
        caption,
    )?;
    Ok(())
}

/// The largest over sites of each row.
fn worst(rows: &[Vec<f64>]) -> Vec<f64> {
    rows.iter()
        .map(|r| r.iter().copied().fold(0.0, f64::max))
        .collect()
}

/// `sampled.csv`: per frequency, the worst-site continuous and discrete transmissibility and
/// their difference.
fn sampled_csv(c: &Comparison) -> String {
    let mut csv = String::from(
        "f (Hz),continuous_worst (1),continuous_worst (dB),discrete_worst (1),discrete_worst (dB),discrete_minus_continuous (dB)\n",
    );
    let (cw, dw) = (worst(&c.continuous), worst(&c.discrete));
    for ((f, x), y) in c.grid.iter().zip(&cw).zip(&dw) {
        let _ = writeln!(
            csv,
            "{f},{x:e},{:.4},{y:e},{:.4},{:.4}",
            super::db_floored(*x),
            super::db_floored(*y),
            super::db_floored(*y) - super::db_floored(*x)
        );
    }
    csv
}

/// `sampled.svg`: the continuous and the discrete loop's transmissibility, worst site, up
/// to Nyquist.
struct SampledFigure<'a> {
    c: &'a Comparison,
    setup: String,
    sample_hz: f64,
}

impl Figure for SampledFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, s: Scale) -> Result<(), Error>
    where
        DB::ErrorType: 'static,
    {
        let to_db = |v: &[f64]| -> Vec<(f64, f64)> {
            self.c
                .grid
                .iter()
                .zip(v)
                .map(|(f, x)| (*f, super::db_floored(*x)))
                .collect()
        };
        let continuous = Curve::new(to_db(&worst(&self.c.continuous)), colour(3).stroke_width(3));
        let discrete = Curve::new(to_db(&worst(&self.c.discrete)), colour(0).stroke_width(2));
        let nyquist = 0.5 * self.sample_hz;
        let lo = SAMPLED_LO_HZ.min(0.5 * nyquist);
        let (diff, at) = self.c.worst_below_tenth;
        let mut entries = vec![
            Entry::line("continuous loop", continuous.style),
            Entry::line("sampled loop", discrete.style),
            Entry::note(""),
        ];
        for part in self.setup.split(", ") {
            entries.push(Entry::note(part.to_string()));
        }
        entries.push(Entry::note(""));
        entries.push(Entry::note(format!(
            "below fs/10 = {} Hz:",
            short(0.1 * self.sample_hz)
        )));
        if at.is_nan() {
            entries.push(Entry::note("no frequency compared"));
        } else {
            entries.push(Entry::note(format!(
                "within {diff:.2} dB (at {} Hz)",
                short(at)
            )));
        }
        entries.push(Entry::note(format!("Nyquist {} Hz", short(nyquist))));
        let panel = FreqPanel {
            curves: &[continuous, discrete],
            hz: (lo, nyquist),
            axis: FreqAxis::Db {
                floor: super::FLOOR_DB,
            },
            y_desc: "largest singular value of T (dB)",
            x_desc: Some("frequency (Hz)"),
        };
        plot::freq_figure(
            root,
            "sampled loop: transmissibility, worst of the centre of mass and the accelerometers, up to Nyquist",
            300,
            &panel,
            &entries,
            s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers_keep_three_significant_digits() {
        assert_eq!(short(0.1), "0.1");
        assert_eq!(short(0.12589254), "0.126");
        assert_eq!(short(2000.0), "2000");
        assert_eq!(short(86.23), "86.2");
        assert_eq!(short(1.0), "1");
        assert_eq!(short(2.5e-7), "2.50e-7");
        assert_eq!(short(1e9), "1.00e9");
        assert_eq!(micro_g(0.43 * MICRO_G), "0.43");
        assert_eq!(micro_g(3.1e-10), "3.16e-5");
        assert_eq!(modulus_text(0.999_995_27), "0.99999527");
        assert_eq!(modulus_text(1.0 - 3.2e-12), "1 - 3.20e-12");
        assert_eq!(modulus_text(2.81), "2.81000000");
        assert_eq!(modulus_text(1234.0), "1.234e3");
    }
}
