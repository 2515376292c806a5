//! What an engineer should know about a configuration that is legal but suspect: never an
//! error, one line each.

use alloc::string::String;
use alloc::vec::Vec;
use core::fmt;

use crate::analysis::stability::Stability;
use crate::matrices::Matrices;
use crate::reference::Reference;
use crate::spec::{Azimuth, Location, Spec};

/// The condition number above which a sensor or actuator map is reported ill-conditioned.
pub const CONDITION_WARNING: f64 = 1e6;

/// A warning about a spec or its configuration.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// A `[parameters]` entry that no key uses.
    UnusedParameter {
        /// Its name.
        name: String,
        /// Where it is declared.
        location: Location,
    },
    /// A module azimuth whose value suits the other unit: `azimuth_deg` with a fraction below
    /// 2 pi (radians, likely), or `azimuth` beyond 2 pi (degrees, likely).
    AzimuthUnit {
        /// The value as written.
        value: f64,
        /// Whether it was given as `azimuth_deg` (else `azimuth`, radians).
        degrees: bool,
        /// Where.
        location: Location,
    },
    /// An umbilical's stiffness or damping is negative in some direction.
    NegativeUmbilical {
        /// The umbilical, 1-based.
        umbilical: usize,
        /// `stiffness` or `damping`.
        what: &'static str,
        /// The smallest eigenvalue of its symmetric part (N/m or N s/m).
        min_eigenvalue: f64,
    },
    /// A sensor or actuator map is ill-conditioned (nearly colocated modules).
    IllConditioned {
        /// Which map ([`crate::analysis::control::conditioning`]'s name).
        map: &'static str,
        /// Its condition number (infinite: singular).
        condition: f64,
    },
    /// A sensor or actuator map misses a rigid-body direction (`glimit model` only: every
    /// analysis that closes a loop refuses the layout, [`super::layout_errors`]).
    Unreached(crate::analysis::control::Unreached),
    /// The open-loop plant A_p is unstable ([`crate::analysis::stability`]'s rule: a rigid
    /// mode split by rounding is not).
    UnstableOpenLoop {
        /// Its largest real part (1/s).
        abscissa: f64,
    },
}

impl fmt::Display for Warning {
    /// The message after `warning: FILE:` (for [`Warning::UnusedParameter`] the message
    /// starts with its `line:col`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::UnusedParameter { name, location } => write!(
                f,
                "{}:{}: parameters.{name}: declared but no key uses it (`--set {name}` is refused)",
                location.line, location.col
            ),
            Warning::AzimuthUnit {
                value,
                degrees: true,
                location,
            } => write!(
                f,
                "{}:{}: {}: {value} looks like radians ({value} rad is {:.1} deg): `azimuth_deg` is in degrees, `azimuth` in radians",
                location.line,
                location.col,
                location.key,
                value.to_degrees()
            ),
            Warning::AzimuthUnit {
                value,
                degrees: false,
                location,
            } => write!(
                f,
                "{}:{}: {}: {value} looks like degrees (beyond 2 pi rad): `azimuth` is in radians, `azimuth_deg` in degrees",
                location.line, location.col, location.key
            ),
            Warning::NegativeUmbilical {
                umbilical,
                what,
                min_eigenvalue,
            } => {
                let unit = if *what == "stiffness" { "N/m" } else { "N s/m" };
                write!(
                    f,
                    "umbilical {umbilical}: the {what} is negative in some direction (smallest eigenvalue {min_eigenvalue:.4e} {unit}): a negative scale or coefficient"
                )
            }
            Warning::IllConditioned { map, condition } => write!(
                f,
                "the {map} map is ill-conditioned (condition number {}, above {CONDITION_WARNING:e}): nearly colocated modules; its pseudo-inverse amplifies errors as much",
                if condition.is_finite() {
                    alloc::format!("{condition:.2e}")
                } else {
                    String::from("unbounded")
                }
            ),
            Warning::Unreached(u) => write!(f, "{u}: no controller can be built"),
            Warning::UnstableOpenLoop { abscissa } => write!(
                f,
                "the open-loop plant A_p is unstable (largest real part {abscissa:.4e} 1/s)"
            ),
        }
    }
}

impl Warning {
    /// The whole line after `warning: `, located in `file`.
    pub fn line(&self, file: &str) -> String {
        match self {
            Warning::UnusedParameter { .. } | Warning::AzimuthUnit { .. } => {
                alloc::format!("{file}:{self}")
            }
            _ => alloc::format!("{file}: {self}"),
        }
    }
}

/// The warnings of a spec and its resolved configuration, in the order they are printed:
/// [`spec_warnings`], then [`model_warnings`].
pub fn warnings(spec: &Spec, reference: &Reference) -> Vec<Warning> {
    let mut out = spec_warnings(spec);
    out.extend(model_warnings(reference));
    out
}

/// The warnings of the spec's text alone (known before its model is built): the module
/// azimuths whose value suits the other unit, then the unused parameters, each in file order.
pub fn spec_warnings(spec: &Spec) -> Vec<Warning> {
    let mut out: Vec<Warning> = spec.modules.iter().filter_map(azimuth_unit).collect();
    out.extend(
        spec.unused_parameters()
            .into_iter()
            .map(|p| Warning::UnusedParameter {
                name: p.name.clone(),
                location: p.location.clone(),
            }),
    );
    out
}

/// A numeric azimuth that looks like the other unit: in degrees, a value with a fraction and
/// a magnitude up to 2 pi (2.36, not 2 or 120); in radians, a magnitude beyond 2 pi (135).
fn azimuth_unit(module: &crate::spec::ModuleSpec) -> Option<Warning> {
    let (scalar, degrees) = match &module.azimuth {
        Azimuth::Degrees(s) => (s, true),
        Azimuth::Radians(s) => (s, false),
    };
    let value = scalar.number()?;
    let suspect = if degrees {
        value.fract() != 0.0 && value.abs() <= core::f64::consts::TAU
    } else {
        value.abs() > core::f64::consts::TAU
    };
    suspect.then(|| Warning::AzimuthUnit {
        value,
        degrees,
        location: scalar.location.clone(),
    })
}

/// The warnings of a resolved configuration: the umbilicals, the maps' conditioning, the
/// open loop.
pub fn model_warnings(reference: &Reference) -> Vec<Warning> {
    let mut out = Vec::new();
    let config = reference.config();
    for (i, u) in config.umbilicals.iter().enumerate() {
        for (what, m) in [("stiffness", &u.stiffness), ("damping", &u.damping)] {
            let sym = (m + m.transpose()) * 0.5;
            let min = sym.symmetric_eigenvalues().min();
            if min < 0.0 {
                out.push(Warning::NegativeUmbilical {
                    umbilical: i + 1,
                    what,
                    min_eigenvalue: min,
                });
            }
        }
    }
    let m = Matrices::from_reference(reference);
    let unreached = crate::analysis::control::unreached(&m);
    for (map, condition) in crate::analysis::control::conditioning(&m) {
        // A rank-deficient map is said as what it misses, not as a large condition number.
        if condition > CONDITION_WARNING && !unreached.iter().any(|u| u.map == map) {
            out.push(Warning::IllConditioned { map, condition });
        }
    }
    out.extend(unreached.into_iter().map(Warning::Unreached));
    if let Ok(eig) = crate::analysis::eigen::eigenvalues(&m.a) {
        let s = Stability::of(&eig);
        if s.is_unstable() {
            out.push(Warning::UnstableOpenLoop {
                abscissa: s.abscissa(),
            });
        }
    }
    out
}
