//! What `#[derive(IsolatorModel)]` generates, shown on two models of the reference
//! configuration (in the manner of `bitflags::example_generated`). Not part of the API: the
//! types exist so that rustdoc can show every generated item with its documentation.
//!
//! - [`GLimit`] is derived from `specs/glimit-symbolic.toml`: the reference configuration with
//!   14 runtime parameters (mass, inertia, centre of mass, umbilical scales), each a field.
//!   Its methods evaluate the flat generated code for the current field values; the
//!   `update_*` methods rewrite in place only the entries that depend on the fields, and
//!   `state_space_to` writes the whole plant into one the caller owns.
//! - [`GLimitNumeric`] is derived from `specs/glimit.toml`, which is all numbers: a unit
//!   struct whose every matrix is also an associated constant (`GLimitNumeric::STATE_SPACE`).
//!
//! ```
//! use glimit::IsolatorModel;
//! use glimit::example_generated::{GLimit, GLimitNumeric};
//!
//! // The symbolic model at the reference values equals the all-numeric one.
//! let mut m = GLimit::REFERENCE;
//! m.check().unwrap();
//! let mut ss = m.state_space();
//! assert!((ss.a - GLimitNumeric::STATE_SPACE.a).amax() < 1e-12);
//!
//! // A heavier payload: rewrite in place what depends on the mass.
//! m.mass = 30.0;
//! m.update_state_space(&mut ss);
//! assert_eq!(ss, m.state_space());
//!
//! // Every entry, into a plant the caller owns, whatever it held.
//! let mut plant = GLimitNumeric::STATE_SPACE;
//! m.state_space_to(&mut plant);
//! assert_eq!(plant, ss);
//! ```

/// The reference configuration with 14 runtime parameters (`specs/glimit-symbolic.toml`);
/// units as in the spec: kg, kg m^2, m, and dimensionless scales.
#[derive(Clone, Copy, Debug, PartialEq, crate::IsolatorModel)]
#[isolator(spec = "specs/glimit-symbolic.toml")]
pub struct GLimit {
    /// Platform mass M (kg), eq. (60a).
    pub mass: f64,
    /// Moment of inertia about the CM, I_xx (kg m^2), eq. (18).
    pub ixx: f64,
    /// Moment of inertia I_yy (kg m^2).
    pub iyy: f64,
    /// Moment of inertia I_zz (kg m^2).
    pub izz: f64,
    /// Product of inertia I_xy (kg m^2; the tensor holds -I_xy).
    pub ixy: f64,
    /// Product of inertia I_xz (kg m^2).
    pub ixz: f64,
    /// Product of inertia I_yz (kg m^2).
    pub iyz: f64,
    /// Centre of mass r_c, x (m, platform axes from the platform origin).
    pub cm_x: f64,
    /// Centre of mass r_c, y (m).
    pub cm_y: f64,
    /// Centre of mass r_c, z (m).
    pub cm_z: f64,
    /// Scale on umbilical 1's stiffness K_u (dimensionless), eq. (60c).
    pub k_scale_1: f64,
    /// Scale on umbilical 2's stiffness K_u.
    pub k_scale_2: f64,
    /// Scale on umbilical 1's damping C_u (dimensionless), eq. (60b).
    pub c_scale_1: f64,
    /// Scale on umbilical 2's damping C_u.
    pub c_scale_2: f64,
}

impl GLimit {
    /// The spec's `[parameters]`: the values of `specs/glimit.toml`.
    pub const REFERENCE: GLimit = GLimit {
        mass: 25.0,
        ixx: 0.55,
        iyy: 0.60,
        izz: 0.95,
        ixy: 0.010,
        ixz: -0.020,
        iyz: 0.015,
        cm_x: 0.010,
        cm_y: -0.005,
        cm_z: 0.080,
        k_scale_1: 1.0,
        k_scale_2: 1.0,
        c_scale_1: 1.0,
        c_scale_2: 1.0,
    };
}

/// The all-numeric reference configuration (`specs/glimit.toml`): every matrix is a constant.
#[derive(Clone, Copy, Debug, PartialEq, crate::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
pub struct GLimitNumeric;
