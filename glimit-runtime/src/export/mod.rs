//! Exporters for any model: the contract JSON (`model-output.md`, with a `meta` object when
//! the spec is known), a MATLAB/Octave script, a Python script for python-control and a
//! NumPy `.npz` archive, plus the controller JSON of a robustness assessment.
//!
//! Every matrix and signal name comes from [`crate::contract`]: the matrices under their
//! export names (`M_X`, `MinvK`, `A`, `B1`, ...), the signals as `x`, `theta_x_dot`,
//! `R0_ddot_x`, `F_1x`, `dP_1x`, `a_1x`, `x_ddot`. The state-space systems the scripts build
//! are described once, by [`Systems`]: the plant of eq. 76 (`sys`, outputs y_p = [dP; X'']),
//! the sensor plant (`sys_sensor`, outputs y_s = [dP; A], eqs. 69 and 74) and, when a
//! controller is given, the controller `K` and the closed loop `sys_cl`.
//!
//! ```
//! # #[cfg(feature = "spec")] {
//! use glimit_runtime::export::{Meta, Systems, json_with_meta, python};
//! use glimit_runtime::{Matrices, Reference};
//!
//! let text = std::fs::read("../specs/glimit.toml").unwrap();
//! let spec = glimit_runtime::spec::Spec::parse("glimit.toml", std::str::from_utf8(&text).unwrap())
//!     .unwrap();
//! let m = Matrices::from_reference(&Reference::new(spec.resolve_with(&[]).unwrap()).unwrap());
//! let meta = Meta::new(&spec.name, "specs/glimit.toml", &text);
//! let json = json_with_meta(&m, &meta).unwrap();
//! let parsed: serde_json::Value = serde_json::from_str(&json).unwrap();
//! assert_eq!(parsed["meta"]["modules"], 3);
//! assert_eq!(parsed["a"].as_array().unwrap().len(), 12);
//! // The python-control script of the plant and the sensor plant (no controller given).
//! let script = python(&m, &Systems::new(&m, None), &spec.name, Some(&meta)).unwrap();
//! assert!(script.contains("ct.ss("));
//! # }
//! ```

mod check;
mod json;
mod matlab;
mod npz;
mod python;
mod script;
mod system;

use alloc::string::String;
use alloc::vec::Vec;

use nalgebra::DMatrix;

use crate::analysis::eigen::EigenError;
use crate::contract;

pub use check::{CHECK_HZ, check_values};
pub use json::{
    Meta, controller_json, generalized_plant_json, json, json_matrices, json_with_meta, mu_samples,
    try_json_matrices,
};
#[cfg(feature = "spec")]
pub(crate) use json::{bounds_value, margins_value};
pub use matlab::{matlab, matlab_matrices, matlab_systems};
pub use npz::npz;
pub use python::python;
pub use system::{Group, NamedSystem, Systems};

/// The version of glimit that writes the exports (recorded in `meta` and in the scripts'
/// headers).
pub const GLIMIT_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Why an export cannot be written.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ExportError {
    /// An entry is NaN or infinite: JSON, Python literals and the checks need finite numbers.
    #[error("{what}[{row}][{col}] is {value}: the exports need finite numbers")]
    NonFinite {
        /// The matrix (`a`, `uncertainty.cg.left`, `controller.ac`).
        what: String,
        /// Its row (from 0).
        row: usize,
        /// Its column (from 0).
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// The eigenvalues of a system did not converge.
    #[error("the eigenvalues of `{system}`: {source}")]
    Eigen {
        /// The system (`sys`, `sys_cl`).
        system: &'static str,
        /// Why.
        source: EigenError,
    },
    /// `j w` is (numerically) an eigenvalue of the system: no finite frequency response.
    #[error(
        "`{system}` has no finite frequency response at {hz} Hz (a pole on the imaginary axis)"
    )]
    Pole {
        /// The system.
        system: &'static str,
        /// The frequency (Hz).
        hz: f64,
    },
    /// An `.npz` entry or the archive would need zip64 (4 GiB, 65535 entries).
    #[error("{0}: too large for a zip archive without zip64")]
    TooLarge(String),
}

/// `Ok` when every entry of `m` is finite, else the first offending entry, by name.
fn finite(what: &str, m: &DMatrix<f64>) -> Result<(), ExportError> {
    for (i, row) in m.row_iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            if !x.is_finite() {
                return Err(ExportError::NonFinite {
                    what: what.into(),
                    row: i,
                    col: j,
                    value: *x,
                });
            }
        }
    }
    Ok(())
}

/// Every contract matrix and factor of `m` is finite.
fn finite_contract(m: &crate::Matrices) -> Result<(), ExportError> {
    for (key, x) in m.named() {
        finite(key, x)?;
    }
    for (key, pair) in m.named_factors() {
        finite(&alloc::format!("uncertainty.{key}.left"), &pair.left)?;
        finite(&alloc::format!("uncertainty.{key}.right"), &pair.right)?;
    }
    Ok(())
}

/// Every contract matrix and factor of `m` and every matrix of its own of a system of
/// `systems` (the controller's, the closed loop's) is finite.
fn finite_exports(m: &crate::Matrices, systems: &Systems) -> Result<(), ExportError> {
    finite_contract(m)?;
    for s in systems.all() {
        for (d, x) in s.own_matrices() {
            finite(d.key, x)?;
        }
    }
    Ok(())
}

/// Names of the 2N control inputs, `F_1x F_1z ...` (eq. 41): [`contract::CONTROLS`].
pub fn control_names(modules: usize) -> Vec<String> {
    contract::CONTROLS.names(modules)
}

/// Names of the 2N position-sensor outputs dP, `dP_1x dP_1z ...` (eq. 74):
/// [`contract::POSITIONS`].
pub fn position_names(modules: usize) -> Vec<String> {
    contract::POSITIONS.names(modules)
}

/// Names of the 2N accelerometer outputs A, `a_1x a_1z ...` (eq. 69):
/// [`contract::ACCELEROMETERS`].
pub fn accel_names(modules: usize) -> Vec<String> {
    contract::ACCELEROMETERS.names(modules)
}

/// The number of umbilicals U of a matrix set, from the cg factor's 3U columns (eq. 93).
fn umbilical_count(m: &crate::Matrices) -> usize {
    m.uncertainty.cg.left.ncols() / 3
}
