//! A robust controller of the reference spec, shared by the noise, sampled-data and report
//! tests as given `[control]` gains (they are not about the design, so they do not run it).

use std::path::Path;

use glimit::analysis::control::{Controller, Gains, Loops};
use glimit::{Config, Matrices, Reference};

/// A robust controller of `specs/glimit.toml`: the design point of the earlier grid search
/// (an 8 Hz acceleration loop, robustly stable over the default set, 1.4 dB short of the goal
/// at 0.01 Hz). Today's design is faster (`glimit design specs/glimit.toml`); these tests'
/// numbers were derived for this one, and what they check does not depend on which.
pub fn designed() -> Gains {
    Gains {
        position_hz: 0.008,
        acceleration_hz: 8.0,
        leak_hz: 0.005,
        cancellation: 0.75,
    }
}

/// The reference spec's configuration, its model and the controller of [`designed`].
pub fn reference() -> (Config, Matrices, Controller) {
    let config = super::config_of(&Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"));
    let m = Matrices::from_reference(&Reference::new(config.clone()).unwrap());
    let k = Controller::design(&m, &designed(), Loops::BOTH).unwrap();
    (config, m, k)
}
