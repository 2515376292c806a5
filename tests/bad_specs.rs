//! Malformed specs: every error the spec format names gives its exact message, with file,
//! line, column and key, from the library and from the CLI (exit code 2, no panic).
//!
//! One file per error kind under `tests/bad-specs/`; the messages are insta snapshots in
//! `tests/snapshots/`.

use std::path::Path;
use std::process::Command;

use glimit::spec::Spec;

/// The messages of one bad spec, read under its repository-relative name.
fn messages(path: &Path) -> String {
    let name = format!(
        "tests/bad-specs/{}",
        path.file_name().unwrap().to_string_lossy()
    );
    let bytes = std::fs::read(path).unwrap();
    match Spec::parse_bytes(&name, &bytes).and_then(|spec| spec.resolve_with(&[])) {
        Ok(_) => panic!("{name} was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_bad_spec_gives_its_exact_message() {
    insta::glob!("bad-specs/*.toml", |path| {
        insta::assert_snapshot!(messages(path));
    });
}

#[test]
fn there_is_a_bad_spec_per_error_kind() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-specs");
    let count = std::fs::read_dir(dir).unwrap().count();
    assert!(count >= 17, "only {count} bad specs");
}

#[test]
fn the_cli_prints_the_same_lines_and_exits_with_2() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths: Vec<_> = std::fs::read_dir(root.join("tests/bad-specs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    for path in paths {
        let relative = format!(
            "tests/bad-specs/{}",
            path.file_name().unwrap().to_string_lossy()
        );
        let out = Command::new(env!("CARGO_BIN_EXE_glimit"))
            .current_dir(root)
            .args(["model", &relative])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{relative}");
        assert!(out.stdout.is_empty(), "{relative}: printed a model");
        let stderr = String::from_utf8(out.stderr).unwrap();
        let expected: String = messages(&path)
            .lines()
            .map(|l| format!("error: {l}\n"))
            .collect();
        assert_eq!(stderr, expected, "{relative}");
        assert!(!stderr.contains("panicked"), "{relative}");
    }
}

#[test]
fn a_missing_file_is_an_error_not_a_panic() {
    let out = Command::new(env!("CARGO_BIN_EXE_glimit"))
        .args(["model", "no/such/spec.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with("error: no/such/spec.toml: cannot read the spec:"),
        "{stderr}"
    );
}

#[test]
fn unknown_and_bad_overrides_are_errors() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_glimit"))
            .current_dir(root)
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&["model", "specs/glimit-symbolic.toml", "--set", "masss=3"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "error: specs/glimit-symbolic.toml: --set masss: `masss` names no runtime parameter \
         used by this spec\n"
    );
    let out = run(&["model", "specs/glimit-symbolic.toml", "--set", "mass=-3"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        stderr,
        "error: specs/glimit-symbolic.toml:25:8: platform.mass: the mass must be positive, got -3\n"
    );
    let out = run(&["model", "specs/glimit.toml", "--theta", "0.1,x,0"]);
    assert_eq!(out.status.code(), Some(2));
}
