//! # glimit
//!
//! Exact, allocation-free linearized equations of motion for active vibration-isolation
//! platforms, after the NASA technical memorandum *Equations of Motion for the g-LIMIT
//! Microgravity Vibration Isolation System*.
//!
//! This facade re-exports [`glimit_runtime`] (the [`IsolatorModel`] trait, the reference
//! evaluator, the truth model, the spec reader and the exporters) and the
//! `#[derive(IsolatorModel)]` macro of `glimit-derive`:
//!
//! ```
//! use glimit::spec::Spec;
//! use glimit::{Matrices, Reference};
//!
//! let spec = Spec::from_path("specs/glimit.toml".as_ref()).unwrap();
//! let config = spec.resolve_with(&[]).unwrap();
//! let model = Reference::new(config).unwrap();
//! let json = glimit::export::json_matrices(&Matrices::from_reference(&model));
//! assert!(json.contains("\"minv_k\""));
//! ```
//!
//! With `default-features = false` the crate is `no_std` and allocation-free: the trait,
//! the derive and the code it generates.

#![no_std]
#![warn(missing_docs)]

pub use glimit_derive::IsolatorModel;
pub use glimit_runtime::*;

/// What generated code refers to; not a public API.
#[doc(hidden)]
pub mod __private {
    pub use glimit_runtime::rows::{from_rows_f32, from_rows_f64};
    pub use glimit_runtime::trig::{cos_deg, cos_rad, sin_deg, sin_rad};
    pub use glimit_runtime::validate;
    pub use glimit_runtime::{Factor, IsolatorModel, ModelError, SensorOutput, StateSpace, Uncertainty};
    pub use libm;
    pub use nalgebra;
    pub use core;
}
