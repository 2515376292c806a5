//! The scenario the firmware, the host and (in `build.rs`) the library's own sampled-data
//! loop all run: an initial displacement, a base-acceleration step, a payload mass change.

/// Control steps in all (0.2 s at 2 kHz).
pub const STEPS: usize = 400;
/// The step from which the base acceleration is [`BASE_ACCELERATION`] (zero before).
pub const BASE_STEP_AT: usize = 50;
/// The payload mass changes from [`MASS_BEFORE`] to [`MASS_AFTER`] just before this step.
pub const MASS_CHANGE_AT: usize = 200;
/// The platform's mass before the change (kg): the reference value.
pub const MASS_BEFORE: f64 = 25.0;
/// The mass after it (kg): 6.5 kg of payload added.
pub const MASS_AFTER: f64 = 31.5;
/// The base acceleration after its step (m/s^2, inertial axes): about 100 micro-g.
pub const BASE_ACCELERATION: [f64; 3] = [1e-3, -5e-4, 2e-4];
/// The initial plant state (index, value): 1 mm in x, 2 mrad about y.
pub const INITIAL: [(usize, f64); 2] = [(0, 1e-3), (4, 2e-3)];
/// The loop's state `[x_p; u_a; x_c; q]`: 12 plant states, 6 actuator forces, 12
/// controller states, 6 commands in flight (`glimit::analysis::sampled::DiscreteLoop`'s
/// order).
pub const NZ: usize = 36;
