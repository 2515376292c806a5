//! Compile errors of the derive, with their spans: trybuild UI cases under `tests/ui/`,
//! one per kind of mistake, each with the exact `.stderr` (the toolchain is pinned by
//! `rust-toolchain.toml`, so rustc's wording is stable). `TRYBUILD=overwrite` regenerates.

#[test]
fn ui() {
    // trybuild compiles the cases in a scratch crate under target/; spec paths stay relative
    // to this package. SAFETY: set before any thread is spawned by this test.
    unsafe { std::env::set_var("GLIMIT_SPEC_ROOT", env!("CARGO_MANIFEST_DIR")) };
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
