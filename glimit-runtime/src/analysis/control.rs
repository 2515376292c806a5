//! The g-LIMIT control loops, in decoupled rigid-body coordinates (TM section 5): a
//! relative-position PI loop on the position sensors and an acceleration loop on the
//! accelerometers that feeds back the integrated (inertial-velocity, "sky-hook") signal.
//!
//! Sensor outputs are mapped to the six DOF with the sensor matrices: `X^ = pinv(T_X^P) dP`
//! (eq. 74) and `a^ = pinv(T_X^A) A` (eq. 69, the platform's inertial acceleration). The
//! commanded generalized acceleration `a_cmd` goes to the 2N actuator forces through the
//! actuator map: `u = pinv(B_2l) a_cmd`, B_2l the lower half of B_2p (least squares, minimum
//! norm, when 2N > 6). The controller, per DOF:
//!
//! ```text
//! v' = a^ - w_leak v          (leaky integral of the inertial acceleration)
//! z' = X^                     (integral of the relative position)
//! a_cmd = -(c v + kp X^ + ki z)
//! ```
//!
//! with `c = 2 pi f_a` (the acceleration loop: inertial damping, which rolls the
//! transmissibility off at 20 dB/decade), `kp = 2 pi f_p c` (so that the isolation corner
//! `kp / c` sits at `f_p`, below which base motion passes through and the platform follows
//! the base within its rattlespace) and `ki = kp 2 pi f_p / 4`. The position loop also
//! cancels the umbilicals' stiffness with the model (`a_cmd += M_X^-1 K_X X^`), without which
//! the umbilical spring, not the position loop, would set the isolation corner.
//!
//! The controller reads only its own states and the position sensors, so the closed loop has
//! no algebraic loop through the accelerometers' feedthrough.
//!
//! ```
//! # #[cfg(feature = "spec")] {
//! use glimit_runtime::analysis::control::{ClosedLoop, Controller, Gains, Loops};
//! use glimit_runtime::{Matrices, Reference};
//!
//! # let spec = glimit_runtime::spec::Spec::from_path("../specs/glimit.toml".as_ref()).unwrap();
//! # let config = spec.resolve_with(&[]).unwrap();
//! let m = Matrices::from_reference(&Reference::new(config).unwrap());
//! // The TM-like hand-tuned gains, both loops closed: 12 plant and 12 controller states.
//! let k = Controller::design(&m, &Gains::default(), Loops::BOTH).unwrap();
//! assert_eq!((k.ac.nrows(), k.bc.ncols(), k.cc.nrows()), (12, 12, 6));
//! let cl = ClosedLoop::new(&m, &k);
//! let eig = cl.eigenvalues().unwrap();
//! assert_eq!(eig.len(), 24);
//! // The closed loop is stable: every eigenvalue in the open left half-plane.
//! assert!(eig.iter().all(|l| l.re < 0.0));
//! # }
//! ```

use alloc::vec::Vec;

use nalgebra::DMatrix;

use crate::matrices::Matrices;

/// Controller gains from bandwidths (the `[control]` table of a spec, or code).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// f_p (Hz): the isolation corner set by the relative-position loop.
    pub position_hz: f64,
    /// f_a (Hz): the inertial damping of the acceleration loop, `c = 2 pi f_a`.
    pub acceleration_hz: f64,
    /// f_leak (Hz): corner of the leaky integrator of the acceleration loop.
    pub leak_hz: f64,
    /// kappa: the fraction of the modelled umbilical stiffness `M_X^-1 K_X` the position
    /// loop cancels (0 = none, 1 = all of it).
    pub cancellation: f64,
}

impl Default for Gains {
    /// The hand-tuned g-LIMIT-like gains of the TM's section 5 runs: the isolation corner at
    /// 0.008 Hz (the goal's 0.01 Hz with a margin), a 1 Hz acceleration loop, a 0.1 mHz leak
    /// and full stiffness cancellation. Tuned to the nominal model and not robust to softer
    /// umbilicals; the analysis' default controller is the robust design of
    /// `analysis::robust::design` (feature `std`).
    fn default() -> Self {
        Gains {
            position_hz: 0.008,
            acceleration_hz: 1.0,
            leak_hz: 1e-4,
            cancellation: 1.0,
        }
    }
}

/// Which loops are closed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Loops {
    /// The acceleration (sky-hook) loop.
    pub acceleration: bool,
    /// The relative-position PI loop.
    pub position: bool,
}

impl Loops {
    /// Both open.
    pub const OFF: Loops = Loops {
        acceleration: false,
        position: false,
    };
    /// Acceleration loop only.
    pub const ACCELERATION: Loops = Loops {
        acceleration: true,
        position: false,
    };
    /// Both closed.
    pub const BOTH: Loops = Loops {
        acceleration: true,
        position: true,
    };
}

/// A linear controller `xc' = Ac xc + Bc y_s`, `u = Cc xc + Dc y_s`, with the sensor outputs
/// `y_s = [dP; A]` (4N) as input and the 2N actuator forces as output: the g-LIMIT loops
/// ([`Controller::design`], 12 states `[v; z]`) or any other, such as the model-based
/// reference of `analysis::robust::design::reference` (`Dc` zero on the accelerometers).
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // the four matrices of the state-space form above
pub struct Controller {
    pub ac: DMatrix<f64>,
    pub bc: DMatrix<f64>,
    pub cc: DMatrix<f64>,
    pub dc: DMatrix<f64>,
}

/// Why a controller cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// Fewer than three modules: 2N < 6 actuators cannot command six DOF.
    #[error(
        "{0} module{s} give{v} {n} actuator inputs, fewer than the 6 DOF",
        s = if *.0 == 1 { "" } else { "s" },
        v = if *.0 == 1 { "s" } else { "" },
        n = 2 * .0
    )]
    TooFewActuators(usize),
    /// A sensor or actuator map is rank-deficient: a rigid-body direction it does not reach.
    #[error("{0}: the six DOF cannot be resolved")]
    RankDeficient(Unreached),
}

/// The singular value, relative to the largest, below which a map is taken as rank-deficient.
pub const RANK_RELATIVE: f64 = 1e-9;

/// The rigid-body coordinates `X = [x y z theta_x theta_y theta_z]` as messages name them.
const DOF: [&str; 6] = [
    "translation along x",
    "translation along y",
    "translation along z",
    "rotation about x (theta_x)",
    "rotation about y (theta_y)",
    "rotation about z (theta_z)",
];

/// A rigid-body direction one of the controller's maps does not reach: a motion the position
/// sensors or the accelerometers cannot see (a null vector of T_X^P or T_X^A), or one along
/// which the actuators do no work (a null vector of `(M_X B_2p)^T`, B_2p's lower half).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unreached {
    /// The map's name in messages (`position-sensor`, `accelerometer`, `actuator`).
    pub map: &'static str,
    /// Its rank (below 6), counting singular values above [`RANK_RELATIVE`] of the largest.
    pub rank: usize,
    /// The unreached direction in `X`, a unit vector (its largest entry positive).
    pub direction: [f64; 6],
}

impl Unreached {
    /// The rigid-body coordinate the direction is (index into `X`), when one holds at least
    /// 99 % of it; `None` for a mixture.
    pub fn axis(&self) -> Option<usize> {
        (0..6).find(|&i| self.direction[i] * self.direction[i] >= 0.99)
    }

    /// `T_X^P`, `T_X^A` or `B_2p`: the TM's symbol of the map.
    pub fn symbol(&self) -> &'static str {
        match self.map {
            "position-sensor" => "T_X^P (eq. 74)",
            "accelerometer" => "T_X^A (eq. 69)",
            _ => "B_2p (eq. 76)",
        }
    }
}

impl core::fmt::Display for Unreached {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let verb = match self.map {
            "position-sensor" => "the position sensors cannot see",
            "accelerometer" => "the accelerometers cannot sense",
            _ => "the actuators cannot drive",
        };
        match self.axis() {
            Some(i) => write!(f, "{verb} the platform's {}", DOF[i])?,
            // The SVD found no direction (it did not converge): say so, not a NaN vector.
            None if self.direction.iter().any(|x| !x.is_finite()) => write!(
                f,
                "{verb} every rigid-body direction (the SVD did not converge)"
            )?,
            None => {
                write!(
                    f,
                    "{verb} the platform along [x y z theta_x theta_y theta_z] = ["
                )?;
                for (i, c) in self.direction.iter().enumerate() {
                    write!(f, "{}{c:.3}", if i == 0 { "" } else { ", " })?;
                }
                write!(f, "]")?;
            }
        }
        write!(
            f,
            ": the {} map {} has rank {} of 6",
            self.map,
            self.symbol(),
            self.rank
        )
    }
}

/// Every rigid-body direction the three maps the controller inverts do not reach, in the
/// order position sensors, accelerometers, actuators (one entry per missing direction); empty
/// when each map has rank 6. Their pseudo-inverses exist exactly then.
pub fn unreached(m: &Matrices) -> Vec<Unreached> {
    let mut out = Vec::new();
    for map in &MAPS {
        let t = map.of(m);
        // A motion v the sensor maps (2N x 6) do not see: T v = 0. For the actuator map
        // (6 x 2N, X'' per u = M_X^-1 T_f^T), a motion along which the actuators do no
        // work: T_f v = (M_X B)^T v = 0 (the same rank, M_X being invertible, and a
        // direction in the coordinates of motion rather than of acceleration per force).
        let six = if map.key == "b2" {
            (&m.mass_matrix * t).transpose()
        } else {
            t
        };
        let svd = six.clone().svd(false, true);
        let v_t = svd.v_t.as_ref().expect("requested");
        let smax = svd.singular_values.max();
        let mut directions: Vec<(f64, [f64; 6])> = Vec::new();
        // With fewer rows than 6 (N < 3), the missing directions are beyond the SVD's thin
        // factors; those layouts are refused before (too few actuators).
        for (k, sv) in svd.singular_values.iter().enumerate() {
            if sv.is_nan() || *sv <= RANK_RELATIVE * smax {
                let mut d = [0.0; 6];
                for (i, x) in d.iter_mut().enumerate() {
                    *x = v_t[(k, i)];
                }
                directions.push((*sv, d));
            }
        }
        let rank = 6 - directions.len();
        for (_, mut d) in directions {
            let big = d
                .iter()
                .copied()
                .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
            if big < 0.0 {
                d.iter_mut().for_each(|x| *x = -*x);
            }
            out.push(Unreached {
                map: map.name,
                rank,
                direction: d,
            });
        }
    }
    out
}

fn pinv(m: &DMatrix<f64>, what: &Map, all: &Matrices) -> Result<DMatrix<f64>, ControlError> {
    let svd = m.clone().svd(true, true);
    let (smax, smin) = svd
        .singular_values
        .iter()
        .fold((0.0f64, f64::INFINITY), |(a, b), s| (a.max(*s), b.min(*s)));
    let rank = svd
        .singular_values
        .iter()
        .filter(|s| **s > RANK_RELATIVE * smax)
        .count()
        .min(6);
    // The direction from `unreached`; without one (an SVD that did not converge), the rank
    // counted here and no direction.
    let unreached_here = || {
        let u = unreached(all).into_iter().find(|u| u.map == what.name);
        ControlError::RankDeficient(u.unwrap_or(Unreached {
            map: what.name,
            rank,
            direction: [f64::NAN; 6],
        }))
    };
    if smin.is_nan() || smin <= RANK_RELATIVE * smax {
        return Err(unreached_here());
    }
    svd.pseudo_inverse(1e-12 * smax)
        .map_err(|_| unreached_here())
}

/// The condition number `sigma_max / sigma_min` of a map (infinite when rank-deficient or
/// when the SVD does not converge).
fn condition(m: &DMatrix<f64>) -> f64 {
    match nalgebra::linalg::SVD::try_new(m.clone(), false, false, f64::EPSILON, 10_000) {
        Some(svd) => {
            let (smax, smin) = svd
                .singular_values
                .iter()
                .fold((0.0f64, f64::INFINITY), |(a, b), s| (a.max(*s), b.min(*s)));
            if smin > 0.0 {
                smax / smin
            } else {
                f64::INFINITY
            }
        }
        None => f64::INFINITY,
    }
}

/// One of the three maps the controller pseudo-inverts: its name in messages and the
/// contract matrix it is, or whose rows it is.
struct Map {
    /// The name in messages (`the position-sensor map is rank-deficient`).
    name: &'static str,
    /// The contract key of the matrix.
    key: &'static str,
    /// The rows of it that form the map.
    rows: core::ops::Range<usize>,
}

/// X^ from dP, a^ from A, and a_cmd to u, in the order the controller uses them.
const MAPS: [Map; 3] = [
    // T_X^P (eq. 74): dP = T_X^P X.
    Map {
        name: "position-sensor",
        key: "position_sensor",
        rows: 0..usize::MAX,
    },
    // T_X^A (eq. 69): A = T_X^A X'' + A_1 R0''.
    Map {
        name: "accelerometer",
        key: "accel_sensor",
        rows: 0..usize::MAX,
    },
    // The actuator map: the lower half of B_2p (eq. 76), X'' per u.
    Map {
        name: "actuator",
        key: "b2",
        rows: 6..12,
    },
];

impl Map {
    /// The map's matrix in a model's matrices.
    fn of(&self, m: &Matrices) -> DMatrix<f64> {
        let full = m
            .get(self.key)
            .unwrap_or_else(|| panic!("`{}` is a contract key", self.key));
        let end = self.rows.end.min(full.nrows());
        full.rows(self.rows.start, end - self.rows.start)
            .into_owned()
    }

    /// Its pseudo-inverse, or why it has none.
    fn pinv(&self, m: &Matrices) -> Result<DMatrix<f64>, ControlError> {
        pinv(&self.of(m), self, m)
    }
}

/// The condition numbers of the three maps the controller inverts: the position-sensor map
/// `T_X^P` (eq. 74), the accelerometer map `T_X^A` (eq. 69) and the actuator map (the lower
/// half of B_2p). A large one (nearly colocated modules) means a pseudo-inverse that
/// amplifies sensor noise and model errors by as much.
pub fn conditioning(m: &Matrices) -> [(&'static str, f64); 3] {
    MAPS.each_ref().map(|map| (map.name, condition(&map.of(m))))
}

impl Controller {
    /// The controller for a model's matrices, with the given loops closed.
    pub fn design(m: &Matrices, gains: &Gains, loops: Loops) -> Result<Controller, ControlError> {
        let n = m.module_count();
        if 2 * n < 6 {
            return Err(ControlError::TooFewActuators(n));
        }
        let [position, accelerometer, actuator] = &MAPS;
        let pp = position.pinv(m)?; // 6 x 2N
        let pa = accelerometer.pinv(m)?; // 6 x 2N
        let bp = actuator.pinv(m)?; // 2N x 6
        let tau = core::f64::consts::TAU;
        let c = if loops.acceleration {
            tau * gains.acceleration_hz
        } else {
            0.0
        };
        let wp = tau * gains.position_hz;
        let (kp, ki) = if loops.position {
            let kp = wp * tau * gains.acceleration_hz;
            (kp, kp * wp / 4.0)
        } else {
            (0.0, 0.0)
        };
        let leak = tau * gains.leak_hz;
        let ns = 4 * n;
        let mut ac = DMatrix::zeros(12, 12);
        let mut bc = DMatrix::zeros(12, ns);
        for i in 0..6 {
            ac[(i, i)] = -leak;
        }
        // v' = pa A - leak v; z' = pp dP.
        bc.view_mut((0, 2 * n), (6, 2 * n)).copy_from(&pa);
        bc.view_mut((6, 0), (6, 2 * n)).copy_from(&pp);
        // a_cmd = -(c v + ki z) - kp X^ (+ M_X^-1 K_X X^ with the position loop); u = bp a_cmd.
        let mut cmd_states = DMatrix::zeros(6, 12);
        for i in 0..6 {
            cmd_states[(i, i)] = -c;
            cmd_states[(i, 6 + i)] = -ki;
        }
        let mut cmd_x = DMatrix::<f64>::identity(6, 6) * -kp;
        if loops.position {
            cmd_x += &m.minv_k * gains.cancellation;
        }
        let mut cmd_sensors = DMatrix::zeros(6, ns);
        cmd_sensors
            .view_mut((0, 0), (6, 2 * n))
            .copy_from(&(cmd_x * &pp));
        Ok(Controller {
            ac,
            bc,
            cc: &bp * cmd_states,
            dc: &bp * cmd_sensors,
        })
    }
}

/// The closed loop of plant and controller: state `[x_p (12); x_c]` (12 controller states
/// for the g-LIMIT loops, any number for another controller), input
/// `w = [R0''; f_d]`, outputs the sensors `y_s = [dP; A]` (4N) and the platform's inertial
/// acceleration `[X'' + [R0''; 0]]` (6).
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // the state-space matrices
pub struct ClosedLoop {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    /// Sensor outputs y_s.
    pub c_sensor: DMatrix<f64>,
    pub d_sensor: DMatrix<f64>,
    /// Inertial platform acceleration (translations of the origin, then angular).
    pub c_accel: DMatrix<f64>,
    pub d_accel: DMatrix<f64>,
    /// The control u = k_x [x_p; x_c] + k_w w (+ any feedforward u_ff).
    pub k_x: DMatrix<f64>,
    pub k_w: DMatrix<f64>,
    /// Feedforward actuator forces u_ff (2N, added to the controller's): state input.
    pub b_u: DMatrix<f64>,
    /// u_ff to the sensor outputs.
    pub d_sensor_u: DMatrix<f64>,
}

impl ClosedLoop {
    /// Assembles the closed loop, for a controller of any order. The controller's `Dc` acts on
    /// the position sensors only (zero on the accelerometers, whose feedthrough from u would
    /// make an algebraic loop), so `u = Cc x_c + Dc (C_s x_p + D_1s w)`.
    pub fn new(m: &Matrices, k: &Controller) -> ClosedLoop {
        let (np, nk) = (m.a.nrows(), k.ac.nrows());
        let n = np + nk;
        let dc_cs = &k.dc * &m.c_sensor; // 2N x 12
        let dc_d1 = &k.dc * &m.d1_sensor; // 2N x 6
        let mut k_x = DMatrix::zeros(k.cc.nrows(), n);
        k_x.view_mut((0, 0), (k.cc.nrows(), np)).copy_from(&dc_cs);
        k_x.view_mut((0, np), (k.cc.nrows(), nk)).copy_from(&k.cc);
        let k_w = dc_d1;
        // Sensors with u substituted: y_s = C_s x_p + D_1s w + D_2s u.
        let mut c_sensor = DMatrix::zeros(m.c_sensor.nrows(), n);
        c_sensor
            .view_mut((0, 0), (m.c_sensor.nrows(), np))
            .copy_from(&m.c_sensor);
        c_sensor += &m.d2_sensor * &k_x;
        let d_sensor = &m.d1_sensor + &m.d2_sensor * &k_w;
        let mut b_u = DMatrix::zeros(n, m.b2.ncols());
        b_u.view_mut((0, 0), (np, m.b2.ncols())).copy_from(&m.b2);
        b_u.view_mut((np, 0), (nk, m.b2.ncols()))
            .copy_from(&(&k.bc * &m.d2_sensor));
        let d_sensor_u = m.d2_sensor.clone();
        // Plant: x_p' = A x_p + B1 w + B2 u; controller: x_c' = Ac x_c + Bc y_s.
        let mut upper = DMatrix::zeros(np, n);
        upper.view_mut((0, 0), (np, np)).copy_from(&m.a);
        upper += &m.b2 * &k_x;
        let lower = {
            let mut l = &k.bc * &c_sensor;
            let mut ac = l.view_mut((0, np), (nk, nk));
            ac += &k.ac;
            l
        };
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (np, n)).copy_from(&upper);
        a.view_mut((np, 0), (nk, n)).copy_from(&lower);
        let mut b = DMatrix::zeros(n, 6);
        b.view_mut((0, 0), (np, 6))
            .copy_from(&(&m.b1 + &m.b2 * &k_w));
        b.view_mut((np, 0), (nk, 6)).copy_from(&(&k.bc * &d_sensor));
        // X'' rows of A_p: x_p'[6..12].
        let c_accel = upper.rows(6, 6).into_owned();
        let mut d_accel = b.view((6, 0), (6, 6)).into_owned();
        for i in 0..3 {
            d_accel[(i, i)] += 1.0; // inertial = relative + base acceleration
        }
        ClosedLoop {
            a,
            b,
            c_sensor,
            d_sensor,
            c_accel,
            d_accel,
            k_x,
            k_w,
            b_u,
            d_sensor_u,
        }
    }

    /// The eigenvalues of the closed loop (for stability: all real parts negative), in
    /// bounded time ([`crate::analysis::eigen`]).
    pub fn eigenvalues(
        &self,
    ) -> Result<Vec<nalgebra::Complex<f64>>, crate::analysis::eigen::EigenError> {
        crate::analysis::eigen::eigenvalues(&self.a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::string::ToString;

    #[test]
    fn an_unreached_direction_is_named_by_its_axis_its_vector_or_neither() {
        let yaw = Unreached {
            map: "actuator",
            rank: 5,
            direction: [0.005, 0.01, 0.0, 0.0, 0.0, 0.99994],
        };
        assert_eq!(yaw.axis(), Some(5));
        let text = yaw.to_string();
        assert!(
            text.starts_with("the actuators cannot drive the platform's rotation about z")
                && text.ends_with("B_2p (eq. 76) has rank 5 of 6"),
            "{text}"
        );
        // A mixture holds no axis at 99 %: the vector is given.
        let h = core::f64::consts::FRAC_1_SQRT_2;
        let mixed = Unreached {
            map: "position-sensor",
            rank: 4,
            direction: [0.0, 0.0, h, 0.0, h, 0.0],
        };
        assert_eq!(mixed.axis(), None);
        assert!(
            mixed
                .to_string()
                .contains("= [0.000, 0.000, 0.707, 0.000, 0.707, 0.000]")
        );
        // No direction (an SVD that did not converge): said, never a NaN.
        let none = Unreached {
            map: "accelerometer",
            rank: 5,
            direction: [f64::NAN; 6],
        };
        let text = none.to_string();
        assert!(
            text.contains("did not converge") && !text.contains("NaN"),
            "{text}"
        );
    }
}
