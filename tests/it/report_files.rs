//! The files `glimit report` writes on the reference spec: every plot as SVG and PNG, small
//! enough to publish, with legends, residual panels and clean tick labels; every CSV with a
//! unit in each header and the columns it promises.

use crate::common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::cli::{PLOTS, run};
use glimit::analysis::cases::Case;

/// The report of `specs/glimit.toml`, written once for all the tests of this file, and what
/// it printed.
fn report_and_summary() -> &'static (PathBuf, String) {
    static DIR: OnceLock<(PathBuf, String)> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("glimit-report-files-{}", std::process::id()));
        let out = dir.to_str().unwrap();
        let stdout = run(&[
            "report",
            "specs/glimit.toml",
            "--draws",
            "200",
            "--out",
            out,
        ]);
        (dir, stdout)
    })
}

/// The report's directory.
fn report() -> &'static Path {
    &report_and_summary().0
}

fn read(name: &str) -> String {
    std::fs::read_to_string(report().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The `width` and `height` attributes of an SVG's root element.
fn svg_size(svg: &str) -> (u32, u32) {
    let head = &svg[..svg.find('>').unwrap()];
    let attr = |name: &str| -> u32 {
        let start = head.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        head[start..].split('"').next().unwrap().parse().unwrap()
    };
    (attr("width"), attr("height"))
}

/// The text of every `<text>` element of an SVG.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let body = &t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()];
            body.trim().to_string()
        })
        .collect()
}

#[test]
#[ignore = "slow tier (a full report of the reference spec, shared by this module): cargo test --workspace -- --ignored"]
fn every_plot_is_an_svg_under_300_kb_with_a_png_of_its_size_beside_it() {
    for stem in PLOTS {
        let svg_path = report().join(format!("{stem}.svg"));
        let bytes = std::fs::metadata(&svg_path).unwrap().len();
        assert!(bytes < 300_000, "{stem}.svg: {bytes} bytes");
        let svg = read(&format!("{stem}.svg"));
        let (w, h) = svg_size(&svg);
        let png = std::fs::read(report().join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is not a PNG");
        // IHDR: width and height, big-endian, at bytes 16..24.
        let dim = |k: usize| u32::from_be_bytes(png[k..k + 4].try_into().unwrap());
        assert_eq!((dim(16), dim(20)), (w, h), "{stem}.png");
        // Not a blank image: a PNG of a white page compresses to a few kilobytes.
        assert!(png.len() > 20_000, "{stem}.png: {} bytes", png.len());
    }
}

#[test]
#[ignore = "slow tier (a full report of the reference spec, shared by this module): cargo test --workspace -- --ignored"]
fn tick_labels_never_read_minus_zero() {
    for stem in PLOTS {
        for t in svg_texts(&read(&format!("{stem}.svg"))) {
            let minus_zero = t.starts_with('-') && t[1..].chars().all(|c| c == '0' || c == '.');
            assert!(!minus_zero, "{stem}.svg has the label `{t}`");
        }
    }
}

#[test]
#[ignore = "slow tier (a full report of the reference spec, shared by this module): cargo test --workspace -- --ignored"]
fn case_plots_have_both_models_in_the_legend_and_residual_panels() {
    for n in 1..=3 {
        let texts = svg_texts(&read(&format!("case{n}.svg")));
        let has = |s: &str| texts.iter().any(|t| t.contains(s));
        assert!(
            has("linear model (colour):") && has("nonlinear model:"),
            "case{n}"
        );
        assert!(
            has("a_3z") && has("dP_1x"),
            "case{n}: an output's legend entry"
        );
        let residual_axes = texts
            .iter()
            .filter(|t| t.starts_with("nonlinear − linear ("))
            .count();
        assert_eq!(
            residual_axes, 2,
            "case{n}: one residual panel per sensor group"
        );
    }
    // Case 3's accelerometers at t = 0 reach 2000 times the rest: that axis is clipped, and
    // says so.
    let texts = svg_texts(&read("case3.svg"));
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("accelerometers a (") && t.ends_with("axis clipped")),
        "{texts:?}"
    );
    // Case 2 (a steady sine) is not.
    assert!(
        !svg_texts(&read("case2.svg"))
            .iter()
            .any(|t| t.contains("clipped"))
    );
}

/// The header and the rows of a CSV, each cell by header.
fn csv(name: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let text = read(name);
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "{name}: row {k}");
    }
    (header, rows)
}

/// Every header cell is `name (unit)`.
fn assert_units(name: &str, header: &[String]) {
    for h in header {
        let open = h
            .find(" (")
            .unwrap_or_else(|| panic!("{name}: `{h}` has no unit"));
        assert!(h.ends_with(')') && open > 0, "{name}: `{h}`");
    }
}

#[test]
#[ignore = "slow tier (a full report of the reference spec, shared by this module): cargo test --workspace -- --ignored"]
fn case_csvs_have_units_and_every_time_step() {
    for case in [Case::DirectForce, Case::BaseSine, Case::InitialDisplacement] {
        let name = format!("case{}.csv", case.number());
        let (header, rows) = csv(&name);
        assert_units(&name, &header);
        assert_eq!(header[0], "t (s)");
        assert_eq!(header[1], "linear_dP_1x (m)");
        assert!(header.contains(&"truth_a_3z (m/s^2)".to_string()), "{name}");
        // 1 + 2 x 4N columns, one row per step of the case's timing.
        assert_eq!(header.len(), 1 + 2 * 12, "{name}");
        let (duration, step) = case.timing();
        assert_eq!(rows.len(), (duration / step).round() as usize + 1, "{name}");
        let last: f64 = rows.last().unwrap()[0].parse().unwrap();
        assert!((last - duration).abs() < 1e-9, "{name}: ends at {last}");
        for r in rows.iter().step_by(97) {
            for cell in r {
                assert!(cell.parse::<f64>().unwrap().is_finite(), "{name}: `{cell}`");
            }
        }
    }
}

#[test]
#[ignore = "slow tier (a full report of the reference spec, shared by this module): cargo test --workspace -- --ignored"]
fn transmissibility_csv_has_db_and_phase_beside_the_magnitude() {
    let (header, rows) = csv("transmissibility.csv");
    assert_units("transmissibility.csv", &header);
    let col: HashMap<&str, usize> = header
        .iter()
        .enumerate()
        .map(|(k, h)| (h.as_str(), k))
        .collect();
    for c in [
        "nominal_worst",
        "envelope",
        "goal",
        "nominal_cm_Txx",
        "nominal_cm_Tzz",
    ] {
        assert!(col.contains_key(format!("{c} (1)").as_str()), "{c}");
        assert!(col.contains_key(format!("{c} (dB)").as_str()), "{c}");
    }
    for axis in ["xx", "yy", "zz"] {
        assert!(col.contains_key(format!("nominal_cm_T{axis} (deg)").as_str()));
    }
    let cell = |r: &[String], c: &str| -> f64 { r[col[c]].parse().unwrap() };
    for r in &rows {
        // The dB column is 20 log10 of the ratio beside it (to its four decimals).
        for c in ["nominal_worst", "nominal_cm_Tyy"] {
            let (lin, db) = (cell(r, &format!("{c} (1)")), cell(r, &format!("{c} (dB)")));
            assert!(
                (20.0 * lin.log10() - db).abs() < 1e-4,
                "{c}: {lin} vs {db} dB"
            );
        }
        // A diagonal entry never exceeds the largest singular value at the same point.
        assert!(
            cell(r, "nominal_cm_Txx (1)") <= cell(r, "nominal_centre_of_mass (1)") * (1.0 + 1e-9)
        );
    }
    // Far below the isolation corner the platform follows the base: |T_zz| -> 1, phase -> 0.
    let first = &rows[0];
    assert_eq!(cell(first, "f (Hz)"), 1e-3);
    assert!(cell(first, "nominal_cm_Tzz (dB)").abs() < 1.0);
    assert!(cell(first, "nominal_cm_Tzz (deg)").abs() < 10.0);
}

#[test]
#[ignore = "slow tier (a full report of the reference spec, shared by this module): cargo test --workspace -- --ignored"]
fn bode_csv_has_every_axis_of_both_loops() {
    let (header, rows) = csv("bode.csv");
    assert_units("bode.csv", &header);
    // f, then 2 loops x (3 translational + 9 rotational entries) x (ratio, dB, deg).
    assert_eq!(header.len(), 1 + 2 * 12 * 3);
    for h in [
        "closed_Txx (deg)",
        "open_Tzz (dB)",
        "closed_alpha_x_per_a0_y ((rad/s^2)/(m/s^2))",
        "open_alpha_z_per_a0_z (deg)",
    ] {
        assert!(header.iter().any(|c| c == h), "{h}");
    }
    assert_eq!(rows.len(), csv("transmissibility.csv").1.len());
    // The translational diagonal of the closed loop is the same in both files.
    let (t_header, t_rows) = csv("transmissibility.csv");
    let a = header.iter().position(|h| h == "closed_Txx (1)").unwrap();
    let b = t_header
        .iter()
        .position(|h| h == "nominal_cm_Txx (1)")
        .unwrap();
    for (r, t) in rows.iter().zip(&t_rows) {
        assert_eq!(r[a], t[b]);
    }
}

#[test]
#[ignore = "slow tier (a full report of the reference spec, shared by this module): cargo test --workspace -- --ignored"]
fn mu_csv_has_units() {
    let (header, rows) = csv("mu.csv");
    assert_eq!(header, ["f (Hz)", "mu_upper (1)", "mu_lower (1)"]);
    assert!(!rows.is_empty());
}

#[test]
#[ignore = "slow tier (a full report of the reference spec, shared by this module): cargo test --workspace -- --ignored"]
fn residual_and_sampled_csvs_have_units_and_are_listed_as_written() {
    let (header, rows) = csv("residual.csv");
    assert_units("residual.csv", &header);
    assert_eq!(
        header[..4],
        [
            "band centre (Hz)",
            "band lower edge (Hz)",
            "band upper edge (Hz)",
            "requirement (m/s^2 RMS)"
        ]
    );
    // Per site (the centre of mass and 3 accelerometers) and axis: the total and 4 sources.
    assert_eq!(header.len(), 4 + 4 * 3 * 5);
    assert!(header.contains(&"accelerometer_3_z_accelerometer_noise (m/s^2 RMS)".to_string()));
    assert!(header.contains(&"centre_of_mass_x_total (m/s^2 RMS)".to_string()));
    // The 41 one-third-octave bands of 0.01-100 Hz, each with a requirement and a total.
    assert_eq!(rows.len(), 41);
    for r in &rows {
        let limit: f64 = r[3].parse().unwrap();
        assert!(limit > 0.0 && r[4].parse::<f64>().unwrap() > 0.0, "{r:?}");
    }
    let (header, rows) = csv("sampled.csv");
    assert_units("sampled.csv", &header);
    assert_eq!(header[0], "f (Hz)");
    assert!(header.contains(&"discrete_minus_continuous (dB)".to_string()));
    // Up to Nyquist (1 kHz at the default 2 kHz), not beyond.
    let last: f64 = rows.last().unwrap()[0].parse().unwrap();
    assert!(last > 900.0 && last < 1000.0, "{last}");
    let summary = &report_and_summary().1;
    let files = summary
        .lines()
        .find(|l| l.starts_with("files written to "))
        .unwrap();
    for name in [
        "residual.csv",
        "residual.svg",
        "residual.png",
        "sampled.csv",
        "sampled.svg",
        "sampled.png",
    ] {
        assert!(files.contains(&format!(" {name} (")), "{name}: {files}");
    }
    assert!(
        summary.contains("\nresidual acceleration: MEETS the ISS requirement"),
        "{summary}"
    );
    assert!(
        summary.contains("\nsampled loop: 2000 Hz, 1 sample of delay"),
        "{summary}"
    );
    // Prewarped at the designed acceleration bandwidth (report.json's), and stable: the
    // design keeps the sampled loop stable at the spec's rate.
    let json: serde_json::Value = serde_json::from_str(&read("report.json")).unwrap();
    let f_a = json["controller"]["acceleration_hz"].as_f64().unwrap();
    assert!(
        summary.contains(&format!(
            "Tustin prewarped at {f_a} Hz: STABLE (largest |z| "
        )),
        "{summary}"
    );
    // The assumed noise figures are marked as such (the override's are not: noise_report).
    assert!(
        summary.contains("accelerometer noise 2.000 micro-g/sqrt(Hz) with a 1/f corner at 0.1 Hz (assumed default)"),
        "{summary}"
    );
}
