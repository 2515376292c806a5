//! Stage 3: runtime parameters get values, and the spec becomes a numeric [`Config`].

use std::format;
use std::string::String;
use std::vec::Vec;

use nalgebra::{Matrix3, Vector3};

use super::check::inertia_location;
use super::error::{Location, SpecError, SpecErrorKind, SpecErrors};
use super::{Azimuth, Body, ModuleSpec, Point, Scalar, ScalarValue, Spec, Tensor, UmbilicalSpec};
use crate::config::{Config, Module, RigidBody, Umbilical};
use crate::error::ModelError;
use crate::trig::{sincos_deg, sincos_rad};

struct Resolver<'s, 'f> {
    spec: &'s Spec,
    lookup: &'f dyn Fn(&str) -> Option<f64>,
    context: &'f str,
    errors: Vec<SpecError>,
    /// The scalar that goes furthest towards an overflow of the model ([`Reach`]), where an
    /// overflow is reported: how far (log2), and its location with the runtime parameter
    /// that gave it its value named in the key.
    extreme: Option<(f64, Location)>,
}

/// How a scalar enters [`Config::magnitude_bound`]: lengths and coefficients by their size
/// (a small one only ever multiplies), masses and inertias also by their reciprocal (M_X^-1,
/// eq. 83), azimuths not at all (only their sine and cosine are used).
#[derive(Clone, Copy)]
enum Reach {
    Large,
    Reciprocal,
    None,
}

impl Reach {
    /// log2 of how far `x` can push the bound.
    fn of(self, x: f64) -> f64 {
        let e = if x == 0.0 { 0.0 } else { libm::log2(x.abs()) };
        match self {
            Reach::Large => e.max(0.0),
            Reach::Reciprocal => e.abs(),
            Reach::None => 0.0,
        }
    }
}

impl Resolver<'_, '_> {
    fn scalar(&mut self, s: &Scalar, reach: Reach) -> f64 {
        let x = self.value(s);
        let far = reach.of(x);
        if x.is_finite() && far > 0.0 && self.extreme.as_ref().is_none_or(|(m, _)| far > *m) {
            let mut location = s.location.clone();
            if let Some(name) = s.param() {
                location.key = format!("{} (parameter `{name}` = {x:e})", location.key);
            }
            self.extreme = Some((far, location));
        }
        x
    }

    /// The value of a scalar; for a parameter without a finite value, the error is recorded
    /// and NaN stands in (never returned: [`Spec::resolve`] stops at recorded errors before
    /// it builds anything from the values).
    fn value(&mut self, s: &Scalar) -> f64 {
        match &s.value {
            ScalarValue::Number(x) => *x,
            ScalarValue::Param(name) => match (self.lookup)(name) {
                Some(x) if x.is_finite() => x,
                Some(_) => {
                    self.errors
                        .push(self.spec.error(&s.location, SpecErrorKind::NonFinite));
                    f64::NAN
                }
                None => {
                    let kind = SpecErrorKind::UnknownParameter {
                        name: name.clone(),
                        context: self.context.into(),
                    };
                    self.errors.push(self.spec.error(&s.location, kind));
                    f64::NAN
                }
            },
        }
    }

    fn point(&mut self, p: &Point) -> Vector3<f64> {
        let mut coordinate = |s: &Scalar| self.scalar(s, Reach::Large);
        Vector3::new(coordinate(&p[0]), coordinate(&p[1]), coordinate(&p[2]))
    }

    fn tensor(&mut self, t: &Tensor, scale: Option<&Scalar>) -> Matrix3<f64> {
        let scale = scale.map_or(1.0, |s| self.scalar(s, Reach::Large));
        let mut m = Matrix3::zeros();
        match t {
            Tensor::Isotropic(k) => m.fill_diagonal(self.scalar(k, Reach::Large)),
            Tensor::Diagonal(d) => {
                for (i, k) in d.iter().enumerate() {
                    m[(i, i)] = self.scalar(k, Reach::Large);
                }
            }
            Tensor::Full(rows) => {
                for (i, row) in rows.iter().enumerate() {
                    for (j, k) in row.iter().enumerate() {
                        m[(i, j)] = self.scalar(k, Reach::Large);
                    }
                }
            }
        }
        m * scale
    }

    fn body(&mut self, b: &Body) -> RigidBody {
        let mut inertia = Matrix3::zeros();
        for i in 0..3 {
            for j in 0..3 {
                let (sign, s) = b.inertia.entry(i, j);
                inertia[(i, j)] = sign * self.scalar(s, Reach::Reciprocal);
            }
        }
        RigidBody {
            mass: self.scalar(&b.mass, Reach::Reciprocal),
            cm: self.point(&b.cm),
            inertia,
        }
    }

    fn module(&mut self, m: &ModuleSpec) -> Module {
        let (sin, cos) = match &m.azimuth {
            Azimuth::Degrees(d) => sincos_deg(self.scalar(d, Reach::None)),
            Azimuth::Radians(a) => sincos_rad(self.scalar(a, Reach::None)),
        };
        Module {
            sin,
            cos,
            actuator: self.point(&m.actuator),
            accelerometer: self.point(&m.accelerometer),
            position_sensor: self.point(&m.position_sensor),
        }
    }

    fn umbilical(&mut self, u: &UmbilicalSpec) -> Umbilical {
        Umbilical {
            attach: self.point(&u.attach),
            stiffness: self.tensor(&u.stiffness, u.stiffness_scale.as_ref()),
            damping: self.tensor(&u.damping, u.damping_scale.as_ref()),
        }
    }
}

impl Spec {
    /// The numeric configuration, with each runtime parameter's value from `lookup`.
    ///
    /// `context` says what a parameter must name, for the message when `lookup` has no value
    /// (for example "parameter in `[parameters]` or --set"). Checks the resolved
    /// configuration as the model needs it (each body and the composite: mass > 0, inertia
    /// symmetric positive definite; everything finite; no number of the model beyond f64,
    /// by [`Config::check_overflow`], which does not evaluate the model) and reports a
    /// failure at the key that caused it (an overflow at the scalar that goes furthest
    /// towards it).
    pub fn resolve(
        &self,
        lookup: &dyn Fn(&str) -> Option<f64>,
        context: &str,
    ) -> Result<Config, SpecErrors> {
        let mut r = Resolver {
            spec: self,
            lookup,
            context,
            errors: Vec::new(),
            extreme: None,
        };
        let platform = r.body(&self.platform);
        let payloads: Vec<RigidBody> = self.payloads.iter().map(|p| r.body(&p.body)).collect();
        let disturbance = r.point(&self.disturbance);
        let modules = self.modules.iter().map(|m| r.module(m)).collect();
        let umbilicals = self.umbilicals.iter().map(|u| r.umbilical(u)).collect();
        if !r.errors.is_empty() {
            return Err(SpecErrors::sorted(r.errors));
        }
        self.check_bodies(&platform, &payloads)?;
        let mut bodies = std::vec![platform];
        bodies.extend(payloads);
        let config = Config {
            name: self.name.clone(),
            body: RigidBody::composite(&bodies),
            disturbance,
            modules,
            umbilicals,
            uncertain_umbilical: self.uncertain_umbilical,
        };
        self.check_config(config, r.extreme.map(|(_, l)| l))
    }

    /// Each body on its own, at its own keys (the composite is checked with the
    /// configuration).
    fn check_bodies(&self, platform: &RigidBody, payloads: &[RigidBody]) -> Result<(), SpecErrors> {
        let mut errors = Vec::new();
        let named = core::iter::once(&self.platform).chain(self.payloads.iter().map(|p| &p.body));
        let numeric = core::iter::once(platform).chain(payloads.iter());
        for (spec_body, body) in named.zip(numeric) {
            if body.mass > 0.0 && body.mass < f64::MIN_POSITIVE {
                errors.push(self.error(
                    &spec_body.mass.location,
                    SpecErrorKind::SubnormalMass(body.mass),
                ));
            } else if let Err(e) = body.validate() {
                errors.push(self.body_error(spec_body, e));
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(SpecErrors::sorted(errors))
        }
    }

    /// The composite configuration as the model needs it. The overflow check is on
    /// magnitudes alone (`Config::check_overflow`): the model is not evaluated here. An
    /// overflow is blamed on `extreme`, the scalar that goes furthest towards it.
    fn check_config(
        &self,
        config: Config,
        extreme: Option<Location>,
    ) -> Result<Config, SpecErrors> {
        match config.validate() {
            Ok(()) => Ok(config),
            Err(ModelError::Overflow) => {
                let location = extreme.unwrap_or_else(|| self.platform.location.clone());
                let overflow = SpecErrorKind::Model(ModelError::Overflow);
                Err(SpecErrors(std::vec![self.error(&location, overflow)]))
            }
            Err(e) => Err(SpecErrors(std::vec![self.body_error(&self.platform, e)])),
        }
    }

    /// [`Spec::resolve`] for the CLI: parameters from `overrides` (`--set`) first, then from
    /// the spec's `[parameters]` table. An override that names no parameter of the spec is
    /// an error too (it is almost always a typo).
    pub fn resolve_with(&self, overrides: &[(String, f64)]) -> Result<Config, SpecErrors> {
        let used = self.parameter_names();
        let unused: Vec<SpecError> = overrides
            .iter()
            .filter(|(name, _)| !used.contains(&name.as_str()))
            .map(|(name, _)| SpecError {
                file: self.file.clone(),
                // A command-line value has no position in the file.
                location: Location {
                    key: format!("--set {name}"),
                    ..Location::file()
                },
                kind: SpecErrorKind::UnknownParameter {
                    name: name.clone(),
                    context: if self.parameters.iter().any(|p| &p.name == name) {
                        String::from(
                            "runtime parameter used by this spec (it is declared in [parameters], but no key uses it)",
                        )
                    } else {
                        String::from("runtime parameter used by this spec")
                    },
                },
            })
            .collect();
        if !unused.is_empty() {
            return Err(SpecErrors(unused));
        }
        let lookup = |name: &str| {
            overrides
                .iter()
                .rev()
                .find(|(n, _)| n == name)
                .map(|(_, v)| *v)
                .or_else(|| {
                    self.parameters
                        .iter()
                        .find(|p| p.name == name)
                        .map(|p| p.value)
                })
        };
        self.resolve(&lookup, "parameter in [parameters] or --set")
    }

    fn body_error(&self, body: &Body, e: ModelError) -> SpecError {
        match e {
            ModelError::NonPositiveMass(m) => {
                self.error(&body.mass.location, SpecErrorKind::NonPositiveMass(m))
            }
            ModelError::InertiaNotSymmetric => {
                self.error(&inertia_location(body), SpecErrorKind::InertiaNotSymmetric)
            }
            ModelError::InertiaNotPositiveDefinite => self.error(
                &inertia_location(body),
                SpecErrorKind::InertiaNotPositiveDefinite,
            ),
            other => self.error(&body.location, SpecErrorKind::Model(other)),
        }
    }
}
