//! Errors of model evaluation: runtime values that break the model's assumptions.

/// Why a numeric configuration cannot be evaluated.
///
/// Returned by [`crate::IsolatorModel::check`] and by the constructors of the reference and
/// truth models; never a panic.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The (composite) mass M is not positive.
    #[error("the mass must be positive, got {0}")]
    NonPositiveMass(f64),
    /// A value is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
    },
    /// The inertia matrix I_m is not symmetric.
    #[error("the inertia matrix is not symmetric")]
    InertiaNotSymmetric,
    /// The inertia matrix I_m is not positive definite, so M_X (eq. 60a) is singular.
    #[error("the inertia matrix is not positive definite, so M_X is singular")]
    InertiaNotPositiveDefinite,
    /// The configuration has no isolator module.
    #[error("the configuration has no isolator module")]
    NoModules,
    /// The uncertain umbilical (1-based) names no umbilical.
    #[error("the uncertain umbilical {index} names no umbilical (there are {count})")]
    NoSuchUmbilical {
        /// The 1-based index given.
        index: usize,
        /// How many umbilicals there are.
        count: usize,
    },
    /// The inputs are finite but so large that the model overflows f64 arithmetic.
    #[error("the model overflows: a value is too large for f64 arithmetic")]
    Overflow,
    /// The const dimensions asked for do not fit the configuration.
    #[error(
        "the configuration has {modules} modules and {umbilicals} umbilicals, which needs \
         NU = {}, NY = {}, NS = {}, NG = {}",
        2 * modules, 2 * modules + 6, 4 * modules, 3 * umbilicals
    )]
    Dimensions {
        /// N.
        modules: usize,
        /// U.
        umbilicals: usize,
    },
}
