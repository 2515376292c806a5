//! The layout's precondition for every analysis that closes a loop: the position sensors and
//! the accelerometers see, and the actuators push, all six rigid-body directions (T_X^P,
//! T_X^A and B_2p of rank 6), so that the controller's pseudo-inverses exist.

use alloc::string::String;
use alloc::vec::Vec;
use core::fmt;

use crate::analysis::control::{Unreached, unreached};
use crate::matrices::Matrices;
use crate::reference::Reference;
use crate::spec::{Azimuth, Location, Spec};

/// A rigid-body direction the layout does not reach, located at the first module's azimuth
/// (the modules' axes and points decide the maps' ranks).
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutError {
    /// The spec file as named to the reader.
    pub file: String,
    /// Where: the first `[[module]]`'s azimuth key.
    pub location: Location,
    /// What is not reached, and by which map.
    pub unreached: Unreached,
}

impl fmt::Display for LayoutError {
    /// `file:line:col: module[1].azimuth_deg: the actuators cannot push ...`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Location { line, col, key } = &self.location;
        write!(
            f,
            "{}:{line}:{col}: {key}: {}; no controller can be built (the modules' axes, set by their azimuths, and their points decide it)",
            self.file, self.unreached
        )
    }
}

impl std::error::Error for LayoutError {}

/// Every rigid-body direction the spec's layout does not reach, as located errors; empty
/// when the three maps have rank 6.
pub fn layout_errors(spec: &Spec, reference: &Reference) -> Vec<LayoutError> {
    let m = Matrices::from_reference(reference);
    let location =
        spec.modules
            .first()
            .map_or_else(Location::file, |module| match &module.azimuth {
                Azimuth::Degrees(s) | Azimuth::Radians(s) => s.location.clone(),
            });
    unreached(&m)
        .into_iter()
        .map(|unreached| LayoutError {
            file: spec.file.clone(),
            location: location.clone(),
            unreached,
        })
        .collect()
}
