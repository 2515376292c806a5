//! Every contract matrix of one model, dynamically sized: what the exporters and the CLI
//! print, for a model of any N and U.
//!
//! The fields are named by the contract keys of [`crate::contract`], and everything that
//! lists them ([`Matrices::named`], [`Matrices::named_factors`], the sizes) goes through the
//! contract's table by key: [`Matrices::get`] and [`UncertaintyMatrices::get`] are the one
//! place where a key meets its field.

use alloc::vec::Vec;

use nalgebra::{DMatrix, Dim, Matrix, RawStorage};

use crate::contract::{self, Entry, Factor};
use crate::model::IsolatorModel;
use crate::reference::Reference;

/// A left and a right uncertainty factor.
#[derive(Clone, Debug, PartialEq)]
pub struct FactorPair {
    /// The left factor.
    pub left: DMatrix<f64>,
    /// The right factor.
    pub right: DMatrix<f64>,
}

/// The section 4 factors, by contract name (`uncertainty.stiffness`, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct UncertaintyMatrices {
    /// `uncertainty.stiffness` (12x3, 3x12), eq. (91).
    pub stiffness: Option<FactorPair>,
    /// `uncertainty.damping` (12x3, 3x12), eq. (92).
    pub damping: Option<FactorPair>,
    /// `uncertainty.cg` (12x3U, 3Ux12), eq. (93), errata E10.
    pub cg: FactorPair,
    /// `uncertainty.cg_input` (12x6, 6x2N), eq. (94).
    pub cg_input: FactorPair,
}

/// Every matrix of `model-output.md`, by its contract name.
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // each field is the contract key of the same name
pub struct Matrices {
    pub mass_matrix: DMatrix<f64>,
    pub damping_matrix: DMatrix<f64>,
    pub stiffness_matrix: DMatrix<f64>,
    pub minv_k: DMatrix<f64>,
    pub minv_c: DMatrix<f64>,
    pub position_sensor: DMatrix<f64>,
    pub accel_sensor: DMatrix<f64>,
    pub accel_base: DMatrix<f64>,
    pub a: DMatrix<f64>,
    pub b1: DMatrix<f64>,
    pub b2: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d1: DMatrix<f64>,
    pub d2: DMatrix<f64>,
    pub c_sensor: DMatrix<f64>,
    pub d1_sensor: DMatrix<f64>,
    pub d2_sensor: DMatrix<f64>,
    pub uncertainty: UncertaintyMatrices,
}

fn dynamic<T, R, C, S>(m: &Matrix<T, R, C, S>) -> DMatrix<f64>
where
    T: nalgebra::Scalar + Copy + Into<f64>,
    R: Dim,
    C: Dim,
    S: RawStorage<T, R, C>,
{
    DMatrix::from_iterator(m.nrows(), m.ncols(), m.iter().map(|x| (*x).into()))
}

fn pair<T, R1, C1, S1, R2, C2, S2>(
    left: &Matrix<T, R1, C1, S1>,
    right: &Matrix<T, R2, C2, S2>,
) -> FactorPair
where
    T: nalgebra::Scalar + Copy + Into<f64>,
    R1: Dim,
    C1: Dim,
    S1: RawStorage<T, R1, C1>,
    R2: Dim,
    C2: Dim,
    S2: RawStorage<T, R2, C2>,
{
    FactorPair {
        left: dynamic(left),
        right: dynamic(right),
    }
}

/// `get` by contract key (and, with `mut`, a private `get_mut`) for a struct of
/// `DMatrix<f64>` fields named by their contract keys, from one list of the fields: the one
/// place where a key meets its field (here and in `truth::Linearization`).
macro_rules! by_key {
    ($(#[$doc:meta])* $ty:ident { $($field:ident)* }) => {
        impl $ty {
            $(#[$doc])*
            pub fn get(&self, key: &str) -> Option<&nalgebra::DMatrix<f64>> {
                $(if key == stringify!($field) {
                    return Some(&self.$field);
                })*
                None
            }
        }
    };
    ($(#[$doc:meta])* $ty:ident { $($field:ident)* } mut) => {
        $crate::matrices::by_key!($(#[$doc])* $ty { $($field)* });

        impl $ty {
            fn get_mut(&mut self, key: &str) -> Option<&mut nalgebra::DMatrix<f64>> {
                $(if key == stringify!($field) {
                    return Some(&mut self.$field);
                })*
                None
            }
        }
    };
}
pub(crate) use by_key;

by_key!(
    /// The plain matrix of a contract key (`"minv_k"`), `None` for a key of no matrix.
    Matrices {
        mass_matrix damping_matrix stiffness_matrix minv_k minv_c position_sensor accel_sensor
        accel_base a b1 b2 c d1 d2 c_sensor d1_sensor d2_sensor
    } mut
);

impl Matrices {
    /// The matrices of the reference evaluator, for any N and U, each of the contract's
    /// size.
    pub fn from_reference(r: &Reference) -> Matrices {
        let mut m = Matrices::zeros(r.module_count(), r.umbilical_count());
        m.mass_matrix.copy_from(&r.mass_matrix());
        m.damping_matrix.copy_from(&r.damping_matrix());
        m.stiffness_matrix.copy_from(&r.stiffness_matrix());
        m.minv_k.copy_from(&r.minv_k());
        m.minv_c.copy_from(&r.minv_c());
        r.fill_position_sensor(&mut m.position_sensor);
        r.fill_accel_sensor(&mut m.accel_sensor);
        r.fill_accel_base(&mut m.accel_base);
        m.a.copy_from(&r.a());
        m.b1.copy_from(&r.b1());
        r.fill_b2(&mut m.b2);
        r.fill_c(&mut m.c);
        r.fill_d1(&mut m.d1);
        r.fill_d2(&mut m.d2);
        r.fill_c_sensor(&mut m.c_sensor);
        r.fill_d1_sensor(&mut m.d1_sensor);
        r.fill_d2_sensor(&mut m.d2_sensor);
        let u = &mut m.uncertainty;
        r.fill_cg_uncertainty(&mut u.cg.left, &mut u.cg.right);
        u.cg_input.left.copy_from(&r.cg_input_left());
        r.fill_cg_input_right(&mut u.cg_input.right);
        u.stiffness = r.stiffness_uncertainty().map(|(l, rr)| pair(&l, &rr));
        u.damping = r.damping_uncertainty().map(|(l, rr)| pair(&l, &rr));
        m
    }

    /// Every matrix zero, of the contract's size for N modules and U umbilicals; the
    /// optional factors absent.
    fn zeros(modules: usize, umbilicals: usize) -> Matrices {
        let empty = || DMatrix::zeros(0, 0);
        let mut m = Matrices {
            mass_matrix: empty(),
            damping_matrix: empty(),
            stiffness_matrix: empty(),
            minv_k: empty(),
            minv_c: empty(),
            position_sensor: empty(),
            accel_sensor: empty(),
            accel_base: empty(),
            a: empty(),
            b1: empty(),
            b2: empty(),
            c: empty(),
            d1: empty(),
            d2: empty(),
            c_sensor: empty(),
            d1_sensor: empty(),
            d2_sensor: empty(),
            uncertainty: UncertaintyMatrices {
                stiffness: None,
                damping: None,
                cg: FactorPair::zeros(&factor("cg"), modules, umbilicals),
                cg_input: FactorPair::zeros(&factor("cg_input"), modules, umbilicals),
            },
        };
        for e in &contract::MATRICES {
            let (rows, cols) = (
                e.rows.of(modules, umbilicals),
                e.cols.of(modules, umbilicals),
            );
            *m.get_mut(e.key).unwrap_or_else(|| missing(e.key)) = DMatrix::zeros(rows, cols);
        }
        m
    }

    /// The matrices of any [`IsolatorModel`], converted to `f64`.
    pub fn from_model<M, const NU: usize, const NY: usize, const NS: usize, const NG: usize>(
        model: &M,
    ) -> Matrices
    where
        M: IsolatorModel<NU, NY, NS, NG>,
    {
        let ss = model.state_space();
        let so = model.sensor_output();
        let un = model.uncertainty();
        Matrices {
            mass_matrix: dynamic(&model.mass_matrix()),
            damping_matrix: dynamic(&model.damping_matrix()),
            stiffness_matrix: dynamic(&model.stiffness_matrix()),
            minv_k: dynamic(&model.minv_k()),
            minv_c: dynamic(&model.minv_c()),
            position_sensor: dynamic(&model.position_sensor()),
            accel_sensor: dynamic(&model.accel_sensor()),
            accel_base: dynamic(&model.accel_base()),
            a: dynamic(&ss.a),
            b1: dynamic(&ss.b1),
            b2: dynamic(&ss.b2),
            c: dynamic(&ss.c),
            d1: dynamic(&ss.d1),
            d2: dynamic(&ss.d2),
            c_sensor: dynamic(&so.c),
            d1_sensor: dynamic(&so.d1),
            d2_sensor: dynamic(&so.d2),
            uncertainty: UncertaintyMatrices {
                stiffness: un.stiffness.map(|f| pair(&f.left, &f.right)),
                damping: un.damping.map(|f| pair(&f.left, &f.right)),
                cg: pair(&un.cg.left, &un.cg.right),
                cg_input: pair(&un.cg_input.left, &un.cg_input.right),
            },
        }
    }

    /// The plain matrices with their contract entries, in contract order.
    pub fn entries(&self) -> impl Iterator<Item = (&'static Entry, &DMatrix<f64>)> {
        contract::MATRICES
            .iter()
            .map(|e| (e, self.get(e.key).unwrap_or_else(|| missing(e.key))))
    }

    /// The plain matrices in contract order, with their contract keys.
    pub fn named(&self) -> Vec<(&'static str, &DMatrix<f64>)> {
        self.entries().map(|(e, m)| (e.key, m)).collect()
    }

    /// The uncertainty factors present, with their contract entries, in contract order
    /// (the stiffness and damping factors exist only with an uncertain umbilical).
    pub fn factor_entries(&self) -> impl Iterator<Item = (&'static Factor, &FactorPair)> {
        contract::FACTORS
            .iter()
            .filter_map(|f| self.uncertainty.get(f.key).map(|pair| (f, pair)))
    }

    /// The uncertainty factors present in contract order, with their contract keys
    /// (`stiffness`, ...).
    pub fn named_factors(&self) -> Vec<(&'static str, &FactorPair)> {
        self.factor_entries()
            .map(|(f, pair)| (f.key, pair))
            .collect()
    }

    /// N, from the size of `b2`.
    pub fn module_count(&self) -> usize {
        self.b2.ncols() / 2
    }
}

impl UncertaintyMatrices {
    /// The factor pair of a contract key under `uncertainty` (`"cg"`), `None` when the
    /// model has none (`stiffness` and `damping` without an uncertain umbilical) or the key
    /// names no factor.
    pub fn get(&self, key: &str) -> Option<&FactorPair> {
        match key {
            "stiffness" => self.stiffness.as_ref(),
            "damping" => self.damping.as_ref(),
            "cg" => Some(&self.cg),
            "cg_input" => Some(&self.cg_input),
            _ => None,
        }
    }
}

impl FactorPair {
    /// Both factors zero, of the contract's sizes: left 12 x Delta, right Delta x the
    /// right factor's columns.
    fn zeros(f: &Factor, modules: usize, umbilicals: usize) -> FactorPair {
        let inner = f.inner.of(modules, umbilicals);
        FactorPair {
            left: DMatrix::zeros(12, inner),
            right: DMatrix::zeros(inner, f.right_cols.of(modules, umbilicals)),
        }
    }
}

/// The contract's factor of a key.
fn factor(key: &str) -> Factor {
    *contract::FACTORS
        .iter()
        .find(|f| f.key == key)
        .unwrap_or_else(|| missing(key))
}

/// A key of the contract with no field here, or the reverse: the two lists disagree, which
/// the tests below rule out.
#[cold]
fn missing(key: &str) -> ! {
    panic!("the contract key `{key}` names no field of `Matrices`")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, Module, RigidBody, Umbilical};
    use alloc::string::String;
    use nalgebra::{Matrix3, Vector3};

    /// N modules on a ring of radius `arm`, U umbilicals of stiffness `k`, mass `mass`.
    fn config(n: usize, u: usize, mass: f64, arm: f64, k: f64) -> Config {
        let modules = (0..n)
            .map(|m| {
                let phi = core::f64::consts::TAU * m as f64 / n as f64;
                let (s, c) = (libm::sin(phi), libm::cos(phi));
                let at = |r: f64, z: f64| Vector3::new(r * c, r * s, z);
                Module {
                    sin: libm::sin(phi + 1.5),
                    cos: libm::cos(phi + 1.5),
                    actuator: at(arm, 0.0),
                    accelerometer: at(0.9 * arm, 0.1 * arm),
                    position_sensor: at(1.1 * arm, -0.1 * arm),
                }
            })
            .collect();
        let umbilicals = (0..u)
            .map(|i| Umbilical {
                attach: Vector3::new(0.5 * arm, -0.3 * arm * i as f64, -0.1 * arm),
                stiffness: Matrix3::new(k, 0.1 * k, 0.0, 0.1 * k, 0.8 * k, 0.0, 0.0, 0.0, 1.2 * k),
                damping: Matrix3::identity() * 0.02 * k,
            })
            .collect();
        Config {
            name: String::from("test"),
            body: RigidBody {
                mass,
                cm: Vector3::new(0.01, -0.02, 0.3) * arm,
                inertia: Matrix3::new(0.5, 0.01, 0.0, 0.01, 0.6, 0.02, 0.0, 0.02, 0.9) * mass,
            },
            disturbance: Vector3::new(0.05, 0.02, 0.1) * arm,
            modules,
            umbilicals,
            uncertain_umbilical: (u > 0).then_some(0),
        }
    }

    fn matrices(c: Config) -> Matrices {
        Matrices::from_reference(&Reference::new(c).expect("valid configuration"))
    }

    #[test]
    fn every_contract_key_names_one_field_in_contract_order() {
        let m = matrices(config(3, 2, 25.0, 0.2, 10.0));
        let keys: Vec<&str> = m.named().into_iter().map(|(k, _)| k).collect();
        let contract: Vec<&str> = contract::MATRICES.iter().map(|e| e.key).collect();
        assert_eq!(keys, contract);
        // Seventeen different fields: no key is paired with another's matrix.
        let fields: Vec<*const DMatrix<f64>> =
            m.named().into_iter().map(|(_, x)| x as *const _).collect();
        for (i, f) in fields.iter().enumerate() {
            assert!(!fields[..i].contains(f), "{} shares a field", keys[i]);
        }
        assert_eq!(m.get("a").map(|a| a.shape()), Some((12, 12)));
        assert!(m.get("uncertainty").is_none() && m.get("A").is_none());
        let factors: Vec<&str> = m.named_factors().into_iter().map(|(k, _)| k).collect();
        let all: Vec<&str> = contract::FACTORS.iter().map(|f| f.key).collect();
        assert_eq!(factors, all);
    }

    #[test]
    fn sizes_are_the_contracts_for_any_n_and_u() {
        for (n, u) in [(1, 0), (3, 2), (4, 1), (6, 4)] {
            let m = matrices(config(n, u, 25.0, 0.2, 10.0));
            for (e, x) in m.entries() {
                assert_eq!(x.shape(), (e.rows.of(n, u), e.cols.of(n, u)), "{}", e.key);
            }
            for (f, pair) in m.factor_entries() {
                let inner = f.inner.of(n, u);
                assert_eq!(pair.left.shape(), (12, inner), "{}", f.key);
                assert_eq!(
                    pair.right.shape(),
                    (inner, f.right_cols.of(n, u)),
                    "{}",
                    f.key
                );
            }
            let expected = if u > 0 { 4 } else { 2 };
            assert_eq!(m.named_factors().len(), expected, "N = {n}, U = {u}");
        }
    }

    /// The largest |entry| of every matrix and factor.
    fn largest(m: &Matrices) -> f64 {
        let plain = m.named().into_iter().flat_map(|(_, x)| x.iter().copied());
        let factors = m.named_factors().into_iter().flat_map(|(_, f)| {
            f.left
                .iter()
                .chain(f.right.iter())
                .copied()
                .collect::<Vec<_>>()
        });
        plain.chain(factors).fold(0.0, |a: f64, x| a.max(x.abs()))
    }

    #[test]
    fn the_overflow_bound_bounds_every_entry() {
        // Across 600 decades of arms, masses and stiffnesses: whatever passes the check is
        // finite and below the bound, and what the bound rejects is near (within the bound's
        // constants of) overflow.
        let (mut passed, mut rejected) = (0, 0);
        for arm_exp in [-100, -3, 0, 3, 30, 60, 70, 75, 80, 150, 300] {
            for mass_exp in [-150, -100, -10, 0, 10, 100, 150] {
                for k_exp in [-100, 0, 50, 100, 200, 300] {
                    let c = config(
                        3,
                        2,
                        libm::pow(10.0, f64::from(mass_exp)),
                        libm::pow(10.0, f64::from(arm_exp)),
                        libm::pow(10.0, f64::from(k_exp)),
                    );
                    let bound = c.magnitude_bound(&Vector3::zeros());
                    match Reference::new(c) {
                        Ok(r) => {
                            passed += 1;
                            let top = largest(&Matrices::from_reference(&r));
                            assert!(top.is_finite(), "{arm_exp} {mass_exp} {k_exp}");
                            assert!(
                                libm::log2(top) <= bound,
                                "{arm_exp} {mass_exp} {k_exp}: 2^{} > 2^{bound}",
                                libm::log2(top)
                            );
                        }
                        Err(e) => {
                            rejected += 1;
                            assert!(
                                matches!(e, crate::ModelError::Overflow)
                                    || matches!(e, crate::ModelError::InertiaNotPositiveDefinite),
                                "{arm_exp} {mass_exp} {k_exp}: {e}"
                            );
                        }
                    }
                }
            }
        }
        // Both outcomes occur: the grid spans the bound's limit.
        assert!(
            passed > 0 && rejected > 0,
            "{passed} passed, {rejected} rejected"
        );
    }

    #[test]
    fn the_overflow_bound_holds_for_independent_magnitudes_and_attitudes() {
        // The grid above moves the inertia with the mass and the centre of mass with the
        // arms, at rest. Here every ingredient has its own magnitude (10^-160 to 10^160),
        // and the attitude too: whatever the check passes at `theta` evaluates finite and
        // below the bound there.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut passed, mut rejected) = (0, 0);
        for _ in 0..4000 {
            let mut magnitude = || libm::pow(10.0, -160.0 + 320.0 * uniform());
            let (mass, arm, k) = (magnitude(), magnitude(), magnitude());
            let (inertia, cm, damping, th) = (magnitude(), magnitude(), magnitude(), magnitude());
            let (n, u) = (1 + (uniform() * 6.0) as usize, (uniform() * 4.0) as usize);
            let mut c = config(n, u, mass, arm, k);
            c.body.inertia = c.body.inertia / mass * inertia;
            c.body.cm = c.body.cm / arm * cm;
            for x in &mut c.umbilicals {
                x.damping = Matrix3::identity() * damping;
            }
            let theta = if uniform() < 0.3 {
                Vector3::zeros()
            } else {
                Vector3::new(th, -0.5 * th, 0.3 * th)
            };
            let bound = c.magnitude_bound(&theta);
            match Reference::new(c).and_then(|r| r.at_attitude(theta)) {
                Ok(r) => {
                    passed += 1;
                    let top = largest(&Matrices::from_reference(&r));
                    assert!(
                        top.is_finite() && libm::log2(top) <= bound,
                        "M {mass:e}, arm {arm:e}, K {k:e}, I {inertia:e}, r_c {cm:e}, \
                         C {damping:e}, theta {th:e}: 2^{} against 2^{bound}",
                        libm::log2(top)
                    );
                }
                Err(e) => {
                    rejected += 1;
                    assert!(
                        matches!(
                            e,
                            crate::ModelError::Overflow
                                | crate::ModelError::InertiaNotPositiveDefinite
                        ),
                        "{e}"
                    );
                }
            }
        }
        assert!(
            passed > 100 && rejected > 100,
            "{passed} passed, {rejected} rejected"
        );
    }

    #[test]
    fn the_overflow_check_refuses_no_physical_isolator() {
        // The direction in which the check's verdict could be wrong for a user: a refusal of
        // an isolator of any plausible size, in any plausible units (grams and millimetres
        // included), at any plausible attitude.
        for mass in [1e-3, 1.0, 25.0, 1e3, 1e6] {
            for arm in [1e-3, 0.2, 1.0, 1e3] {
                for k in [1e-3, 10.0, 1e5, 1e9] {
                    for n in [1, 3, 8] {
                        let c = config(n, 2, mass, arm, k);
                        let r = Reference::new(c)
                            .and_then(|r| r.at_attitude(Vector3::new(0.1, -0.2, 3.0)));
                        assert!(r.is_ok(), "M {mass}, arm {arm}, K {k}, N {n}: {r:?}");
                    }
                }
            }
        }
        // The documented margin: an arm of 1e70 m with unit mass, inertia and stiffness.
        let mut c = config(3, 2, 1.0, 1e70, 1.0);
        c.body.inertia = Matrix3::identity();
        assert_eq!(c.validate(), Ok(()));
    }

    #[test]
    fn a_state_matrix_of_the_wrong_shape_is_a_shape_error() {
        let mut m = matrices(config(3, 2, 25.0, 0.2, 10.0));
        assert!(m.modes().is_ok());
        m.a = DMatrix::zeros(3, 12);
        let e = m.modes().expect_err("a 3x12 state matrix");
        assert_eq!(alloc::format!("{e}"), "the state matrix is 3x12, not 12x12");
    }

    #[test]
    fn overflow_is_found_without_evaluating() {
        let mut c = config(3, 2, 25.0, 0.2, 10.0);
        assert!(c.magnitude_bound(&Vector3::zeros()) < 40.0);
        assert_eq!(c.check_overflow(&Vector3::zeros()), Ok(()));
        // An attitude so large that the TM's attitude terms overflow.
        assert_eq!(
            c.check_overflow(&Vector3::new(1e300, 0.0, 0.0)),
            Err(crate::ModelError::Overflow)
        );
        c.umbilicals[1].attach.x = -0.11e308;
        assert_eq!(c.validate(), Err(crate::ModelError::Overflow));
        let mut c = config(3, 2, 25.0, 0.2, 10.0);
        c.body.mass = 1e-300;
        c.body.inertia = Matrix3::identity();
        assert_eq!(c.validate(), Err(crate::ModelError::Overflow));
        let r = Reference::new(config(3, 2, 25.0, 0.2, 10.0)).unwrap();
        assert!(
            r.at_attitude(Vector3::new(0.0, 1e300, 0.0))
                .is_err_and(|e| e == crate::ModelError::Overflow)
        );
    }
}
