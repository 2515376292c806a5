//! Spec errors: every one names the file, the line and column, and the key.

use std::fmt;
use std::string::String;
use std::vec::Vec;

use crate::error::ModelError;

/// Where something stands in a spec file: 1-based line and column, and the dotted key
/// (`umbilical[2].stiffness[0][1]`, modules and umbilicals counted from 1).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Location {
    /// 1-based line.
    pub line: u32,
    /// 1-based column, in characters.
    pub col: u32,
    /// The dotted key path; empty for the document itself.
    pub key: String,
}

impl Location {
    /// The file as a whole, with no position in it (line and column 0): an error that is
    /// not in the text, such as a file that cannot be read or is too large.
    pub fn file() -> Location {
        Location {
            line: 0,
            col: 0,
            key: String::new(),
        }
    }
}

/// What is wrong.
///
/// Not `#[non_exhaustive]`, on purpose: `tests/bad_specs.rs` matches every kind to the bad
/// spec that produces it, so that a new kind cannot be added without one.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecErrorKind {
    /// The file could not be read.
    #[error("cannot read the spec: {0}")]
    Io(String),
    /// The file is not UTF-8.
    #[error("the spec is not valid UTF-8")]
    NotUtf8,
    /// A TOML syntax error (a duplicate key, a truncated file, ...).
    #[error("TOML syntax error: {0}")]
    Syntax(String),
    /// A key the format does not know.
    #[error("unknown key (expected one of: {})", .expected.join(", "))]
    UnknownKey {
        /// The keys allowed here.
        expected: &'static [&'static str],
    },
    /// A required key is missing.
    #[error("missing required key")]
    MissingKey,
    /// A value of the wrong type.
    #[error("expected {expected}, found {found}")]
    WrongType {
        /// What the format wants here.
        expected: &'static str,
        /// What the file has.
        found: &'static str,
    },
    /// An array of the wrong length.
    #[error("expected an array of {expected} entries, found {found}")]
    WrongLength {
        /// The length wanted.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A string scalar that is not a Rust identifier.
    #[error("`{0}` is not a runtime parameter name (a Rust identifier such as `mass` or `k_u1`)")]
    NotIdentifier(String),
    /// A runtime parameter that resolves to nothing.
    #[error("`{name}` names no {context}")]
    UnknownParameter {
        /// The parameter name.
        name: String,
        /// What it should have named ("parameter in `[parameters]` or --set", "field of `GLimit`").
        context: String,
    },
    /// A mass that is not positive.
    #[error("the mass must be positive, got {0}")]
    NonPositiveMass(f64),
    /// An inertia matrix that is not symmetric.
    #[error("the inertia matrix is not symmetric")]
    InertiaNotSymmetric,
    /// An inertia matrix that is not positive definite.
    #[error(
        "the inertia matrix is not positive definite, so M_X is singular (an inline table \
         {{ xx, yy, zz, xy, xz, yz }} gives [[xx, -xy, -xz], [-xy, yy, -yz], [-xz, -yz, zz]]: \
         xy, xz, yz are products of inertia)"
    )]
    InertiaNotPositiveDefinite,
    /// A value that must be positive (a bandwidth).
    #[error("must be a positive number, got {0}")]
    NotPositive(f64),
    /// A NaN or infinite number.
    #[error("the number is not finite")]
    NonFinite,
    /// A TOML integer beyond the 64-bit range the format reads.
    #[error(
        "the integer is out of range (integers must fit in 64 bits, -2^63 ..= 2^63-1; \
         write a float such as 1e20 for a larger number)"
    )]
    IntegerOutOfRange,
    /// A positive mass too small to invert: a subnormal number, whose reciprocal overflows.
    #[error(
        "the mass {0:e} is too small: it is subnormal (below 2.2e-308) and its reciprocal \
         overflows"
    )]
    SubnormalMass(f64),
    /// More tables of one kind than the reader accepts.
    #[error("too many [[{what}]] tables: at most {limit} are allowed")]
    TooMany {
        /// `module`, `umbilical` or `payload`.
        what: &'static str,
        /// The limit.
        limit: usize,
    },
    /// A spec file or text larger than the reader accepts.
    #[error("the spec is {size} bytes, more than the limit of {limit} bytes (4 MiB)")]
    TooLarge {
        /// Its size in bytes (at least, when it was not read to the end).
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// A `[robustness]` range whose lower bound lies above its upper bound.
    #[error("the range [{lo}, {hi}] is inverted: give [lower, upper] with lower <= upper")]
    InvertedRange {
        /// The lower bound given.
        lo: f64,
        /// The upper bound given.
        hi: f64,
    },
    /// A `[robustness]` scale range or offset that goes below zero.
    #[error("must not be negative, got {0}")]
    Negative(f64),
    /// A table of `[hz, value]` points whose frequencies do not increase strictly.
    #[error(
        "the frequency {hz} Hz does not exceed the previous point's {previous} Hz: the points' frequencies must increase strictly"
    )]
    NotIncreasing {
        /// This point's frequency (Hz).
        hz: f64,
        /// The previous point's (Hz).
        previous: f64,
    },
    /// A table of `[hz, value]` points with fewer than two points.
    #[error("expected at least 2 points [hz, value], found {0}")]
    TooFewPoints(usize),
    /// A `delay_samples` outside `0..=max`.
    #[error("the delay must be a whole number of samples from 0 to {max}, got {value}")]
    DelayOutOfRange {
        /// The value given.
        value: i64,
        /// The largest accepted.
        max: usize,
    },
    /// A `[design]` value outside the range it is defined on.
    #[error("must be {range}, got {value}")]
    OutOfRange {
        /// The value given.
        value: f64,
        /// The range, in words (`"in [0, 1)"`).
        range: &'static str,
    },
    /// No `[[module]]`.
    #[error("the spec has no [[module]]: at least one isolator module is required")]
    NoModules,
    /// An `[uncertainty]` umbilical index that names no umbilical.
    #[error(
        "umbilical {index} does not exist (the spec has {count} umbilical{}, counted from 1)",
        if *count == 1 { "" } else { "s" }
    )]
    NoSuchUmbilical {
        /// The index given.
        index: i64,
        /// How many umbilicals there are.
        count: usize,
    },
    /// Both `azimuth_deg` and `azimuth`.
    #[error("give either `azimuth_deg` or `azimuth`, not both")]
    AzimuthBoth,
    /// Neither `azimuth_deg` nor `azimuth`.
    #[error("missing the module azimuth: give `azimuth_deg` (degrees) or `azimuth` (radians)")]
    AzimuthMissing,
    /// The resolved configuration cannot be evaluated.
    #[error("the model cannot be built: {0}")]
    Model(ModelError),
}

/// One spec error, with its file and location.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError {
    /// The file as named to the reader.
    pub file: String,
    /// Where.
    pub location: Location,
    /// What.
    pub kind: SpecErrorKind,
}

impl fmt::Display for SpecError {
    /// `file:line:col: key: message`; `file: key: message` for an error of the file as a
    /// whole (line 0, see [`Location::file`]).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Location { line, col, key } = &self.location;
        if *line == 0 {
            write!(f, "{}: ", self.file)?;
        } else {
            write!(f, "{}:{line}:{col}: ", self.file)?;
        }
        if !key.is_empty() {
            write!(f, "{key}: ")?;
        }
        write!(f, "{}", self.kind)
    }
}

impl std::error::Error for SpecError {}

/// Every error found in one spec, in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecErrors(pub Vec<SpecError>);

impl SpecErrors {
    /// The errors, in file order.
    pub fn iter(&self) -> impl Iterator<Item = &SpecError> {
        self.0.iter()
    }

    pub(crate) fn sorted(mut errors: Vec<SpecError>) -> SpecErrors {
        errors.sort_by_key(|e| (e.location.line, e.location.col));
        errors.dedup();
        SpecErrors(errors)
    }
}

impl fmt::Display for SpecErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SpecErrors {}
