//! The `glimit model` command: the human-readable model with its six modes, the contract
//! JSON (every key, every size), and the MATLAB script.

use crate::common;

use std::path::Path;

use common::cli::{PLOTS, run};
use glimit::{Matrices, Reference};
use serde_json::Value;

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
        let text = run(&["model", &rel, "--json"]);
        let json: Value = serde_json::from_str(&text).unwrap();
        let mut expected = 0;
        for (key, rows, cols) in contract(n, u) {
            let v = lookup(&json, key).unwrap_or_else(|| panic!("{rel}: missing {key}"));
            assert!(shape_ok(v, rows, cols), "{rel}: {key} is not {rows}x{cols}");
            expected += 1;
        }
        // Nothing beyond the contract (17 matrices, the uncertainty object of 4 pairs) and
        // `meta`, in that order (read from the text: `Value` sorts its keys).
        let top: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("  \"")?.split_once("\": ").map(|(k, _)| k))
            .collect();
        let mut keys: Vec<&str> = glimit::contract::MATRICES.iter().map(|e| e.key).collect();
        keys.extend(["uncertainty", "meta"]);
        assert_eq!(top, keys, "{rel}");
        assert_eq!(json.as_object().unwrap().len(), keys.len(), "{rel}");
        assert_eq!(json["uncertainty"].as_object().unwrap().len(), 4, "{rel}");
        assert_eq!(expected, 25);
        // meta: where the matrices come from, N, U, and the contract's signal names.
        let meta = &json["meta"];
        let spec = glimit::spec::Spec::from_path(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let hash = glimit::export::Meta::new(&spec.name, &rel, &bytes).spec_sha256;
        assert_eq!(meta["spec"], spec.name.as_str(), "{rel}");
        assert_eq!(meta["spec_file"], rel.as_str());
        assert_eq!(meta["spec_sha256"], hash.as_str(), "{rel}");
        assert_eq!(meta["glimit_version"], env!("CARGO_PKG_VERSION"));
        assert_eq!(
            (meta["modules"].as_u64(), meta["umbilicals"].as_u64()),
            (Some(n as u64), Some(u as u64))
        );
        let names = |key: &str| -> Vec<String> {
            meta[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["name"].as_str().unwrap().to_string())
                .collect()
        };
        let contract = |v: Vec<(String, &str)>| v.into_iter().map(|(n, _)| n).collect::<Vec<_>>();
        assert_eq!(
            names("states"),
            contract(glimit::contract::owned(&glimit::contract::STATES))
        );
        assert_eq!(names("inputs"), contract(glimit::contract::inputs(n)));
        assert_eq!(
            names("outputs"),
            contract(glimit::contract::plant_outputs(n))
        );
        assert_eq!(
            names("sensor_outputs"),
            contract(glimit::contract::sensor_outputs(n))
        );
        assert_eq!(meta["inputs"][6]["unit"], "N", "{rel}: F_1x is a force");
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
    let mut base: Value =
        serde_json::from_str(&run(&["model", "specs/glimit-symbolic.toml", "--json"])).unwrap();
    let mut same: Value =
        serde_json::from_str(&run(&["model", "specs/glimit.toml", "--json"])).unwrap();
    // `meta` names the spec file and its hash, which differ; the matrices must not.
    for v in [&mut base, &mut same] {
        v.as_object_mut().unwrap().remove("meta");
    }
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
    let text = run(&["model", "specs/quad.toml", "--matlab", "--open-loop"]);
    assert!(text.contains("sys = ss(A, [B1 B2], C, [D1 D2], 'StateName'"));
    assert!(!text.contains("K = ss("));
    assert!(text.contains("sys_sensor = ss(A, [B1 B2], C_sensor, [D1_sensor D2_sensor]"));
    assert!(text.contains("'F_4z'") && text.contains("'dP_4x'") && text.contains("'a_4z'"));
    assert!(text.contains("unc_cg_left = ["));
}

#[test]
#[ignore = "slow tier (a full report of the reference spec): cargo test --workspace -- --ignored"]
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
    let mut expected: Vec<String> = [
        "model.json",
        "model.m",
        "mu.csv",
        "controller.json",
        "report.json",
        "summary.txt",
    ]
    .map(String::from)
    .into();
    // Every plot as SVG and PNG, and its data as CSV (direct.svg has none).
    for stem in PLOTS {
        for ext in ["csv", "svg", "png"] {
            if !(stem == "direct" && ext == "csv") {
                expected.push(format!("{stem}.{ext}"));
            }
        }
    }
    expected.sort_unstable();
    // Exactly these files, none empty, and the summary's last line names each of them.
    let mut found: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    found.sort_unstable();
    assert_eq!(found, expected);
    let last = out.lines().last().unwrap();
    for file in &expected {
        let meta = std::fs::metadata(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(meta.len() > 100, "{file} is empty");
        assert!(
            last.contains(&format!("{file} (")),
            "the last line lacks {file}: {last}"
        );
    }
    let svg = std::fs::read_to_string(dir.join("transmissibility.svg")).unwrap();
    assert!(svg.contains("frequency (Hz)") && svg.contains("g-LIMIT goal"));
    // model.m closes the loop with the report's (designed) controller: its gains are the
    // summary's, and the script defines K and sys_cl.
    let script = std::fs::read_to_string(dir.join("model.m")).unwrap();
    assert!(script.contains("K = ss(") && script.contains("sys_cl = ss("));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let hz = json["controller"]["acceleration_hz"].as_f64().unwrap();
    assert!(
        script.contains(&format!("acceleration loop f_a = {hz} Hz")),
        "{hz}"
    );
    let csv = std::fs::read_to_string(dir.join("case3.csv")).unwrap();
    assert!(csv.starts_with("t (s),linear_dP_1x (m),"));
    // summary.txt is the printed summary but its last line; report.json says what the
    // verdict line says.
    let summary = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    assert_eq!(format!("{summary}{last}\n"), out);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let kind = json["robustness"]["verdict"]["kind"].as_str().unwrap();
    let line = out.lines().find(|l| l.starts_with("verdict: ")).unwrap();
    let said = match kind {
        "meets_robustly" => "verdict: meets the goal robustly",
        "meets_nominally" => "verdict: meets the goal nominally",
        "misses" => "verdict: misses the goal (the nominal closed loop",
        "misses_constraint" => "verdict: misses the goal (the controller misses the",
        other => panic!("{other}"),
    };
    assert!(line.starts_with(said), "{kind}: {line}");
    assert_eq!(json["cases"].as_array().unwrap().len(), 3);
    assert_eq!(json["robustness"]["monte_carlo"]["count"], 500);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
#[ignore = "slow tier (two designs over the default set): cargo test --workspace -- --ignored"]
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
