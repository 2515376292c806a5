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
//! The derive unrolls the same equations at compile time into straight-line `const fn` code
//! for a spec; struct fields named in the spec stay runtime symbols:
//!
//! ```
//! use glimit::IsolatorModel;
//!
//! #[derive(glimit::IsolatorModel)]
//! #[isolator(spec = "specs/quad.toml")] // relative to the crate's CARGO_MANIFEST_DIR
//! pub struct Quad {
//!     pub k_cool: f64, // `stiffness_scale = "k_cool"` in the spec
//! }
//!
//! let m = Quad { k_cool: 1.2 };
//! m.check().expect("valid runtime values");
//! let ss = m.state_space(); // A (12x12), B1 (12x6), B2 (12x8), C, D1, D2: no allocation
//! assert_eq!(ss.b2.ncols(), 8);
//!
//! // An all-numeric spec on a unit struct: every matrix is a constant.
//! #[derive(glimit::IsolatorModel)]
//! #[isolator(spec = "specs/glimit.toml")]
//! pub struct GLimit;
//! const A: glimit::__private::nalgebra::SMatrix<f64, 12, 12> = GLimit::STATE_SPACE.a;
//! assert_eq!(A, GLimit.state_space().a);
//! ```
//!
//! The infallible methods assume valid runtime values (mass > 0, inertia symmetric positive
//! definite, everything finite); [`IsolatorModel::check`] and
//! [`IsolatorModel::try_state_space`] say whether they are, with a typed [`ModelError`].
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
    pub use core;
    pub use glimit_runtime::fused::{fma, fmaf};
    pub use glimit_runtime::rows::from_columns;
    pub use glimit_runtime::trig::{cos_deg, cos_rad, sin_deg, sin_rad};
    pub use glimit_runtime::validate;
    pub use glimit_runtime::{
        Factor, IsolatorModel, ModelError, SensorOutput, StateSpace, Uncertainty,
    };
    pub use libm;
    pub use nalgebra;
}
