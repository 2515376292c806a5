//! The `glimit model` command: the human-readable model with its six modes, the contract
//! JSON (every key, every size), and the MATLAB script.

mod common;

use std::path::Path;
use std::process::Command;

use glimit::{Matrices, Reference};
use serde_json::Value;

fn run(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_glimit"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The contract's keys and sizes (model-output.md) for N modules and U umbilicals.
fn contract(n: usize, u: usize) -> Vec<(&'static str, usize, usize)> {
    vec![
        ("mass_matrix", 6, 6),
        ("damping_matrix", 6, 6),
        ("stiffness_matrix", 6, 6),
        ("minv_k", 6, 6),
        ("minv_c", 6, 6),
        ("position_sensor", 2 * n, 6),
        ("accel_sensor", 2 * n, 6),
        ("accel_base", 2 * n, 3),
        ("a", 12, 12),
        ("b1", 12, 6),
        ("b2", 12, 2 * n),
        ("c", 2 * n + 6, 12),
        ("d1", 2 * n + 6, 6),
        ("d2", 2 * n + 6, 2 * n),
        ("c_sensor", 4 * n, 12),
        ("d1_sensor", 4 * n, 6),
        ("d2_sensor", 4 * n, 2 * n),
        ("uncertainty.stiffness.left", 12, 3),
        ("uncertainty.stiffness.right", 3, 12),
        ("uncertainty.damping.left", 12, 3),
        ("uncertainty.damping.right", 3, 12),
        ("uncertainty.cg.left", 12, 3 * u),
        ("uncertainty.cg.right", 3 * u, 12),
        ("uncertainty.cg_input.left", 12, 6),
        ("uncertainty.cg_input.right", 6, 2 * n),
    ]
}

fn lookup<'a>(json: &'a Value, dotted: &str) -> Option<&'a Value> {
    dotted.split('.').try_fold(json, |v, k| v.get(k))
}

/// An array of `rows` arrays of `cols` finite numbers.
fn shape_ok(v: &Value, rows: usize, cols: usize) -> bool {
    v.as_array().is_some_and(|r| {
        r.len() == rows
            && r.iter().all(|row| {
                row.as_array().is_some_and(|c| {
                    c.len() == cols && c.iter().all(|x| x.as_f64().is_some_and(f64::is_finite))
                })
            })
    })
}

#[test]
fn json_has_every_contract_key_and_size_for_every_spec() {
    for path in common::spec_paths() {
        let config = common::config_of(&path);
        let (n, u) = (config.module_count(), config.umbilical_count());
        let rel = format!("specs/{}", path.file_name().unwrap().to_string_lossy());
        let json: Value = serde_json::from_str(&run(&["model", &rel, "--json"])).unwrap();
        let mut expected = 0;
        for (key, rows, cols) in contract(n, u) {
            let v = lookup(&json, key).unwrap_or_else(|| panic!("{rel}: missing {key}"));
            assert!(shape_ok(v, rows, cols), "{rel}: {key} is not {rows}x{cols}");
            expected += 1;
        }
        // Nothing beyond the contract: 17 matrices and the uncertainty object of 4 pairs.
        let top = json.as_object().unwrap();
        assert_eq!(top.len(), 18, "{rel}: {:?}", top.keys().collect::<Vec<_>>());
        assert_eq!(json["uncertainty"].as_object().unwrap().len(), 4, "{rel}");
        assert_eq!(expected, 25);
    }
}

#[test]
fn json_numbers_are_the_reference_evaluators() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml");
    let m = Matrices::from_reference(&Reference::new(common::config_of(&path)).unwrap());
    let json: Value =
        serde_json::from_str(&run(&["model", "specs/glimit.toml", "--json"])).unwrap();
    for (key, matrix) in m.named() {
        for (i, row) in json[key].as_array().unwrap().iter().enumerate() {
            for (j, x) in row.as_array().unwrap().iter().enumerate() {
                // serde_json round-trips f64 exactly.
                assert_eq!(x.as_f64().unwrap(), matrix[(i, j)], "{key}[{i}][{j}]");
            }
        }
    }
}

#[test]
fn human_output_lists_the_matrices_and_six_modes() {
    let text = run(&["model", "specs/glimit.toml"]);
    for key in [
        "mass_matrix (6x6)",
        "a (12x12)",
        "c_sensor (12x12)",
        "uncertainty.cg.left (12x6)",
    ] {
        assert!(text.contains(key), "missing {key}");
    }
    let modes: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("open-loop modes"))
        .skip(2)
        .collect();
    assert_eq!(modes.len(), 6, "{modes:#?}");
    // The reference spec's two point umbilicals leave one rigid rotation (errata).
    assert!(modes[0].contains("rigid"), "{}", modes[0]);
    assert!(modes[1..].iter().all(|m| !m.contains("rigid")));
}

#[test]
fn set_changes_a_runtime_parameter() {
    let base: Value =
        serde_json::from_str(&run(&["model", "specs/glimit-symbolic.toml", "--json"])).unwrap();
    let same: Value =
        serde_json::from_str(&run(&["model", "specs/glimit.toml", "--json"])).unwrap();
    assert_eq!(
        base, same,
        "the symbolic spec's defaults are the reference values"
    );
    let heavy: Value = serde_json::from_str(&run(&[
        "model",
        "specs/glimit-symbolic.toml",
        "--json",
        "--set",
        "mass=50",
    ]))
    .unwrap();
    assert_eq!(heavy["mass_matrix"][0][0].as_f64(), Some(50.0));
}

#[test]
fn theta_moves_only_the_attitude_terms() {
    let zero: Value =
        serde_json::from_str(&run(&["model", "specs/glimit.toml", "--json"])).unwrap();
    let tilted: Value = serde_json::from_str(&run(&[
        "model",
        "specs/glimit.toml",
        "--json",
        "--theta",
        "0.01,-0.02,0.03",
    ]))
    .unwrap();
    for key in [
        "a",
        "mass_matrix",
        "stiffness_matrix",
        "position_sensor",
        "accel_sensor",
    ] {
        assert_eq!(zero[key], tilted[key], "{key} does not depend on theta");
    }
    for key in ["b2", "b1", "accel_base", "d1_sensor"] {
        assert_ne!(
            zero[key], tilted[key],
            "{key} carries the TM's attitude terms"
        );
    }
}

#[test]
fn matlab_builds_both_plants_with_names() {
    let text = run(&["model", "specs/quad.toml", "--matlab"]);
    assert!(text.contains("sys = ss(A, [B1 B2], C, [D1 D2], 'StateName'"));
    assert!(text.contains("sys_sensor = ss(A, [B1 B2], C_sensor, [D1_sensor D2_sensor]"));
    assert!(text.contains("'F_4z'") && text.contains("'dP_4x'") && text.contains("'a_4z'"));
    assert!(text.contains("unc_cg_left = ["));
}

#[test]
fn report_writes_every_file_and_a_summary() {
    let dir = std::env::temp_dir().join(format!("glimit-report-test-{}", std::process::id()));
    let out = run(&[
        "report",
        "specs/glimit.toml",
        "--out",
        dir.to_str().unwrap(),
        "--draws",
        "500",
    ]);
    for line in [
        "controller (designed by glimit, robust over the set):",
        "open-loop modes:",
        "case 1: linear vs nonlinear",
        "case 3: linear vs nonlinear",
        "settles (2%)",
        "0.01 Hz: nominal",
        "10 Hz: nominal",
        "nominal closed loop: stable",
        "Monte Carlo (exact plants, 500 draws, seed 1): 500 stable",
        "robust stability: robust over the declared set",
        "verdict: ",
    ] {
        assert!(out.contains(line), "summary lacks `{line}`:\n{out}");
    }
    for file in [
        "model.json",
        "model.m",
        "case1.csv",
        "case1.svg",
        "case2.svg",
        "case3.svg",
        "transmissibility.csv",
        "transmissibility.svg",
        "direct.svg",
        "mu.csv",
        "controller.json",
    ] {
        let meta = std::fs::metadata(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(meta.len() > 100, "{file} is empty");
    }
    let svg = std::fs::read_to_string(dir.join("transmissibility.svg")).unwrap();
    assert!(svg.contains("frequency (Hz)") && svg.contains("g-LIMIT goal"));
    let csv = std::fs::read_to_string(dir.join("case3.csv")).unwrap();
    assert!(csv.starts_with("t,linear_dP_1x,"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn simulate_and_freq_run_alone() {
    let dir = std::env::temp_dir().join(format!("glimit-sim-test-{}", std::process::id()));
    let out = run(&[
        "simulate",
        "specs/stable.toml",
        "--case",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.contains("case 2: linear vs nonlinear") && !out.contains("case 1"),
        "{out}"
    );
    let out = run(&[
        "freq",
        "specs/quad.toml",
        "--out",
        dir.to_str().unwrap(),
        "--draws",
        "200",
    ]);
    assert!(
        out.contains("transmissibility, base to platform acceleration at the worst")
            && !out.contains("case"),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
