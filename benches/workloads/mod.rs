//! The benchmark workloads, shared by `benches/evaluate.rs` (criterion) and
//! `examples/instructions.rs` (counted instructions under callgrind).
//!
//! - W1 symbolic: the 14 runtime symbols of `specs/glimit-symbolic.toml`; all of A, B1, B2,
//!   C, D1, D2 from fresh parameter values on every evaluation.
//! - W2 numeric: `specs/glimit.toml`, every matrix a compile-time constant.
//!
//! Three evaluators for each: the generated code, the reference evaluator (fixed-size
//! nalgebra, `glimit::ReferenceModel`), and a plain dynamically-sized nalgebra transcription
//! of the TM as a user would write it ([`dynamic`]).
#![allow(dead_code)] // each harness uses its own subset

use glimit::__private::nalgebra::{DMatrix, Matrix3, Vector3};
use glimit::spec::Spec;
use glimit::{Config, IsolatorModel, Reference, ReferenceModel, StateSpace};

/// W1: the reference spec with 14 runtime parameters (the model the tests use).
#[path = "../../tests/it/common/symbolic.rs"]
mod symbolic;
pub use symbolic::GLimitSymbolic as W1;

/// W2: the all-numeric reference spec.
#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
pub struct W2;

/// The plant W2's evaluation must not cost more than copying.
pub static W2_PLANT: StateSpace<f64, 6, 12> = W2::STATE_SPACE;

/// Parameter set `i`: the reference values, each moved a little so that nothing can be
/// hoisted out of a loop over `i`.
pub fn w1_params(i: u64) -> W1 {
    let d = (i % 64) as f64 * 1e-4;
    W1 {
        mass: 25.0 + d,
        ixx: 0.55 + d,
        iyy: 0.60 - d,
        izz: 0.95 + 0.5 * d,
        ixy: 0.010 + 0.1 * d,
        ixz: -0.020 - 0.1 * d,
        iyz: 0.015 + 0.2 * d,
        cm_x: 0.010 + 0.01 * d,
        cm_y: -0.005 - 0.01 * d,
        cm_z: 0.080 + 0.02 * d,
        k_scale_1: 1.0 + d,
        k_scale_2: 1.0 - d,
        c_scale_1: 1.0 + 2.0 * d,
        c_scale_2: 1.0 - 2.0 * d,
    }
}

fn spec_config(name: &str) -> Config {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name);
    let spec = Spec::from_path(&path).expect("spec reads");
    spec.resolve_with(&[]).expect("spec resolves")
}

/// The reference evaluator on W1: the configuration is updated in place from the
/// parameters, then every matrix is evaluated by the typed (fixed-size) reference model.
pub struct ReferenceW1 {
    model: ReferenceModel<6, 12, 12, 6>,
    stiffness: [Matrix3<f64>; 2],
    damping: [Matrix3<f64>; 2],
}

impl Default for ReferenceW1 {
    fn default() -> Self {
        Self::new()
    }
}

impl ReferenceW1 {
    pub fn new() -> Self {
        let config = spec_config("glimit.toml");
        let stiffness = [
            config.umbilicals[0].stiffness,
            config.umbilicals[1].stiffness,
        ];
        let damping = [config.umbilicals[0].damping, config.umbilicals[1].damping];
        let model = ReferenceModel::new(Reference::new(config).expect("valid")).expect("sizes");
        ReferenceW1 {
            model,
            stiffness,
            damping,
        }
    }

    /// The plant at W1's parameters: the configuration updated (and validated, as the
    /// generated code's `check()` would be) and then every matrix evaluated.
    pub fn state_space(&mut self, p: &W1) -> StateSpace<f64, 6, 12> {
        let (stiffness, damping) = (&self.stiffness, &self.damping);
        self.model
            .update(|c| {
                c.body.mass = p.mass;
                c.body.cm = Vector3::new(p.cm_x, p.cm_y, p.cm_z);
                c.body.inertia = Matrix3::new(
                    p.ixx, -p.ixy, -p.ixz, -p.ixy, p.iyy, -p.iyz, -p.ixz, -p.iyz, p.izz,
                );
                c.umbilicals[0].stiffness = stiffness[0] * p.k_scale_1;
                c.umbilicals[1].stiffness = stiffness[1] * p.k_scale_2;
                c.umbilicals[0].damping = damping[0] * p.c_scale_1;
                c.umbilicals[1].damping = damping[1] * p.c_scale_2;
            })
            .expect("W1's parameters are a valid configuration");
        self.model.state_space()
    }
}

/// The reference evaluator on W2.
pub fn reference_w2() -> ReferenceModel<6, 12, 12, 6> {
    ReferenceModel::new(Reference::new(spec_config("glimit.toml")).expect("valid")).expect("sizes")
}

pub mod dynamic {
    //! The TM transcribed with dynamically-sized nalgebra matrices, the way a user would
    //! write it from the paper: build M_X, K_X, C_X (eq. 60), invert M_X numerically, and
    //! assemble eq. (76) block by block.

    use super::*;

    /// The plant, dynamically sized.
    pub struct Plant {
        pub a: DMatrix<f64>,
        pub b1: DMatrix<f64>,
        pub b2: DMatrix<f64>,
        pub c: DMatrix<f64>,
        pub d1: DMatrix<f64>,
        pub d2: DMatrix<f64>,
    }

    /// The geometry of the reference spec.
    pub struct Tm {
        config: Config,
    }

    fn skew(r: &Vector3<f64>) -> DMatrix<f64> {
        DMatrix::from_row_slice(3, 3, &[0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0])
    }

    /// [I, -r~]: the displacement of the platform point r.
    fn point_map(r: &Vector3<f64>) -> DMatrix<f64> {
        let mut p = DMatrix::zeros(3, 6);
        p.view_mut((0, 0), (3, 3)).fill_with_identity();
        p.view_mut((0, 3), (3, 3)).copy_from(&-skew(r));
        p
    }

    impl Default for Tm {
        fn default() -> Self {
            Self::new()
        }
    }

    impl Tm {
        pub fn new() -> Self {
            Tm {
                config: spec_config("glimit.toml"),
            }
        }

        /// The plant for W1's parameters (or, with `None`, the spec's own numbers: W2).
        pub fn state_space(&self, p: Option<&W1>) -> Plant {
            let cfg = &self.config;
            let (mass, rc, im) = match p {
                Some(p) => (
                    p.mass,
                    Vector3::new(p.cm_x, p.cm_y, p.cm_z),
                    DMatrix::from_row_slice(
                        3,
                        3,
                        &[
                            p.ixx, -p.ixy, -p.ixz, -p.ixy, p.iyy, -p.iyz, -p.ixz, -p.iyz, p.izz,
                        ],
                    ),
                ),
                None => {
                    let b = &cfg.body;
                    (
                        b.mass,
                        b.cm,
                        DMatrix::from_iterator(3, 3, b.inertia.iter().copied()),
                    )
                }
            };
            let scales = match p {
                Some(p) => [p.k_scale_1, p.k_scale_2, p.c_scale_1, p.c_scale_2],
                None => [1.0; 4],
            };
            let n = cfg.modules.len();
            // M_X (eq. 60a).
            let mut mx = DMatrix::zeros(6, 6);
            mx.view_mut((0, 0), (3, 3)).fill_diagonal(mass);
            mx.view_mut((0, 3), (3, 3)).copy_from(&(-skew(&rc) * mass));
            mx.view_mut((3, 3), (3, 3)).copy_from(&im);
            let minv = mx.try_inverse().expect("M_X invertible");
            // K_X, C_X (eqs. 60b, 60c).
            let mut kx = DMatrix::zeros(6, 6);
            let mut cx = DMatrix::zeros(6, 6);
            for (i, u) in cfg.umbilicals.iter().enumerate() {
                let pm = point_map(&u.attach);
                let arm = skew(&(u.attach - rc));
                let k = DMatrix::from_iterator(3, 3, u.stiffness.iter().copied()) * scales[i];
                let c = DMatrix::from_iterator(3, 3, u.damping.iter().copied()) * scales[2 + i];
                let (kp, cp) = (&k * &pm, &c * &pm);
                let mut kt = DMatrix::zeros(6, 6);
                kt.view_mut((0, 0), (3, 6)).copy_from(&kp);
                kt.view_mut((3, 0), (3, 6)).copy_from(&(&arm * &kp));
                kx += kt;
                let mut ct = DMatrix::zeros(6, 6);
                ct.view_mut((0, 0), (3, 6)).copy_from(&cp);
                ct.view_mut((3, 0), (3, 6)).copy_from(&(&arm * &cp));
                cx += ct;
            }
            let minv_k = &minv * &kx;
            let minv_c = &minv * &cx;
            // A_p, B_1p, B_2p (eq. 76).
            let mut a = DMatrix::zeros(12, 12);
            a.view_mut((0, 6), (6, 6)).fill_with_identity();
            a.view_mut((6, 0), (6, 6)).copy_from(&-&minv_k);
            a.view_mut((6, 6), (6, 6)).copy_from(&-&minv_c);
            let mut w = DMatrix::zeros(6, 6);
            w.view_mut((0, 0), (3, 3)).fill_diagonal(mass);
            w.view_mut((0, 3), (3, 3)).fill_with_identity();
            w.view_mut((3, 3), (3, 3))
                .copy_from(&skew(&(cfg.disturbance - rc)));
            let mut wd = &minv * &w;
            wd.view_mut((0, 0), (6, 3)).neg_mut();
            let mut b1 = DMatrix::zeros(12, 6);
            b1.view_mut((6, 0), (6, 6)).copy_from(&wd);
            let mut f = DMatrix::zeros(6, 2 * n);
            let st = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
            for (m, module) in cfg.modules.iter().enumerate() {
                let cm = DMatrix::from_iterator(3, 3, module.rotation().iter().copied());
                let cs = &cm * &st;
                f.view_mut((0, 2 * m), (3, 2)).copy_from(&cs);
                f.view_mut((3, 2 * m), (3, 2))
                    .copy_from(&(skew(&(module.actuator - rc)) * &cs));
            }
            let acc = &minv * &f;
            let mut b2 = DMatrix::zeros(12, 2 * n);
            b2.view_mut((6, 0), (6, 2 * n)).copy_from(&acc);
            // C_p, D_1p, D_2p: y_p = [dP; X''].
            let mut c = DMatrix::zeros(2 * n + 6, 12);
            for (m, module) in cfg.modules.iter().enumerate() {
                let cm = DMatrix::from_iterator(3, 3, module.rotation().iter().copied());
                let rows = st.transpose() * cm.transpose() * point_map(&module.position_sensor);
                c.view_mut((2 * m, 0), (2, 6)).copy_from(&rows);
            }
            c.view_mut((2 * n, 0), (6, 12))
                .copy_from(&a.view((6, 0), (6, 12)));
            let mut d1 = DMatrix::zeros(2 * n + 6, 6);
            d1.view_mut((2 * n, 0), (6, 6)).copy_from(&wd);
            let mut d2 = DMatrix::zeros(2 * n + 6, 2 * n);
            d2.view_mut((2 * n, 0), (6, 2 * n)).copy_from(&acc);
            Plant {
                a,
                b1,
                b2,
                c,
                d1,
                d2,
            }
        }
    }
}

/// The generated W1 plant, for checks.
pub fn generated_w1(p: &W1) -> StateSpace<f64, 6, 12> {
    p.state_space()
}
