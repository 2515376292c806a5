//! `glimit check` and `glimit init`: a new user's first two commands.

use crate::common;

use std::path::{Path, PathBuf};

use common::cli::{glimit, text};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_check");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::remove_file(&path).ok();
    path
}

#[test]
fn check_describes_the_composite_body_and_the_counts() {
    let out = glimit(&["check", "specs/stable.toml"]);
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(stdout.starts_with("specs/stable.toml: ok: "), "{stdout}");
    // The counts and the composite body (platform plus payload) as the library computes them.
    let spec = glimit::spec::Spec::from_path(Path::new("specs/stable.toml")).unwrap();
    let config = spec.resolve_with(&[]).unwrap();
    assert!(
        !spec.payloads.is_empty(),
        "stable.toml has a payload to combine"
    );
    let counts = format!(
        "{} modules, {} umbilicals, {} payloads",
        config.module_count(),
        config.umbilical_count(),
        spec.payloads.len()
    );
    assert!(stdout.contains(&counts), "{stdout}");
    assert!(
        stdout.contains(&format!("M = {} kg", config.body.mass)),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!("outputs y_p ({})", 2 * config.module_count() + 6)),
        "{stdout}"
    );
}

#[test]
fn check_lists_runtime_parameters_and_applies_set() {
    let out = glimit(&["check", "specs/glimit-symbolic.toml", "--set", "mass=30"]);
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stdout.contains("runtime parameters (14): mass = 25"),
        "{stdout}"
    );
    assert!(stdout.contains("M = 30 kg"), "{stdout}");
}

#[test]
fn check_fails_with_the_readers_located_errors() {
    let out = glimit(&["check", "tests/bad-specs/nonpositive-mass.toml"]);
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{stdout}");
    assert!(stdout.is_empty(), "{stdout}");
    assert!(
        stderr.starts_with("error: tests/bad-specs/nonpositive-mass.toml:"),
        "{stderr}"
    );
}

#[test]
fn init_writes_a_template_that_checks_and_never_overwrites() {
    let path = scratch("new.toml");
    let shown = path.to_str().unwrap();
    let out = glimit(&["init", shown]);
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(stdout.starts_with(&format!("wrote {shown}")), "{stdout}");
    let written = std::fs::read_to_string(&path).unwrap();
    // Every key line of the template carries a comment (its unit or meaning).
    for line in written.lines() {
        let line = line.trim();
        if line.contains(" = ") && !line.starts_with('#') {
            assert!(line.contains('#'), "no unit or comment: {line}");
        }
    }
    let out = glimit(&["check", shown]);
    assert!(out.status.success(), "{}", text(&out).1);

    // A second init refuses, and leaves the file as it was.
    std::fs::write(&path, "name = \"mine\"\n").unwrap();
    let out = glimit(&["init", shown]);
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr.contains("already exists; not overwritten"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "name = \"mine\"\n");
}

#[test]
fn init_into_a_missing_directory_is_an_error_naming_the_path() {
    let path = scratch("no-such-dir").join("x.toml");
    let out = glimit(&["init", path.to_str().unwrap()]);
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr.contains(&format!("{}: cannot write the template", path.display())),
        "{stderr}"
    );
}

#[test]
fn a_layout_that_misses_yaw_is_a_located_error_naming_the_axis() {
    use glimit::analysis::report::layout_errors;
    let load = |path: &str| {
        let spec = glimit::spec::Spec::from_path(Path::new(path)).unwrap();
        let reference = glimit::Reference::new(spec.resolve_with(&[]).unwrap()).unwrap();
        (spec, reference)
    };
    // Radial modules: the three maps each miss the rotation about z, and say so at the first
    // module's azimuth.
    let (spec, reference) = load("tests/bad-layouts/radial.toml");
    let errors = layout_errors(&spec, &reference);
    let maps: Vec<&str> = errors.iter().map(|e| e.unreached.map).collect();
    assert_eq!(maps, ["position-sensor", "accelerometer", "actuator"]);
    for e in &errors {
        assert_eq!(e.unreached.axis(), Some(5), "{e}");
        assert_eq!(e.unreached.rank, 5, "{e}");
        assert_eq!(
            (e.location.line, e.location.key.as_str()),
            (16, "module[1].azimuth_deg"),
            "{e}"
        );
    }
    // The other side: the reference layout (tangential modules) reaches every direction.
    for path in ["specs/glimit.toml", "specs/quad.toml", "specs/stable.toml"] {
        let (spec, reference) = load(path);
        assert!(layout_errors(&spec, &reference).is_empty(), "{path}");
    }
    // The CLI: check (and every analysis command) exits 2 with those lines before
    // any analysis; model still builds the open-loop model, with the same facts as warnings.
    let expected: String = errors.iter().map(|e| format!("error: {e}\n")).collect();
    for args in [
        &["check", "tests/bad-layouts/radial.toml"][..],
        &["robust", "tests/bad-layouts/radial.toml", "--draws", "1"],
        &[
            "simulate",
            "tests/bad-layouts/radial.toml",
            "--case",
            "1",
            "--out",
            "/nonexistent/x",
        ],
    ] {
        let out = glimit(args);
        let (stdout, stderr) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}: {stdout}");
        assert_eq!(stderr, expected, "{args:?}");
    }
    let out = glimit(&["model", "tests/bad-layouts/radial.toml"]);
    let (_, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(
        stderr.matches("rotation about z (theta_z)").count(),
        3,
        "{stderr}"
    );
    assert!(!stderr.contains("ill-conditioned"), "{stderr}");
}

#[test]
fn an_azimuth_that_suits_the_other_unit_is_a_located_warning() {
    use glimit::analysis::report::{Warning, spec_warnings};
    let reference = std::fs::read_to_string("specs/glimit.toml").unwrap();
    let with = |first: &str, second: &str| {
        let text = reference.replacen("azimuth_deg = 90.0", first, 1).replacen(
            "azimuth_deg = 210.0",
            second,
            1,
        );
        let spec = glimit::spec::Spec::parse("az.toml", &text).unwrap();
        spec_warnings(&spec)
            .into_iter()
            .filter_map(|w| match w {
                Warning::AzimuthUnit {
                    value,
                    degrees,
                    location,
                } => Some((value, degrees, location.key)),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    // Radians under the degree key, degrees under the radian key: one warning each, located.
    assert_eq!(
        with("azimuth_deg = 2.36", "azimuth = 135.0"),
        [
            (2.36, true, String::from("module[1].azimuth_deg")),
            (135.0, false, String::from("module[2].azimuth"))
        ]
    );
    // The other side: whole degrees, radians within a turn, and the reference spec.
    assert!(with("azimuth_deg = 2.0", "azimuth = 2.36").is_empty());
    assert!(with("azimuth_deg = 90.0", "azimuth_deg = 210.0").is_empty());
    assert!(with("azimuth_deg = 45.5", "azimuth = -6.0").is_empty());
}
