//! Running the `glimit` binary as a user does: from the crate's root, so that the tests name
//! specs as `specs/glimit.toml`.

use std::process::{Command, Output};

/// The plots `glimit report` writes, by stem (each as `.svg` and `.png`).
pub const PLOTS: [&str; 8] = [
    "case1",
    "case2",
    "case3",
    "transmissibility",
    "bode",
    "direct",
    "residual",
    "sampled",
];

/// `glimit ARGS`, run to completion in the crate's root.
pub fn glimit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glimit"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap()
}

/// The stdout of `glimit ARGS`, which must succeed (its stderr in the failure message).
pub fn run(args: &[&str]) -> String {
    let out = glimit(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// An output's stdout and stderr as text.
pub fn text(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
