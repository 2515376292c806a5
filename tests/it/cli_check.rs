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
