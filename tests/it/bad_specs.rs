//! Malformed specs: every error the spec format names gives its exact message, with file,
//! line, column and key, from the library and from the CLI (exit code 2, no panic).
//!
//! A file per error kind under `tests/bad-specs/` (checked against `SpecErrorKind` by an
//! exhaustive match); the messages are insta snapshots in `tests/snapshots/`.

use std::path::Path;
use std::process::Command;

use glimit::spec::{Spec, SpecErrorKind};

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
    insta::glob!("../bad-specs", "*.toml", |path| {
        insta::assert_snapshot!(messages(path));
    });
}

/// Where each kind of spec error is shown: a file under `tests/bad-specs/`, or, for the
/// two that no file in the repository can show, how it is produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Witness {
    /// `tests/bad-specs/<name>`.
    File(&'static str),
    /// A path that does not exist.
    Unreadable,
    /// A text one byte over the reader's 4 MiB limit.
    Oversized,
}

/// The witness of each kind. The match is exhaustive (`SpecErrorKind` is not
/// `#[non_exhaustive]`), so a new kind does not compile until it has a witness, and
/// [`every_error_kind_has_a_bad_spec_that_produces_it`] then requires that the witness
/// produces it.
fn witness(kind: &SpecErrorKind) -> Witness {
    use SpecErrorKind as K;
    use Witness::{File, Oversized, Unreadable};
    match kind {
        K::Io(_) => Unreadable,
        K::TooLarge { .. } => Oversized,
        K::NotUtf8 => File("not-utf8.toml"),
        K::Syntax(_) => File("duplicate-key.toml"),
        K::UnknownKey { .. } => File("unknown-key.toml"),
        K::MissingKey => File("missing-key.toml"),
        K::WrongType { .. } => File("wrong-type.toml"),
        K::WrongLength { .. } => File("wrong-length.toml"),
        K::NotIdentifier(_) => File("not-identifier.toml"),
        K::UnknownParameter { .. } => File("unknown-parameter.toml"),
        K::NonPositiveMass(_) => File("nonpositive-mass.toml"),
        K::InertiaNotSymmetric => File("inertia-not-symmetric.toml"),
        K::InertiaNotPositiveDefinite => File("inertia-not-positive-definite.toml"),
        K::NotPositive(_) => File("control-not-positive.toml"),
        K::NonFinite => File("non-finite.toml"),
        K::IntegerOutOfRange => File("integer-out-of-range.toml"),
        K::SubnormalMass(_) => File("subnormal-mass.toml"),
        K::TooMany { .. } => File("too-many-modules.toml"),
        K::InvertedRange { .. } => File("inverted-range.toml"),
        K::Negative(_) => File("negative.toml"),
        K::NotIncreasing { .. } => File("noise-not-increasing.toml"),
        K::TooFewPoints(_) => File("noise-too-few-points.toml"),
        K::DelayOutOfRange { .. } => File("delay-out-of-range.toml"),
        K::OutOfRange { .. } => File("design-out-of-range.toml"),
        K::NoModules => File("no-modules.toml"),
        K::NoSuchUmbilical { .. } => File("no-such-umbilical.toml"),
        K::AzimuthBoth => File("azimuth-both.toml"),
        K::AzimuthMissing => File("azimuth-missing.toml"),
        K::Model(_) => File("overflow.toml"),
    }
}

/// The errors a witness produces.
fn errors_of(w: Witness) -> Vec<SpecErrorKind> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let result = match w {
        Witness::File(name) => {
            let path = root.join("tests/bad-specs").join(name);
            let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            Spec::parse_bytes(name, &bytes).and_then(|spec| spec.resolve_with(&[]))
        }
        Witness::Unreadable => Spec::from_path(&root.join("tests/bad-specs/no-such-file.toml"))
            .and_then(|spec| spec.resolve_with(&[])),
        Witness::Oversized => {
            let text = "#".repeat((4 << 20) + 1);
            Spec::parse("big.toml", &text).and_then(|spec| spec.resolve_with(&[]))
        }
    };
    match result {
        Ok(_) => panic!("{w:?} was accepted"),
        Err(e) => e.iter().map(|e| e.kind.clone()).collect(),
    }
}

/// The witnesses [`witness`] names, one per kind of error.
const WITNESSES: [Witness; 29] = {
    use Witness::{File, Oversized, Unreadable};
    [
        Unreadable,
        Oversized,
        File("not-utf8.toml"),
        File("duplicate-key.toml"),
        File("unknown-key.toml"),
        File("missing-key.toml"),
        File("wrong-type.toml"),
        File("wrong-length.toml"),
        File("not-identifier.toml"),
        File("unknown-parameter.toml"),
        File("nonpositive-mass.toml"),
        File("inertia-not-symmetric.toml"),
        File("inertia-not-positive-definite.toml"),
        File("control-not-positive.toml"),
        File("non-finite.toml"),
        File("integer-out-of-range.toml"),
        File("subnormal-mass.toml"),
        File("too-many-modules.toml"),
        File("inverted-range.toml"),
        File("negative.toml"),
        File("noise-not-increasing.toml"),
        File("noise-too-few-points.toml"),
        File("delay-out-of-range.toml"),
        File("design-out-of-range.toml"),
        File("no-modules.toml"),
        File("no-such-umbilical.toml"),
        File("azimuth-both.toml"),
        File("azimuth-missing.toml"),
        File("overflow.toml"),
    ]
};

#[test]
fn every_error_kind_has_a_bad_spec_that_produces_it() {
    // The witnesses are distinct, one per arm of the exhaustive match, and each produces a
    // kind whose witness it is: so every kind has a bad spec that produces it.
    for (i, w) in WITNESSES.iter().enumerate() {
        assert!(!WITNESSES[..i].contains(w), "{w:?} twice");
        let kinds = errors_of(*w);
        assert!(
            kinds.iter().any(|k| witness(k) == *w),
            "{w:?} does not produce the kind it witnesses: {kinds:?}"
        );
    }
    // Every bad spec's errors are kinds the match sends to a listed witness, and every file
    // is one of the witnesses or shows a second instance of a kind (a second syntax error,
    // a mass from a parameter) that its witness also produces.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-specs");
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        let name: &'static str = Box::leak(name.into_boxed_str());
        for kind in errors_of(Witness::File(name)) {
            assert!(
                WITNESSES.contains(&witness(&kind)),
                "{name}: {kind:?} has an unlisted witness {:?}",
                witness(&kind)
            );
        }
    }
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
