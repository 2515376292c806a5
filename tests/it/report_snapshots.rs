//! The rendering of `glimit report` guarded per spec: one insta snapshot of `summary.txt` and
//! one of `report.json` for every spec under `specs/`, with the default options (10 000
//! draws, seed 1), so that any change to a printed figure, a verdict or a key shows up in
//! review as a diff.
//!
//! Two redactions keep the snapshots about the analysis: the output directory (a temporary
//! one) reads `<out>`, and `report.json`'s numbers are
//! rounded to 10 significant digits (its figures are printed with 17; the last digits of
//! mu's warm-started optimisation and of the Monte Carlo's parallel sums are not part of
//! the contract). The binary runs with `RAYON_NUM_THREADS=2`, so that mu's frequency runs
//! (split by thread count) are the same on any machine.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::common;

fn out_dir(stem: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "glimit-report-snapshots-{}-{stem}",
        std::process::id()
    ))
}

/// `glimit report specs/STEM.toml --out DIR` with the default options, from the project
/// root (so the summary names the spec as a user there would); the directory.
fn report(spec: &Path) -> PathBuf {
    let stem = spec.file_stem().unwrap().to_string_lossy().into_owned();
    let dir = out_dir(&stem);
    let relative = format!("specs/{stem}.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_glimit"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RAYON_NUM_THREADS", "2")
        .args(["report", &relative, "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// `summary.txt` without the output directory.
fn summary(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    text.replace(&dir.display().to_string(), "<out>")
}

/// `x` to 10 significant digits.
fn rounded(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    format!("{x:.9e}").parse().unwrap()
}

/// Every number of `v` (recursively) rounded by [`rounded`]; integers stay integers.
fn round_numbers(v: &mut Value) {
    match v {
        Value::Number(n) if !(n.is_i64() || n.is_u64()) => {
            if let Some(x) = n
                .as_f64()
                .and_then(|x| serde_json::Number::from_f64(rounded(x)))
            {
                *n = x;
            }
        }
        Value::Array(a) => a.iter_mut().for_each(round_numbers),
        Value::Object(o) => o.values_mut().for_each(round_numbers),
        _ => {}
    }
}

#[test]
fn rounding_keeps_ten_significant_digits() {
    assert_eq!(rounded(0.0032792783448267063), 0.003279278345);
    assert_eq!(rounded(-182.15), -182.15);
    let mut v: Value = serde_json::json!({"a": [1, 1.234567890123456], "b": {"c": 1e-300}});
    round_numbers(&mut v);
    assert_eq!(
        v,
        serde_json::json!({"a": [1, 1.23456789], "b": {"c": 1e-300}})
    );
}

#[test]
#[ignore = "slow tier (a full report of every spec under specs/): cargo test --workspace -- --ignored"]
fn the_summary_and_report_json_of_every_spec() {
    let specs = common::spec_paths();
    assert!(specs.len() >= 4, "{specs:?}");
    // Two reports at a time (each runs on two threads).
    let dirs: Vec<PathBuf> = std::thread::scope(|s| {
        let half = specs.len().div_ceil(2);
        let (a, b) = specs.split_at(half);
        let ha = s.spawn(|| a.iter().map(|p| report(p)).collect::<Vec<_>>());
        let mut dirs: Vec<PathBuf> = b.iter().map(|p| report(p)).collect();
        let mut first = ha.join().unwrap();
        first.append(&mut dirs);
        first
    });
    for (spec, dir) in specs.iter().zip(&dirs) {
        let stem = spec.file_stem().unwrap().to_string_lossy().into_owned();
        insta::assert_snapshot!(format!("summary-{stem}"), summary(dir));
        let mut json: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap())
                .unwrap();
        round_numbers(&mut json);
        insta::assert_json_snapshot!(format!("report-json-{stem}"), json);
        std::fs::remove_dir_all(dir).ok();
    }
}
