//! Stage 2: cross-checks of a read spec that need more than one value: at least one module,
//! symmetric inertia matrices, and positive-definite inertias (each body's and the
//! composite's) wherever the mass properties are numeric.

use std::format;
use std::vec::Vec;

use nalgebra::{Matrix3, Vector3};

use super::error::{Location, SpecError, SpecErrorKind, SpecErrors};
use super::{Body, Inertia, Spec};
use crate::config::{RigidBody, validate_inertia};
use crate::error::ModelError;

pub(super) fn check(spec: &Spec) -> Result<(), SpecErrors> {
    let mut errors = Vec::new();
    if spec.modules.is_empty() {
        let root = Location {
            line: 1,
            col: 1,
            key: "module".into(),
        };
        errors.push(spec.error(&root, SpecErrorKind::NoModules));
    }
    let bodies: Vec<&Body> = core::iter::once(&spec.platform)
        .chain(spec.payloads.iter().map(|p| &p.body))
        .collect();
    let mut numeric = Vec::new();
    for body in &bodies {
        let symmetric = check_symmetry(spec, body, &mut errors);
        if let Some(rigid) = numeric_body(body) {
            if symmetric && let Err(e) = validate_inertia(&rigid.inertia) {
                errors.push(spec.error(&inertia_location(body), inertia_error(e)));
            }
            numeric.push(rigid);
        }
    }
    // The composite of valid bodies is valid in exact arithmetic; check it anyway, since
    // that is what the model inverts.
    if errors.is_empty() && numeric.len() == bodies.len() && bodies.len() > 1 {
        let composite = RigidBody::composite(&numeric);
        if let Err(e) = composite.validate() {
            errors.push(spec.error(&inertia_location(&spec.platform), inertia_error(e)));
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(SpecErrors::sorted(errors))
    }
}

fn inertia_error(e: ModelError) -> SpecErrorKind {
    match e {
        ModelError::InertiaNotSymmetric => SpecErrorKind::InertiaNotSymmetric,
        ModelError::InertiaNotPositiveDefinite => SpecErrorKind::InertiaNotPositiveDefinite,
        ModelError::NonPositiveMass(m) => SpecErrorKind::NonPositiveMass(m),
        other => SpecErrorKind::Model(other),
    }
}

/// Where a body's inertia is written.
pub(super) fn inertia_location(body: &Body) -> Location {
    let first = &body.inertia.entry(0, 0).1.location;
    Location {
        line: first.line,
        col: first.col,
        key: format!("{}.inertia", body.location.key),
    }
}

/// A full-matrix inertia must be symmetric: equal numbers, or the same parameter.
fn check_symmetry(spec: &Spec, body: &Body, errors: &mut Vec<SpecError>) -> bool {
    let Inertia::Matrix(m) = &body.inertia else {
        return true;
    };
    let scale = m
        .iter()
        .flatten()
        .filter_map(|s| s.number())
        .fold(0.0_f64, |a, x| a.max(x.abs()));
    let mut ok = true;
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        {
            let (upper, lower) = (&m[i][j], &m[j][i]);
            let same = match (upper.number(), lower.number()) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-12 * scale,
                _ => upper.param().is_some() && upper.param() == lower.param(),
            };
            if !same {
                errors.push(spec.error(&lower.location, SpecErrorKind::InertiaNotSymmetric));
                ok = false;
            }
        }
    }
    ok
}

/// The body with numbers only, if none of its mass properties is a runtime parameter.
fn numeric_body(body: &Body) -> Option<RigidBody> {
    let mass = body.mass.number()?;
    let cm = Vector3::new(
        body.cm[0].number()?,
        body.cm[1].number()?,
        body.cm[2].number()?,
    );
    let mut inertia = Matrix3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            let (sign, s) = body.inertia.entry(i, j);
            inertia[(i, j)] = sign * s.number()?;
        }
    }
    Some(RigidBody { mass, cm, inertia })
}
