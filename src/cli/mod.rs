//! The small commands and the terminal plumbing of the `glimit` binary.

pub mod check;
pub mod format;
pub mod progress;
pub mod summary;
