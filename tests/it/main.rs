//! The integration tests, one test binary (one link instead of one per file): each module is
//! one area. Tests that need a binary of their own stay beside this directory: the counting
//! allocator (`tests/no_alloc.rs`), the derive's hygiene under `#![deny(warnings)]`
//! (`tests/hygiene.rs`) and trybuild's compile-error cases (`tests/ui.rs`).
//!
//! The slow tier is `#[ignore]`d with its reason (`cargo test --workspace -- --ignored`,
//! which `.ci/run` runs): the extreme corpus through every command, full reports through the
//! binary, the design search over the set, assessments over every vertex, the re-closings of
//! every vertex at 1 Hz.

mod common;

mod bad_specs;
mod cli;
mod cli_check;
mod derive;
mod design;
mod export;
mod fuzz_analysis;
mod fuzz_spec_reader;
mod hardening;
mod noise;
mod noise_report;
mod numbers;
mod reference;
mod report;
mod report_files;
mod report_snapshots;
mod robust;
mod robust_cli;
mod sampled;
mod simulate;
mod truth;
mod uncertainty;
