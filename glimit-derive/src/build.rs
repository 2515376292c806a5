//! The TM's equations as symbolic matrices: the same block algebra as the reference
//! evaluator (`glimit_runtime::reference`), built over the [`Graph`] so that numbers fold,
//! zeros vanish and shared products are computed once.

use glimit_runtime::spec::{Azimuth, Body, Point, Scalar, Spec, Tensor};
use glimit_runtime::trig::{sincos_deg, sincos_rad};

use crate::graph::{Graph, Id, Trig};
use crate::sym::{Alg, Mat, Vec3};

/// One rigid body's mass and inertia, for the runtime check of symbolic values.
#[derive(Clone, Debug)]
pub struct BodyCheck {
    /// "the platform" or "payload `name`".
    pub what: String,
    /// M.
    pub mass: Id,
    /// I_m (3x3).
    pub inertia: Mat,
}

/// A left/right factor pair.
pub type Pair = (Mat, Mat);

/// Every contract matrix of one spec, symbolically.
#[allow(missing_docs)]
#[derive(Clone, Debug)]
pub struct Model {
    pub n: usize,
    pub u: usize,
    pub mass_matrix: Mat,
    pub damping_matrix: Mat,
    pub stiffness_matrix: Mat,
    pub minv_k: Mat,
    pub minv_c: Mat,
    pub position_sensor: Mat,
    pub accel_sensor: Mat,
    pub accel_base: Mat,
    pub a: Mat,
    pub b1: Mat,
    pub b2: Mat,
    pub c: Mat,
    pub d1: Mat,
    pub d2: Mat,
    pub c_sensor: Mat,
    pub d1_sensor: Mat,
    pub d2_sensor: Mat,
    pub stiffness: Option<Pair>,
    pub damping: Option<Pair>,
    pub cg: Pair,
    pub cg_input: Pair,
    pub bodies: Vec<BodyCheck>,
}

struct Builder<'g, 'f> {
    alg: Alg<'g>,
    scalar: &'f dyn Fn(&mut Graph, &Scalar) -> Id,
}

struct Rigid {
    mass: Id,
    cm: Vec3,
    inertia: Mat,
}

struct ModuleGeom {
    /// C_m S^T (3x2).
    cs: Mat,
    actuator: Vec3,
    accelerometer: Vec3,
    position_sensor: Vec3,
}

/// A coefficient K_u or C_u as `scale * base`: the scalar factor is kept apart so that
/// products with numeric matrices fold before the symbol touches them.
struct Coef {
    base: Mat,
    scale: Option<Id>,
}

struct UmbilicalGeom {
    attach: Vec3,
    stiffness: Coef,
    damping: Coef,
}

impl Builder<'_, '_> {
    fn s(&mut self, s: &Scalar) -> Id {
        (self.scalar)(self.alg.g, s)
    }

    fn point(&mut self, p: &Point) -> Vec3 {
        [self.s(&p[0]), self.s(&p[1]), self.s(&p[2])]
    }

    fn body(&mut self, b: &Body) -> Rigid {
        let mass = self.s(&b.mass);
        let cm = self.point(&b.cm);
        let mut inertia = self.alg.zeros(3, 3);
        for i in 0..3 {
            for j in 0..3 {
                let (sign, s) = b.inertia.entry(i, j);
                let v = self.s(s);
                let v = if sign < 0.0 { self.alg.g.neg(v) } else { v };
                inertia.set(i, j, v);
            }
        }
        Rigid { mass, cm, inertia }
    }

    /// The composite body (see `RigidBody::composite`): M = sum m_i, r_c the mass-weighted
    /// mean, J = sum J_i + m_i (|d_i|^2 I - d_i d_i^T) with d_i = r_ci - r_c.
    fn composite(&mut self, bodies: &[Rigid]) -> Rigid {
        if let [only] = bodies {
            return Rigid {
                mass: only.mass,
                cm: only.cm,
                inertia: only.inertia.clone(),
            };
        }
        let g = &mut *self.alg.g;
        let mut mass = g.constant(0.0);
        for b in bodies {
            mass = g.add(mass, b.mass);
        }
        let mut cm = [g.constant(0.0); 3];
        for b in bodies {
            for (c, r) in cm.iter_mut().zip(b.cm) {
                let p = g.mul(r, b.mass);
                *c = g.add(*c, p);
            }
        }
        for c in &mut cm {
            *c = g.div(*c, mass);
        }
        let mut inertia = self.alg.zeros(3, 3);
        for b in bodies {
            let d = self.alg.vsub(&b.cm, &cm);
            let g = &mut *self.alg.g;
            let mut dd = g.constant(0.0);
            for dk in d {
                let sq = g.mul(dk, dk);
                dd = g.add(dd, sq);
            }
            for i in 0..3 {
                for j in 0..3 {
                    let outer = g.mul(d[i], d[j]);
                    let shift = if i == j {
                        g.sub(dd, outer)
                    } else {
                        g.neg(outer)
                    };
                    let shift = g.mul(shift, b.mass);
                    let term = g.add(b.inertia.at(i, j), shift);
                    let sum = g.add(inertia.at(i, j), term);
                    inertia.set(i, j, sum);
                }
            }
        }
        Rigid { mass, cm, inertia }
    }

    fn tensor(&mut self, t: &Tensor, scale: Option<&Scalar>) -> Coef {
        let mut m = self.alg.zeros(3, 3);
        match t {
            Tensor::Isotropic(k) => {
                let k = self.s(k);
                for i in 0..3 {
                    m.set(i, i, k);
                }
            }
            Tensor::Diagonal(d) => {
                for (i, k) in d.iter().enumerate() {
                    let k = self.s(k);
                    m.set(i, i, k);
                }
            }
            Tensor::Full(rows) => {
                for (i, row) in rows.iter().enumerate() {
                    for (j, k) in row.iter().enumerate() {
                        let k = self.s(k);
                        m.set(i, j, k);
                    }
                }
            }
        }
        let scale = scale.map(|s| self.s(s));
        Coef { base: m, scale }
    }

    /// (sin, cos) of the azimuth: folded by `glimit_runtime::trig` when numeric.
    fn sincos(&mut self, azimuth: &Azimuth) -> (Id, Id) {
        let (s, deg) = match azimuth {
            Azimuth::Degrees(s) => (s, true),
            Azimuth::Radians(s) => (s, false),
        };
        if let Some(x) = s.number() {
            let (sin, cos) = if deg { sincos_deg(x) } else { sincos_rad(x) };
            return (self.alg.g.constant(sin), self.alg.g.constant(cos));
        }
        let a = self.s(s);
        let (fs, fc) = if deg {
            (Trig::SinDeg, Trig::CosDeg)
        } else {
            (Trig::SinRad, Trig::CosRad)
        };
        (self.alg.g.trig(fs, a), self.alg.g.trig(fc, a))
    }
}

/// Builds every matrix of the contract for `spec`; `scalar` turns a spec scalar into a node
/// (a constant, or the parameter of the field it names).
pub fn build(g: &mut Graph, spec: &Spec, scalar: &dyn Fn(&mut Graph, &Scalar) -> Id) -> Model {
    let mut b = Builder {
        alg: Alg { g },
        scalar,
    };

    // The bodies and their composite: the TM's M, r_c, I_m.
    let platform = b.body(&spec.platform);
    let mut bodies = vec![platform];
    let mut checks = vec![("the platform".to_string(), 0)];
    for (i, p) in spec.payloads.iter().enumerate() {
        bodies.push(b.body(&p.body));
        checks.push((format!("payload `{}`", p.name), i + 1));
    }
    let checks = checks
        .into_iter()
        .map(|(what, i)| BodyCheck {
            what,
            mass: bodies[i].mass,
            inertia: bodies[i].inertia.clone(),
        })
        .collect();
    let body = b.composite(&bodies);

    let disturbance = b.point(&spec.disturbance);
    let modules: Vec<ModuleGeom> = spec
        .modules
        .iter()
        .map(|m| {
            let (sin, cos) = b.sincos(&m.azimuth);
            let g = &mut *b.alg.g;
            let (zero, one) = (g.constant(0.0), g.constant(1.0));
            let nsin = g.neg(sin);
            // C_m of eq. (24) and S^T of eq. (42): C_m S^T = [[cos, 0], [sin, 0], [0, 1]].
            let cm = Mat {
                rows: 3,
                cols: 3,
                e: vec![cos, nsin, zero, sin, cos, zero, zero, zero, one],
            };
            let st = Mat {
                rows: 3,
                cols: 2,
                e: vec![one, zero, zero, zero, zero, one],
            };
            let cs = b.alg.mul(&cm, &st);
            ModuleGeom {
                cs,
                actuator: b.point(&m.actuator),
                accelerometer: b.point(&m.accelerometer),
                position_sensor: b.point(&m.position_sensor),
            }
        })
        .collect();
    let umbilicals: Vec<UmbilicalGeom> = spec
        .umbilicals
        .iter()
        .map(|u| UmbilicalGeom {
            attach: b.point(&u.attach),
            stiffness: b.tensor(&u.stiffness, u.stiffness_scale.as_ref()),
            damping: b.tensor(&u.damping, u.damping_scale.as_ref()),
        })
        .collect();
    let (n, nu) = (modules.len(), umbilicals.len());
    let alg = &mut b.alg;

    // M_X (eq. 60a) and its closed-form inverse (eq. 83).
    let r_c_skew = alg.skew(&body.cm);
    let mut mass_matrix = alg.zeros(6, 6);
    let i3 = alg.identity(3);
    let m_i = alg.scale(body.mass, &i3);
    mass_matrix.put(0, 0, &m_i);
    let neg_rc = alg.neg(&r_c_skew);
    let m_rc = alg.scale(body.mass, &neg_rc);
    mass_matrix.put(0, 3, &m_rc);
    mass_matrix.put(3, 3, &body.inertia);
    let i_inv = alg.inverse3(&body.inertia);
    let one = alg.g.constant(1.0);
    let inv_mass = alg.g.div(one, body.mass);
    let rc_iinv = alg.mul(&r_c_skew, &i_inv);

    // M_X^-1 X in the closed form of eq. (83), block by block:
    // [X_top / M + r~_c (I_M^-1 X_bot); I_M^-1 X_bot], sharing I_M^-1 X_bot.
    let minv_mul = |alg: &mut Alg<'_>, x: &Mat| -> Mat {
        let k = x.cols;
        let y = alg.mul(&i_inv, &x.block(3, 0, 3, k));
        let top = alg.scale(inv_mass, &x.block(0, 0, 3, k));
        let arm = alg.mul(&r_c_skew, &y);
        let top = alg.add(&top, &arm);
        let mut out = alg.zeros(6, k);
        out.put(0, 0, &top);
        out.put(3, 0, &y);
        out
    };

    // C_X and K_X (eqs. 60b, 60c): sum_i [G_i P_i; r~_Fui G_i P_i], with r~_Fui = r~_ui - r~_c
    // split so that the numeric part folds: [sum_i G_i P_i; sum_i r~_ui G_i P_i - r~_c sum_i
    // G_i P_i], and G_i = s_i G0_i with the scale applied after the numeric products.
    // `negate` builds -K_X with the sign folded into the numbers (for A_p).
    let mut p_mats = Vec::new();
    for u in &umbilicals {
        p_mats.push(alg.rigid_point_map(&u.attach));
    }
    let scaled = |alg: &mut Alg<'_>, coef: &Coef, m: Mat, negate: bool| -> Mat {
        let m = if negate { alg.neg(&m) } else { m };
        match coef.scale {
            Some(s) => alg.scale(s, &m),
            None => m,
        }
    };
    let umbilical_matrix = |alg: &mut Alg<'_>, damping: bool, negate: bool| -> Mat {
        let mut top = alg.zeros(3, 6);
        let mut bottom = alg.zeros(3, 6);
        for (u, p) in umbilicals.iter().zip(&p_mats) {
            let coef = if damping { &u.damping } else { &u.stiffness };
            let gp0 = alg.mul(&coef.base, p);
            let r_u_skew = alg.skew(&u.attach);
            let arm0 = alg.mul(&r_u_skew, &gp0);
            let gp = scaled(alg, coef, gp0, negate);
            let arm = scaled(alg, coef, arm0, negate);
            top = alg.add(&top, &gp);
            bottom = alg.add(&bottom, &arm);
        }
        let shift = alg.mul(&r_c_skew, &top);
        let bottom = alg.sub(&bottom, &shift);
        let mut out = alg.zeros(6, 6);
        out.put(0, 0, &top);
        out.put(3, 0, &bottom);
        out
    };
    let damping_matrix = umbilical_matrix(alg, true, false);
    let stiffness_matrix = umbilical_matrix(alg, false, false);
    // r~_Fui = (r_ui - r_c)~ per umbilical, and G_i = I_M^-1 r~_Fui, shared by the K and C
    // blocks and by section 4's factors.
    let r_fu_skews: Vec<Mat> = umbilicals
        .iter()
        .map(|u| {
            let r_fu = alg.vsub(&u.attach, &body.cm);
            alg.skew(&r_fu)
        })
        .collect();
    let g_mats: Vec<Mat> = r_fu_skews.iter().map(|r| alg.mul(&i_inv, r)).collect();
    // M_X^-1 K_X (eq. 83 applied to eq. 60c) per umbilical: the lower block is
    // sum_i (s_i G_i) (G0_i P_i) with G_i = I_M^-1 r~_Fui, the upper
    // sum_i (s_i / M) G0_i P_i + r~_c (lower); G0_i P_i is numeric when the geometry is.
    let minv_umbilical = |alg: &mut Alg<'_>, damping: bool, negate: bool| -> Mat {
        let mut top = alg.zeros(3, 6);
        let mut y = alg.zeros(3, 6);
        for ((u, p), g_i) in umbilicals.iter().zip(&p_mats).zip(&g_mats) {
            let coef = if damping { &u.damping } else { &u.stiffness };
            let gp0 = alg.mul(&coef.base, p);
            let gp0 = if negate { alg.neg(&gp0) } else { gp0 };
            // The scale s_i goes onto G_i (9 entries) below and, with 1/M, onto the numbers
            // above: (s_i / M) G0_i P_i.
            let (per_mass, sg) = match coef.scale {
                Some(sc) => (alg.g.mul(sc, inv_mass), alg.scale(sc, g_i)),
                None => (inv_mass, g_i.clone()),
            };
            let gp = alg.scale(per_mass, &gp0);
            // (s_i G_i) G0_i P_i = [W, -W r~_ui] with W = (s_i G_i) G0_i: P_i = [I, -r~_ui]
            // (eq. 31) applied after the 3x3 product, not before.
            let base = if negate {
                alg.neg(&coef.base)
            } else {
                coef.base.clone()
            };
            let w = alg.mul(&sg, &base);
            let r_u_skew = alg.skew(&u.attach);
            let minus_r_u = alg.neg(&r_u_skew); // numeric: the sign folds
            let w_r = alg.mul(&w, &minus_r_u);
            let mut yi = alg.zeros(3, 6);
            yi.put(0, 0, &w);
            yi.put(0, 3, &w_r);
            top = alg.add(&top, &gp);
            y = alg.add(&y, &yi);
        }
        let arm = alg.mul(&r_c_skew, &y);
        let top = alg.add(&top, &arm);
        let mut out = alg.zeros(6, 6);
        out.put(0, 0, &top);
        out.put(3, 0, &y);
        out
    };
    let minv_k = minv_umbilical(alg, false, false);
    let minv_c = minv_umbilical(alg, true, false);
    let neg_minv_k = minv_umbilical(alg, false, true);
    let neg_minv_c = minv_umbilical(alg, true, true);

    // A_p (eq. 76).
    let mut a = alg.zeros(12, 12);
    let i6 = alg.identity(6);
    a.put(0, 6, &i6);
    a.put(6, 0, &neg_minv_k);
    a.put(6, 6, &neg_minv_c);

    // The lower half of B_1p (errata E1): [-M_X^-1 [M I; 0], M_X^-1 [I; r~_Fd]].
    let mut direct = alg.zeros(6, 3);
    direct.put(0, 0, &i3);
    let r_fd = alg.vsub(&disturbance, &body.cm);
    let r_fd_skew = alg.skew(&r_fd);
    direct.put(3, 0, &r_fd_skew);
    // -M_X^-1 [M I; 0] = -[I; 0] exactly: eq. (83)'s top-left block is (1/M) I.
    let mut neg_minv_base = alg.zeros(6, 3);
    let neg_i3 = alg.neg(&i3);
    neg_minv_base.put(0, 0, &neg_i3);
    let minv_direct = minv_mul(alg, &direct);
    let mut lower_b1 = alg.zeros(6, 6);
    lower_b1.put(0, 0, &neg_minv_base);
    lower_b1.put(0, 3, &minv_direct);
    let mut b1 = alg.zeros(12, 6);
    b1.put(6, 0, &lower_b1);

    // Per module: X'' per unit [F_mx; F_mz] (eq. 60d), and the sensor rows (eqs. 69, 74).
    let mut accels = Vec::new();
    let mut position_sensor = alg.zeros(2 * n, 6);
    let mut accel_sensor = alg.zeros(2 * n, 6);
    let mut accel_base = alg.zeros(2 * n, 3);
    let mut cg_input_right = alg.zeros(6, 2 * n);
    for (m, module) in modules.iter().enumerate() {
        let r_fa = alg.vsub(&module.actuator, &body.cm);
        let r_fa_skew = alg.skew(&r_fa);
        let arm = alg.mul(&r_fa_skew, &module.cs);
        let mut force = alg.zeros(6, 2);
        force.put(0, 0, &module.cs);
        force.put(3, 0, &arm);
        accels.push(minv_mul(alg, &force));
        let s_ct = module.cs.t(); // S C_m^T = (C_m S^T)^T
        let pp = alg.rigid_point_map(&module.position_sensor);
        let rows_p = alg.mul(&s_ct, &pp);
        position_sensor.put(2 * m, 0, &rows_p);
        let pa = alg.rigid_point_map(&module.accelerometer);
        let rows_a = alg.mul(&s_ct, &pa);
        accel_sensor.put(2 * m, 0, &rows_a);
        accel_base.put(2 * m, 0, &s_ct);
        let shifted = alg.sub(&r_fa_skew, &r_c_skew);
        let top = alg.mul(&shifted, &module.cs);
        cg_input_right.put(0, 2 * m, &top);
        cg_input_right.put(3, 2 * m, &module.cs);
    }
    let mut b2 = alg.zeros(12, 2 * n);
    let mut d2 = alg.zeros(2 * n + 6, 2 * n);
    for (m, acc) in accels.iter().enumerate() {
        b2.put(6, 2 * m, acc);
        d2.put(2 * n, 2 * m, acc);
    }
    let mut c = alg.zeros(2 * n + 6, 12);
    c.put(0, 0, &position_sensor);
    c.put(2 * n, 0, &neg_minv_k);
    c.put(2 * n, 6, &neg_minv_c);
    let mut d1 = alg.zeros(2 * n + 6, 6);
    d1.put(2 * n, 0, &lower_b1);

    // The sensor outputs y_s = [dP; A].
    let mut c_sensor = alg.zeros(4 * n, 12);
    let mut d1_sensor = alg.zeros(4 * n, 6);
    let mut d2_sensor = alg.zeros(4 * n, 2 * n);
    c_sensor.put(0, 0, &position_sensor);
    for m in 0..n {
        let ta = accel_sensor.block(2 * m, 0, 2, 6);
        let k_rows = alg.mul(&ta, &neg_minv_k);
        let c_rows = alg.mul(&ta, &neg_minv_c);
        c_sensor.put(2 * n + 2 * m, 0, &k_rows);
        c_sensor.put(2 * n + 2 * m, 6, &c_rows);
        let mut rows = alg.mul(&ta, &lower_b1);
        let a1 = accel_base.block(2 * m, 0, 2, 3);
        let head = rows.block(0, 0, 2, 3);
        let sum = alg.add(&head, &a1);
        rows.put(0, 0, &sum);
        d1_sensor.put(2 * n + 2 * m, 0, &rows);
        for (k, acc) in accels.iter().enumerate() {
            let block = alg.mul(&ta, acc);
            d2_sensor.put(2 * n + 2 * m, 2 * k, &block);
        }
    }

    // Section 4 factors (eqs. 91-94, errata E8-E11).
    let umbilical_left = |alg: &mut Alg<'_>, i: usize| {
        let mut arm = alg.zeros(6, 3);
        arm.put(0, 0, &i3);
        arm.put(3, 0, &r_fu_skews[i]);
        let neg_arm = alg.neg(&arm);
        let neg = minv_mul(alg, &neg_arm);
        let mut left = alg.zeros(12, 3);
        left.put(6, 0, &neg);
        left
    };
    let (stiffness, damping) = match spec.uncertain_umbilical {
        Some(i) => {
            let left = umbilical_left(alg, i);
            let mut rk = alg.zeros(3, 12);
            rk.put(0, 0, &p_mats[i]);
            let mut rc = alg.zeros(3, 12);
            rc.put(0, 6, &p_mats[i]);
            (Some((left.clone(), rk)), Some((left, rc)))
        }
        None => (None, None),
    };
    let mut cg_left = alg.zeros(12, 3 * nu);
    let mut cg_right = alg.zeros(3 * nu, 12);
    let neg_iinv_rc = {
        let p = alg.mul(&i_inv, &r_c_skew);
        alg.neg(&p)
    };
    for (i, u) in umbilicals.iter().enumerate() {
        let shifted = alg.sub(&r_fu_skews[i], &r_c_skew);
        let top = alg.mul(&rc_iinv, &shifted);
        let neg_top = alg.neg(&top);
        cg_left.put(6, 3 * i, &neg_top);
        let neg_bottom = alg.neg(&neg_iinv_rc);
        cg_left.put(9, 3 * i, &neg_bottom);
        let kp0 = alg.mul(&u.stiffness.base, &p_mats[i]);
        let kp = scaled(alg, &u.stiffness, kp0, false);
        let cp0 = alg.mul(&u.damping.base, &p_mats[i]);
        let cp = scaled(alg, &u.damping, cp0, false);
        cg_right.put(3 * i, 0, &kp);
        cg_right.put(3 * i, 6, &cp);
    }
    let mut cg_input_left = alg.zeros(12, 6);
    cg_input_left.put(6, 0, &rc_iinv);
    cg_input_left.put(9, 3, &neg_iinv_rc);

    Model {
        n,
        u: nu,
        mass_matrix,
        damping_matrix,
        stiffness_matrix,
        minv_k,
        minv_c,
        position_sensor,
        accel_sensor,
        accel_base,
        a,
        b1,
        b2,
        c,
        d1,
        d2,
        c_sensor,
        d1_sensor,
        d2_sensor,
        stiffness,
        damping,
        cg: (cg_left, cg_right),
        cg_input: (cg_input_left, cg_input_right),
        bodies: checks,
    }
}
