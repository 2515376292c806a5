//! The reference spec's design point, shared by the noise and sampled-data tests.

use std::path::Path;

use glimit::analysis::control::{Controller, Gains, Loops};
use glimit::{Config, Matrices, Reference};

/// The design point of `specs/glimit.toml` (what `glimit report` designs for it).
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
