//! Every contract matrix of one model, dynamically sized: what the exporters and the CLI
//! print, for a model of any N and U.

use alloc::vec::Vec;

use nalgebra::{DMatrix, Dim, Matrix, RawStorage};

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

impl Matrices {
    /// The matrices of the reference evaluator, for any N and U.
    pub fn from_reference(r: &Reference) -> Matrices {
        let (n, u) = (r.module_count(), r.umbilical_count());
        let fill = |rows, cols, f: &dyn Fn(&mut DMatrix<f64>)| {
            let mut m = DMatrix::zeros(rows, cols);
            f(&mut m);
            m
        };
        let mut cg = FactorPair {
            left: DMatrix::zeros(12, 3 * u),
            right: DMatrix::zeros(3 * u, 12),
        };
        r.fill_cg_uncertainty(&mut cg.left, &mut cg.right);
        let mut cg_input_right = DMatrix::zeros(6, 2 * n);
        r.fill_cg_input_right(&mut cg_input_right);
        Matrices {
            mass_matrix: dynamic(&r.mass_matrix()),
            damping_matrix: dynamic(&r.damping_matrix()),
            stiffness_matrix: dynamic(&r.stiffness_matrix()),
            minv_k: dynamic(&r.minv_k()),
            minv_c: dynamic(&r.minv_c()),
            position_sensor: fill(2 * n, 6, &|m| r.fill_position_sensor(m)),
            accel_sensor: fill(2 * n, 6, &|m| r.fill_accel_sensor(m)),
            accel_base: fill(2 * n, 3, &|m| r.fill_accel_base(m)),
            a: dynamic(&r.a()),
            b1: dynamic(&r.b1()),
            b2: fill(12, 2 * n, &|m| r.fill_b2(m)),
            c: fill(2 * n + 6, 12, &|m| r.fill_c(m)),
            d1: fill(2 * n + 6, 6, &|m| r.fill_d1(m)),
            d2: fill(2 * n + 6, 2 * n, &|m| r.fill_d2(m)),
            c_sensor: fill(4 * n, 12, &|m| r.fill_c_sensor(m)),
            d1_sensor: fill(4 * n, 6, &|m| r.fill_d1_sensor(m)),
            d2_sensor: fill(4 * n, 2 * n, &|m| r.fill_d2_sensor(m)),
            uncertainty: UncertaintyMatrices {
                stiffness: r.stiffness_uncertainty().map(|(l, rr)| pair(&l, &rr)),
                damping: r.damping_uncertainty().map(|(l, rr)| pair(&l, &rr)),
                cg,
                cg_input: FactorPair {
                    left: dynamic(&r.cg_input_left()),
                    right: cg_input_right,
                },
            },
        }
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

    /// The plain matrices in contract order, with their contract keys.
    pub fn named(&self) -> Vec<(&'static str, &DMatrix<f64>)> {
        alloc::vec![
            ("mass_matrix", &self.mass_matrix),
            ("damping_matrix", &self.damping_matrix),
            ("stiffness_matrix", &self.stiffness_matrix),
            ("minv_k", &self.minv_k),
            ("minv_c", &self.minv_c),
            ("position_sensor", &self.position_sensor),
            ("accel_sensor", &self.accel_sensor),
            ("accel_base", &self.accel_base),
            ("a", &self.a),
            ("b1", &self.b1),
            ("b2", &self.b2),
            ("c", &self.c),
            ("d1", &self.d1),
            ("d2", &self.d2),
            ("c_sensor", &self.c_sensor),
            ("d1_sensor", &self.d1_sensor),
            ("d2_sensor", &self.d2_sensor),
        ]
    }

    /// The uncertainty factors in contract order, with their contract keys (`stiffness`, ...).
    pub fn named_factors(&self) -> Vec<(&'static str, &FactorPair)> {
        let u = &self.uncertainty;
        let mut out = Vec::new();
        if let Some(f) = &u.stiffness {
            out.push(("stiffness", f));
        }
        if let Some(f) = &u.damping {
            out.push(("damping", f));
        }
        out.push(("cg", &u.cg));
        out.push(("cg_input", &u.cg_input));
        out
    }

    /// N, from the size of `b2`.
    pub fn module_count(&self) -> usize {
        self.b2.ncols() / 2
    }
}
