//! The TM's equations as symbolic matrices: the same block algebra as the reference
//! evaluator (`glimit_runtime::reference`), built over the [`Graph`] (through [`Alg`]) so
//! that numbers fold, zeros vanish and shared products are computed once.
//!
//! One module per block of the TM, in the order [`build`] runs them: [`mass`] (M_X, eq. 60a,
//! and its closed-form inverse, eq. 83), [`sensors`] (the modules' geometry and sensor rows,
//! eqs. 60d, 69, 74), [`umbilical`] (C_X, K_X and M_X^-1 of them, eqs. 60b-c, 75), [`plant`]
//! (eq. 76) and [`uncertainty`] (eqs. 91-94). The order is the order in which nodes are
//! made, which fixes the ids and so the printed operand order: it is part of the output.
//! [`input`] turns the spec's numbers and names into nodes. The modules import only
//! downwards (`input` <- `mass` <- `sensors`, `umbilical` <- `plant`, `uncertainty`).

pub mod input;
pub mod mass;
pub mod plant;
pub mod sensors;
pub mod umbilical;
pub mod uncertainty;

use glimit_runtime::spec::Spec;

use crate::graph::{Graph, Id};
use crate::sym::{Alg, Mat};

pub use mass::BodyCheck;

/// Every contract matrix of one spec, symbolically.
#[derive(Clone, Debug)]
pub struct Model {
    /// N, the number of actuator modules.
    pub n: usize,
    /// U, the number of umbilicals.
    pub u: usize,
    /// M_X and M_X^-1 of its blocks (eqs. 60a, 83).
    pub mass: mass::MassMatrix,
    /// C_X, K_X and M_X^-1 of them (eqs. 60b-c, 75).
    pub umbilicals: umbilical::Coefficients,
    /// T_X^P, T_X^A, A_1 (eqs. 69, 74).
    pub sensors: sensors::SensorRows,
    /// A_p, B_1p, ... and the sensor outputs (eq. 76).
    pub plant: plant::Plant,
    /// The section 4 factors (eqs. 91-94).
    pub uncertainty: uncertainty::Factors,
    /// The bodies whose mass and inertia `check()` validates at run time.
    pub bodies: Vec<BodyCheck>,
}

impl Model {
    /// Every entry the generated code holds: the contract's matrices, the uncertainty
    /// factors, and the bodies that `check()` validates.
    pub fn entries(&self) -> impl Iterator<Item = Id> + '_ {
        let (m, u, s, p, f) = (
            &self.mass,
            &self.umbilicals,
            &self.sensors,
            &self.plant,
            &self.uncertainty,
        );
        let factors = [
            f.stiffness.as_ref(),
            f.damping.as_ref(),
            Some(&f.cg),
            Some(&f.cg_input),
        ];
        let matrices: Vec<&Mat> = [
            &m.mass_matrix,
            &u.damping_matrix,
            &u.stiffness_matrix,
            &u.minv_k,
            &u.minv_c,
            &s.position_sensor,
            &s.accel_sensor,
            &s.accel_base,
            &p.a,
            &p.b1,
            &p.b2,
            &p.c,
            &p.d1,
            &p.d2,
            &p.c_sensor,
            &p.d1_sensor,
            &p.d2_sensor,
        ]
        .into_iter()
        .chain(factors.into_iter().flatten().flat_map(|(l, r)| [l, r]))
        .chain(self.bodies.iter().map(|b| &b.inertia))
        .collect();
        let masses = self.bodies.iter().map(|b| b.mass);
        matrices
            .into_iter()
            .flat_map(|x| x.e.iter().copied())
            .chain(masses)
    }
}

/// Builds every matrix of the contract for `spec`.
pub fn build(g: &mut Graph, spec: &Spec) -> Model {
    let (body, bodies) = mass::bodies(g, spec);
    let disturbance = input::point(g, &spec.disturbance);
    let modules = sensors::geometry(g, &spec.modules);
    let umbilical_geometry = umbilical::geometry(g, &spec.umbilicals);
    let alg = &mut Alg { g };
    let mass = mass::MassMatrix::new(alg, &body);
    let umbilicals = umbilical::Coefficients::new(alg, &umbilical_geometry, &body, &mass);
    let lower_b1 = plant::lower_b1(alg, &disturbance, &body, &mass);
    let sensors = sensors::SensorRows::new(alg, &modules, &body, &mass);
    let plant = plant::Plant::new(alg, &umbilicals, &sensors, lower_b1);
    let uncertainty = uncertainty::Factors::new(
        alg,
        spec.uncertain_umbilical,
        &umbilical_geometry,
        &umbilicals,
        &modules,
        &body,
        &mass,
    );
    Model {
        n: modules.len(),
        u: umbilical_geometry.len(),
        mass,
        umbilicals,
        sensors,
        plant,
        uncertainty,
        bodies,
    }
}
