//! The spec reader: one parser for the format of `spec-format.md`, used by the CLI, the
//! reference evaluator and the derive macro alike.
//!
//! Three stages, one file each: `read` turns TOML text into a [`Spec`] (structure, types,
//! lengths, identifiers, finiteness, numeric masses), `check` cross-checks it (modules
//! present, uncertainty index, inertia symmetric and positive definite where numeric), and
//! [`Spec::resolve`] gives runtime parameters their values and builds a numeric
//! [`Config`](crate::Config), checked for overflow on magnitudes alone
//! ([`Config::check_overflow`](crate::Config::check_overflow)): reading a spec never
//! evaluates the model. Every stage collects all its errors before returning. `gains` turns
//! the `[control]` table into the analysis' controller gains.
//!
//! Scalars keep their [`Location`], so an error found later (a parameter the derive's struct
//! lacks, a composite mass that is not positive) still names the file, line, column and key.

mod check;
mod error;
mod gains;
mod read;
mod resolve;

use std::string::{String, ToString};
use std::vec::Vec;

pub use error::{Location, SpecError, SpecErrorKind, SpecErrors};
#[cfg(feature = "std")]
pub use gains::{ChosenGains, GainSource};
pub use read::{MAX_DELAY_SAMPLES, is_identifier};

/// A scalar of the spec: a number folded at compile time, or a runtime parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum ScalarValue {
    /// A TOML number.
    Number(f64),
    /// A TOML string naming a runtime parameter (a Rust identifier).
    Param(String),
}

/// A scalar and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Scalar {
    /// Its value.
    pub value: ScalarValue,
    /// Where it stands.
    pub location: Location,
}

impl Scalar {
    /// The number, if the scalar is a compile-time constant.
    pub fn number(&self) -> Option<f64> {
        match self.value {
            ScalarValue::Number(x) => Some(x),
            ScalarValue::Param(_) => None,
        }
    }

    /// The parameter name, if the scalar is a runtime parameter.
    pub fn param(&self) -> Option<&str> {
        match &self.value {
            ScalarValue::Number(_) => None,
            ScalarValue::Param(p) => Some(p),
        }
    }
}

/// A point `[x, y, z]` in platform coordinates (m).
pub type Point = [Scalar; 3];

/// An inertia as written: products of inertia, or the full matrix I_m.
#[derive(Clone, Debug, PartialEq)]
pub enum Inertia {
    /// `{ xx, yy, zz, xy, xz, yz }`: I_m = [[xx, -xy, -xz], [-xy, yy, -yz], [-xz, -yz, zz]].
    Products {
        /// Ixx, Iyy, Izz.
        diagonal: [Scalar; 3],
        /// Ixy, Ixz, Iyz (products of inertia; I_m holds their negatives).
        products: [Scalar; 3],
    },
    /// `[[...], [...], [...]]`: I_m itself, which must be symmetric.
    Matrix([[Scalar; 3]; 3]),
}

impl Inertia {
    /// Entry (i, j) of I_m as `(sign, scalar)`: `I_m[i][j] = sign * scalar`.
    pub fn entry(&self, i: usize, j: usize) -> (f64, &Scalar) {
        match self {
            Inertia::Matrix(m) => (1.0, &m[i][j]),
            Inertia::Products { diagonal, products } => {
                if i == j {
                    (1.0, &diagonal[i])
                } else {
                    // (0,1) xy, (0,2) xz, (1,2) yz.
                    let k = i + j - 1;
                    (-1.0, &products[k])
                }
            }
        }
    }
}

/// A rigid body: the platform, or a payload fixed to it.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// M (kg).
    pub mass: Scalar,
    /// r_c (m): the body's own CM.
    pub cm: Point,
    /// I_m about the body's own CM (kg m^2).
    pub inertia: Inertia,
    /// Where the body's table stands.
    pub location: Location,
}

/// A `[[payload]]`: a named rigid body fixed to the platform.
#[derive(Clone, Debug, PartialEq)]
pub struct Payload {
    /// Free text, used in messages.
    pub name: String,
    /// Its mass properties.
    pub body: Body,
}

/// A module azimuth theta_m (eq. 24).
#[derive(Clone, Debug, PartialEq)]
pub enum Azimuth {
    /// `azimuth_deg`.
    Degrees(Scalar),
    /// `azimuth` (rad).
    Radians(Scalar),
}

/// A `[[module]]`: one isolator module.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleSpec {
    /// theta_m.
    pub azimuth: Azimuth,
    /// r_f.
    pub actuator: Point,
    /// r_a.
    pub accelerometer: Point,
    /// r_p.
    pub position_sensor: Point,
}

/// A 3x3 coefficient as written: `k`, `[kx, ky, kz]` or a full matrix.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // a few per spec, built once: boxing would buy nothing
pub enum Tensor {
    /// `k I`.
    Isotropic(Scalar),
    /// `diag(kx, ky, kz)`.
    Diagonal([Scalar; 3]),
    /// A full 3x3 matrix, rows as written.
    Full([[Scalar; 3]; 3]),
}

impl Tensor {
    /// Entry (i, j), or `None` for a structural zero.
    pub fn entry(&self, i: usize, j: usize) -> Option<&Scalar> {
        match self {
            Tensor::Isotropic(k) => (i == j).then_some(k),
            Tensor::Diagonal(d) => (i == j).then_some(&d[i]),
            Tensor::Full(m) => Some(&m[i][j]),
        }
    }
}

/// An `[[umbilical]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct UmbilicalSpec {
    /// r_u.
    pub attach: Point,
    /// `stiffness` (N/m), before `stiffness_scale`.
    pub stiffness: Tensor,
    /// `damping` (N s/m), before `damping_scale`.
    pub damping: Tensor,
    /// `stiffness_scale`, if given (K_u = scale * stiffness).
    pub stiffness_scale: Option<Scalar>,
    /// `damping_scale`, if given (C_u = scale * damping).
    pub damping_scale: Option<Scalar>,
}

/// A `[parameters]` entry: a runtime parameter's default value (for the CLI).
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Its name.
    pub name: String,
    /// Its default value.
    pub value: f64,
    /// Where it stands.
    pub location: Location,
}

/// One parsed spec.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// The file name as given to the reader, used in every message.
    pub file: String,
    /// `name`.
    pub name: String,
    /// `[parameters]`, in file order.
    pub parameters: Vec<Parameter>,
    /// `[platform]`.
    pub platform: Body,
    /// `[[payload]]`s.
    pub payloads: Vec<Payload>,
    /// `disturbance.point`, r_d.
    pub disturbance: Point,
    /// `[[module]]`s, m = 1..N.
    pub modules: Vec<ModuleSpec>,
    /// `[[umbilical]]`s, i = 1..U.
    pub umbilicals: Vec<UmbilicalSpec>,
    /// `uncertainty.umbilical`, 0-based.
    pub uncertain_umbilical: Option<usize>,
    /// The optional `[control]` table: controller bandwidths for the analysis (Hz).
    pub control: Option<ControlSpec>,
    /// The optional `[robustness]` table: the uncertainty set the analysis must survive.
    pub robustness: Option<RobustnessSpec>,
    /// The optional `[design]` table: the default controller's constraints.
    pub design: Option<DesignSpec>,
    /// The optional `[noise]` table: sensor and actuator noise, the base environment and
    /// the residual-acceleration requirement.
    pub noise: Option<NoiseSpec>,
}

/// The `[noise]` table: the figures of the residual-acceleration analysis
/// (`glimit_runtime::analysis::noise::NoiseModel` and `Requirement`), each optional with its
/// default there. Points are `(Hz, value)`, frequencies strictly increasing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NoiseSpec {
    /// `accelerometer_asd` ((m/s^2)/sqrt(Hz)): the accelerometers' white floor.
    pub accelerometer_asd: Option<f64>,
    /// `accelerometer_corner_hz` (Hz): the accelerometers' 1/f corner (0: white).
    pub accelerometer_corner_hz: Option<f64>,
    /// `accelerometer_bias` (m/s^2): the accelerometers' residual bias.
    pub accelerometer_bias: Option<f64>,
    /// `position_asd` (m/sqrt(Hz)): the position sensors' white noise.
    pub position_asd: Option<f64>,
    /// `force_asd` (N/sqrt(Hz)): the actuators' white force noise.
    pub force_asd: Option<f64>,
    /// `base_psd = [[hz, (m/s^2)^2/Hz], ...]`: the base acceleration PSD along each axis.
    pub base_psd: Option<Vec<(f64, f64)>>,
    /// `requirement = [[hz, m/s^2], ...]`: one-third-octave band RMS limits (the ISS curve
    /// when absent).
    pub requirement: Option<Vec<(f64, f64)>>,
}

/// The `[robustness]` table: ranges of the parameters the robustness analysis varies
/// (`glimit_runtime::analysis::robust::UncertaintySet`), each optional with its default
/// there.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobustnessSpec {
    /// `stiffness = [lower, upper]`: scale on each umbilical's K_u, independently.
    pub stiffness: Option<[f64; 2]>,
    /// `damping = [lower, upper]`: scale on each umbilical's C_u, independently.
    pub damping: Option<[f64; 2]>,
    /// `actuator_gain = [lower, upper]`: scale on each module's force constant.
    pub actuator_gain: Option<[f64; 2]>,
    /// `mass = [lower, upper]`: scale on the composite body's mass and inertia.
    pub mass: Option<[f64; 2]>,
    /// `cm_offset` (m): the centre of mass may lie within +-`cm_offset` per axis.
    pub cm_offset: Option<f64>,
    /// `travel_limit` (m): the allowed relative displacement at the position sensors.
    pub travel_limit: Option<f64>,
}

/// The `[design]` table: the constraints the default controller is designed under
/// (`glimit_runtime::analysis::robust::design`), each optional with its default there.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DesignSpec {
    /// `delay_margin_ms` (ms, >= 0): the delay every actuator must take at once; 0: none.
    pub delay_margin_ms: Option<f64>,
    /// `unmodelled_level` (in [0, 1)): the unmodelled dynamics' relative size at low
    /// frequency.
    pub unmodelled_level: Option<f64>,
    /// `unmodelled_hz` (Hz, >= 0.01): where the unmodelled dynamics reach 100 %.
    pub unmodelled_hz: Option<f64>,
}

/// The `[control]` table: bandwidths (Hz) of the g-LIMIT control loops used by the
/// analysis (`glimit_runtime::analysis::control::Gains`); each key is optional and defaults to the
/// value of `Gains::default()`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlSpec {
    /// `position_hz`: the isolation corner set by the relative-position loop.
    pub position_hz: Option<f64>,
    /// `acceleration_hz`: the inertial damping of the acceleration loop.
    pub acceleration_hz: Option<f64>,
    /// `leak_hz`: the corner of the acceleration loop's leaky integrator.
    pub leak_hz: Option<f64>,
    /// `cancellation`: the fraction (>= 0) of the modelled umbilical stiffness the position
    /// loop cancels.
    pub cancellation: Option<f64>,
    /// `sample_hz` (Hz, > 0): the sampled controller's rate. Not a gain: the design still
    /// runs when only the sampling keys are given.
    pub sample_hz: Option<f64>,
    /// `delay_samples` (0..=[`MAX_DELAY_SAMPLES`]): the computation delay, in samples.
    pub delay_samples: Option<usize>,
    /// `actuator_hz` (Hz, > 0): the actuators' first-order force bandwidth.
    pub actuator_hz: Option<f64>,
}

impl Spec {
    /// Parses and checks a spec from its text; `file` is the name used in messages.
    pub fn parse(file: &str, text: &str) -> Result<Spec, SpecErrors> {
        let spec = read::read(file, text)?;
        check::check(&spec)?;
        Ok(spec)
    }

    /// [`Spec::parse`] of raw bytes, which must be UTF-8.
    pub fn parse_bytes(file: &str, bytes: &[u8]) -> Result<Spec, SpecErrors> {
        match std::str::from_utf8(bytes) {
            Ok(text) => Spec::parse(file, text),
            Err(e) => {
                let good = &bytes[..e.valid_up_to()];
                // The prefix is valid UTF-8 by construction.
                let prefix = std::str::from_utf8(good).unwrap_or("");
                let line = prefix.matches('\n').count() as u32 + 1;
                let col = prefix.rsplit('\n').next().map_or(0, |l| l.chars().count()) as u32 + 1;
                Err(SpecErrors(std::vec![SpecError {
                    file: file.into(),
                    location: Location {
                        line,
                        col,
                        key: String::new()
                    },
                    kind: SpecErrorKind::NotUtf8,
                }]))
            }
        }
    }

    /// Reads and parses a spec file; a file over 4 MiB is refused before it is read.
    pub fn from_path(path: &std::path::Path) -> Result<Spec, SpecErrors> {
        let bytes = read::read_file(path)?;
        Spec::parse_bytes(&path.display().to_string(), &bytes)
    }

    /// Every scalar of the spec, in file order of its sections (for the derive's field
    /// checks and for listing runtime parameters).
    pub fn scalars(&self) -> Vec<&Scalar> {
        let mut out: Vec<&Scalar> = Vec::new();
        fn push_body<'a>(b: &'a Body, out: &mut Vec<&'a Scalar>) {
            out.push(&b.mass);
            out.extend(b.cm.iter());
            for i in 0..3 {
                for j in i..3 {
                    out.push(b.inertia.entry(i, j).1);
                    if j != i
                        && let Inertia::Matrix(m) = &b.inertia
                    {
                        out.push(&m[j][i]);
                    }
                }
            }
        }
        fn push_tensor<'a>(t: &'a Tensor, out: &mut Vec<&'a Scalar>) {
            for i in 0..3 {
                for j in 0..3 {
                    if let Some(s) = t.entry(i, j)
                        && !(matches!(t, Tensor::Isotropic(_)) && i > 0)
                    {
                        out.push(s);
                    }
                }
            }
        }
        push_body(&self.platform, &mut out);
        for p in &self.payloads {
            push_body(&p.body, &mut out);
        }
        out.extend(self.disturbance.iter());
        for m in &self.modules {
            out.push(match &m.azimuth {
                Azimuth::Degrees(s) | Azimuth::Radians(s) => s,
            });
            out.extend(
                m.actuator
                    .iter()
                    .chain(&m.accelerometer)
                    .chain(&m.position_sensor),
            );
        }
        for u in &self.umbilicals {
            out.extend(u.attach.iter());
            push_tensor(&u.stiffness, &mut out);
            push_tensor(&u.damping, &mut out);
            out.extend(u.stiffness_scale.iter().chain(u.damping_scale.iter()));
        }
        out
    }

    /// The `[parameters]` entries that no key uses. They are accepted (the CLI warns), and
    /// `--set` on one is refused like any name the spec does not use: it would change nothing.
    pub fn unused_parameters(&self) -> Vec<&Parameter> {
        let used = self.parameter_names();
        self.parameters
            .iter()
            .filter(|p| !used.contains(&p.name.as_str()))
            .collect()
    }

    /// The names of the runtime parameters the spec uses, each once, in first-use order.
    pub fn parameter_names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = Vec::new();
        for s in self.scalars() {
            if let Some(p) = s.param()
                && !names.contains(&p)
            {
                names.push(p);
            }
        }
        names
    }

    pub(crate) fn error(&self, location: &Location, kind: SpecErrorKind) -> SpecError {
        SpecError {
            file: self.file.clone(),
            location: location.clone(),
            kind,
        }
    }
}
