//! The uncertainty set a design must survive: real parameters, each with a range, and the
//! exact plant at any point of the box.
//!
//! The parameters generalise the TM's section 4 (eqs. 77-94): there, one umbilical carries
//! `Delta K_u` and `Delta C_u` and the centre of mass moves by `delta_cg r_c`; here every
//! umbilical has its own stiffness and damping scale, every module its own actuator gain (the
//! force constant of both its axes), the centre of mass moves along each platform axis, and
//! the composite body's mass and inertia scale together (a heavier or lighter payload of the
//! same shape).

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use crate::config::Config;
use crate::error::ModelError;
use crate::matrices::Matrices;
use crate::reference::Reference;

/// One uncertain parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameter {
    /// The scale on umbilical `i`'s stiffness K_u (0-based).
    Stiffness(usize),
    /// The scale on umbilical `i`'s damping C_u (0-based).
    Damping(usize),
    /// The scale on module `m`'s actuator force constant, both axes (0-based).
    ActuatorGain(usize),
    /// The offset (m) of the composite centre of mass r_c along platform axis 0, 1, 2.
    CmOffset(usize),
    /// The scale on the composite body's mass M and inertia I_m.
    Mass,
}

impl Parameter {
    /// Its name in reports: `umbilical 1 stiffness`, `module 2 actuator gain`, `cm offset y`.
    pub fn name(&self) -> String {
        match self {
            Parameter::Stiffness(i) => format!("umbilical {} stiffness", i + 1),
            Parameter::Damping(i) => format!("umbilical {} damping", i + 1),
            Parameter::ActuatorGain(m) => format!("module {} actuator gain", m + 1),
            Parameter::CmOffset(a) => format!("cm offset {}", ["x", "y", "z"][*a]),
            Parameter::Mass => String::from("mass"),
        }
    }

    /// A short key for files: `stiffness_1`, `actuator_gain_2`, `cm_y`, `mass`.
    pub fn key(&self) -> String {
        match self {
            Parameter::Stiffness(i) => format!("stiffness_{}", i + 1),
            Parameter::Damping(i) => format!("damping_{}", i + 1),
            Parameter::ActuatorGain(m) => format!("actuator_gain_{}", m + 1),
            Parameter::CmOffset(a) => format!("cm_{}", ["x", "y", "z"][*a]),
            Parameter::Mass => String::from("mass"),
        }
    }

    /// The value that leaves the model as specified (1 for a scale, 0 for an offset).
    pub fn nominal(&self) -> f64 {
        match self {
            Parameter::CmOffset(_) => 0.0,
            _ => 1.0,
        }
    }

    /// The unit of its value: `""` for a scale, `"m"` for an offset.
    pub fn unit(&self) -> &'static str {
        match self {
            Parameter::CmOffset(_) => "m",
            _ => "",
        }
    }
}

/// The ranges of the `[robustness]` table, one per kind of parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ranges {
    /// Scale on each umbilical's K_u, `[lower, upper]`.
    pub stiffness: [f64; 2],
    /// Scale on each umbilical's C_u.
    pub damping: [f64; 2],
    /// Scale on each module's actuator force constant.
    pub actuator_gain: [f64; 2],
    /// Scale on the composite mass and inertia.
    pub mass: [f64; 2],
    /// Half-width (m) of the centre-of-mass box, per axis.
    pub cm_offset: f64,
    /// The allowed relative displacement at the position sensors (m).
    pub travel_limit: f64,
}

impl Default for Ranges {
    /// Umbilical stiffness and damping 0.7-1.3, actuator gain 0.9-1.1, mass 0.9-1.1, the
    /// centre of mass within +-1 cm per axis, 10 mm of travel (the TM's figure).
    fn default() -> Self {
        Ranges {
            stiffness: [0.7, 1.3],
            damping: [0.7, 1.3],
            actuator_gain: [0.9, 1.1],
            mass: [0.9, 1.1],
            cm_offset: 0.01,
            travel_limit: 0.010,
        }
    }
}

impl Ranges {
    /// The same ranges shrunk (or grown) about their nominal values by `factor`:
    /// `nominal + factor (bound - nominal)`.
    pub fn scaled(&self, factor: f64) -> Ranges {
        let s = |[lo, hi]: [f64; 2]| [1.0 + factor * (lo - 1.0), 1.0 + factor * (hi - 1.0)];
        Ranges {
            stiffness: s(self.stiffness),
            damping: s(self.damping),
            actuator_gain: s(self.actuator_gain),
            mass: s(self.mass),
            cm_offset: factor * self.cm_offset,
            travel_limit: self.travel_limit,
        }
    }
}

/// The uncertainty set of one configuration: every parameter whose range has a width, with
/// its bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct UncertaintySet {
    /// The parameters, in a fixed order: stiffness and damping per umbilical, actuator gain
    /// per module, the centre-of-mass offsets, the mass.
    pub parameters: Vec<Parameter>,
    /// `[lower, upper]` of each parameter.
    pub bounds: Vec<[f64; 2]>,
    /// The ranges it was built from.
    pub ranges: Ranges,
}

impl UncertaintySet {
    /// The set for a configuration with `umbilicals` umbilicals and `modules` modules.
    /// Parameters whose range is a single point are left out (they are known exactly).
    pub fn new(ranges: Ranges, umbilicals: usize, modules: usize) -> UncertaintySet {
        let mut parameters = Vec::new();
        let mut bounds = Vec::new();
        let mut add = |p: Parameter, b: [f64; 2]| {
            if b[1] > b[0] {
                parameters.push(p);
                bounds.push(b);
            }
        };
        for i in 0..umbilicals {
            add(Parameter::Stiffness(i), ranges.stiffness);
            add(Parameter::Damping(i), ranges.damping);
        }
        for m in 0..modules {
            add(Parameter::ActuatorGain(m), ranges.actuator_gain);
        }
        for a in 0..3 {
            add(
                Parameter::CmOffset(a),
                [-ranges.cm_offset, ranges.cm_offset],
            );
        }
        add(Parameter::Mass, ranges.mass);
        UncertaintySet {
            parameters,
            bounds,
            ranges,
        }
    }

    /// The number of parameters, k.
    pub fn len(&self) -> usize {
        self.parameters.len()
    }

    /// Whether the set is a single point.
    pub fn is_empty(&self) -> bool {
        self.parameters.is_empty()
    }

    /// The centre of the box: `(lower + upper) / 2` per parameter, except the mass scale,
    /// whose centre is taken in `1 / scale` (see [`UncertaintySet::at`]).
    pub fn centre(&self) -> Vec<f64> {
        self.at(&alloc::vec![0.0; self.len()])
    }

    /// The nominal point (every parameter at the value the spec gives).
    pub fn nominal(&self) -> Vec<f64> {
        self.parameters.iter().map(Parameter::nominal).collect()
    }

    /// The parameter values at normalised coordinates `delta` in `[-1, 1]^k`:
    /// `centre + delta * half-width`, except for the mass scale `s`, whose reciprocal moves
    /// linearly (`1/s = c + delta h` over `[1/upper, 1/lower]`: the same interval of masses,
    /// parametrised so that the plant, which depends on the mass only through
    /// `M_X^-1 = M_X0^-1 / s`, is affine in `delta` and the LFT exact).
    pub fn at(&self, delta: &[f64]) -> Vec<f64> {
        self.parameters
            .iter()
            .zip(&self.bounds)
            .zip(delta)
            .map(|((p, [lo, hi]), d)| match p {
                Parameter::Mass => {
                    let (a, b) = (1.0 / hi, 1.0 / lo);
                    1.0 / (0.5 * (a + b) + d * 0.5 * (b - a))
                }
                _ => 0.5 * (lo + hi) + d * 0.5 * (hi - lo),
            })
            .collect()
    }

    /// The exact plant at parameter values `values` (one per parameter): the model
    /// re-evaluated on the perturbed configuration, then the actuator gains applied to the
    /// input columns of B_2p, D_2p and the sensors' D_2s.
    pub fn plant(&self, config: &Config, values: &[f64]) -> Result<Matrices, ModelError> {
        let mut c = config.clone();
        let mut gains = alloc::vec![1.0; config.module_count()];
        for (p, &v) in self.parameters.iter().zip(values) {
            match *p {
                Parameter::Stiffness(i) => c.umbilicals[i].stiffness *= v,
                Parameter::Damping(i) => c.umbilicals[i].damping *= v,
                Parameter::ActuatorGain(m) => gains[m] = v,
                Parameter::CmOffset(a) => c.body.cm[a] += v,
                Parameter::Mass => {
                    c.body.mass *= v;
                    c.body.inertia *= v;
                }
            }
        }
        let mut m = Matrices::from_reference(&Reference::new(c)?);
        for (module, g) in gains.iter().enumerate() {
            if *g != 1.0 {
                for j in [2 * module, 2 * module + 1] {
                    for x in [&mut m.b2, &mut m.d2, &mut m.d2_sensor] {
                        x.column_mut(j).scale_mut(*g);
                    }
                }
            }
        }
        Ok(m)
    }

    /// A description of a point: `umbilical 1 stiffness x0.700, cm offset y +0.0100 m, ...`,
    /// listing the parameters away from nominal.
    pub fn describe(&self, values: &[f64]) -> String {
        let parts: Vec<String> = self
            .parameters
            .iter()
            .zip(values)
            .filter(|(p, v)| (**v - p.nominal()).abs() > 1e-12)
            .map(|(p, v)| match p {
                Parameter::CmOffset(_) => format!("{} {v:+.4} m", p.name()),
                _ => format!("{} x{v:.3}", p.name()),
            })
            .collect();
        if parts.is_empty() {
            String::from("the nominal plant")
        } else {
            parts.join(", ")
        }
    }
}
