//! The state-space systems every script export builds, with their signal names, units and
//! groups, all taken from [`crate::contract`].

use alloc::string::String;
use alloc::vec::Vec;
use core::ops::Range;

use nalgebra::DMatrix;

use crate::analysis::control::{ClosedLoop, Controller, Gains};
use crate::contract;
use crate::matrices::Matrices;

/// A named, contiguous block of a system's inputs or outputs (MATLAB's `InputGroup` and
/// `OutputGroup`): `w`, `u`, `dP`, `accel`, `Xddot`, `Xddot_inertial`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Group {
    /// The group's name.
    pub name: &'static str,
    /// The signals it spans, indices from 0, end excluded.
    pub range: Range<usize>,
}

/// The signals of `groups` for N modules, with their [`Group`]s: sizes, names, units and
/// groups all from the one list of the contract.
pub(super) fn grouped(
    groups: &[contract::Grouped],
    modules: usize,
) -> (Vec<(String, &'static str)>, Vec<Group>) {
    let mut signals = Vec::new();
    let mut out = Vec::with_capacity(groups.len());
    for (name, block) in groups {
        let start = signals.len();
        signals.extend(block.signals(modules));
        out.push(Group {
            name,
            range: start..signals.len(),
        });
    }
    (signals, out)
}

/// `[blocks...]` side by side (`horizontal`) or stacked.
fn concat(blocks: &[&DMatrix<f64>], horizontal: bool) -> DMatrix<f64> {
    let (rows, cols) = if horizontal {
        (blocks[0].nrows(), blocks.iter().map(|b| b.ncols()).sum())
    } else {
        (blocks.iter().map(|b| b.nrows()).sum(), blocks[0].ncols())
    };
    let mut out = DMatrix::zeros(rows, cols);
    let mut at = 0;
    for b in blocks {
        if horizontal {
            out.columns_mut(at, b.ncols()).copy_from(b);
            at += b.ncols();
        } else {
            out.rows_mut(at, b.nrows()).copy_from(b);
            at += b.nrows();
        }
    }
    out
}

/// A linear system `x' = A x + B u`, `y = C x + D u` with named, unit-carrying signals.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedSystem {
    /// The variable the scripts bind it to: `sys`, `sys_sensor`, `K`, `sys_cl`.
    pub name: &'static str,
    /// What it is, in one line (with the TM's equations).
    pub what: &'static str,
    #[allow(missing_docs)]
    pub a: DMatrix<f64>,
    #[allow(missing_docs)]
    pub b: DMatrix<f64>,
    #[allow(missing_docs)]
    pub c: DMatrix<f64>,
    #[allow(missing_docs)]
    pub d: DMatrix<f64>,
    /// State names and units.
    pub states: Vec<(String, &'static str)>,
    /// Input names and units.
    pub inputs: Vec<(String, &'static str)>,
    /// Output names and units.
    pub outputs: Vec<(String, &'static str)>,
    /// Input groups, in order, covering every input.
    pub input_groups: Vec<Group>,
    /// Output groups, in order, covering every output.
    pub output_groups: Vec<Group>,
    /// The script variables that make up A, B, C and D (concatenated horizontally): the
    /// plants reuse the contract's matrices (`[B1 B2]`), the controller and the closed loop
    /// have matrices of their own ([`contract::CONTROLLER`], [`contract::CLOSED_LOOP`]).
    pub(crate) parts: [&'static [&'static str]; 4],
    /// The matrices the system defines itself (none for the plants).
    pub(crate) own: Option<&'static [contract::Derived; 4]>,
}

impl NamedSystem {
    /// The system's own matrices, with their contract entries (the controller's and the
    /// closed loop's); empty for the plants, whose matrices are the contract's.
    pub fn own_matrices(&self) -> Vec<(&'static contract::Derived, &DMatrix<f64>)> {
        match self.own {
            Some(entries) => entries
                .iter()
                .zip([&self.a, &self.b, &self.c, &self.d])
                .collect(),
            None => Vec::new(),
        }
    }

    /// The index of the input named `name`.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|(n, _)| n == name)
    }

    /// The index of the output named `name`.
    pub fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|(n, _)| n == name)
    }
}

/// The plant, the sensor plant and, when a controller is given, the controller and the
/// closed loop of a matrix set.
#[derive(Clone, Debug, PartialEq)]
pub struct Systems {
    /// `sys`: the plant of eq. 76, `x_p' = A_p x_p + B_1p w + B_2p u`,
    /// `y_p = [dP; X''] = C_p x_p + D_1p w + D_2p u`.
    pub plant: NamedSystem,
    /// `sys_sensor`: the same plant with the physical sensors as outputs,
    /// `y_s = [dP; A] = C_s x_p + D_1s w + D_2s u` (eqs. 69, 74).
    pub sensor: NamedSystem,
    /// `K`: the controller, `x_c' = Ac x_c + Bc y_s`, `u = Cc x_c + Dc y_s`.
    pub controller: Option<NamedSystem>,
    /// `sys_cl`: the closed loop of `sys_sensor` and `K` from w to
    /// `y_cl = [dP; A; X''_inertial; u]`, state `[x_p; x_c]`.
    pub closed_loop: Option<NamedSystem>,
    /// The controller's gains.
    pub gains: Option<Gains>,
}

impl Systems {
    /// The systems of `m`, with the controller `k` (designed from `gains`) when given.
    pub fn new(m: &Matrices, controller: Option<(&Gains, &Controller)>) -> Systems {
        let n = m.module_count();
        let (inputs, input_groups) = grouped(&contract::PLANT_INPUTS, n);
        let b = concat(&[&m.b1, &m.b2], true);
        // `sys` and `sys_sensor`: one plant, two output vectors.
        let plant = |name: &'static str,
                     what: &'static str,
                     c: &DMatrix<f64>,
                     d: [&DMatrix<f64>; 2],
                     outputs: &[contract::Grouped],
                     parts: [&'static [&'static str]; 4]| {
            let (outputs, output_groups) = grouped(outputs, n);
            NamedSystem {
                name,
                what,
                a: m.a.clone(),
                b: b.clone(),
                c: c.clone(),
                d: concat(&d, true),
                states: contract::owned(&contract::STATES),
                inputs: inputs.clone(),
                outputs,
                input_groups: input_groups.clone(),
                output_groups,
                parts,
                own: None,
            }
        };
        let sensor = plant(
            "sys_sensor",
            "sensor plant, eqs. 69, 74, 76: [w; u] -> y_s = [dP; A] (A inertial)",
            &m.c_sensor,
            [&m.d1_sensor, &m.d2_sensor],
            &contract::SENSOR_OUTPUTS,
            [
                &["A"],
                &["B1", "B2"],
                &["C_sensor"],
                &["D1_sensor", "D2_sensor"],
            ],
        );
        let plant = plant(
            "sys",
            "plant of eq. 76: [w; u] -> y_p = [dP; X''] (X'' relative to the base)",
            &m.c,
            [&m.d1, &m.d2],
            &contract::PLANT_OUTPUTS,
            [&["A"], &["B1", "B2"], &["C"], &["D1", "D2"]],
        );
        let (controller, closed_loop, gains) = match controller {
            None => (None, None, None),
            Some((gains, k)) => {
                let (outputs, output_groups) = grouped(&contract::CONTROLLER_OUTPUTS, n);
                let ks = NamedSystem {
                    name: "K",
                    what: "controller: y_s = [dP; A] -> u, x_c' = Ac x_c + Bc y_s, u = Cc x_c + Dc y_s (closed by substitution, no further sign)",
                    a: k.ac.clone(),
                    b: k.bc.clone(),
                    c: k.cc.clone(),
                    d: k.dc.clone(),
                    states: contract::owned(&contract::CONTROLLER_STATES),
                    inputs: sensor.outputs.clone(),
                    outputs,
                    input_groups: sensor.output_groups.clone(),
                    output_groups,
                    parts: [&["Ac"], &["Bc"], &["Cc"], &["Dc"]],
                    own: Some(&contract::CONTROLLER),
                };
                let cl = ClosedLoop::new(m, k);
                let (inputs, input_groups) = grouped(&contract::CLOSED_LOOP_INPUTS, n);
                let (outputs, output_groups) = grouped(&contract::CLOSED_LOOP_OUTPUTS, n);
                let cls = NamedSystem {
                    name: "sys_cl",
                    what: "closed loop of sys_sensor and K: w -> y_cl = [dP; A; X''_inertial; u], state [x_p; x_c]",
                    c: concat(&[&cl.c_sensor, &cl.c_accel, &cl.k_x], false),
                    d: concat(&[&cl.d_sensor, &cl.d_accel, &cl.k_w], false),
                    a: cl.a,
                    b: cl.b,
                    states: contract::closed_loop_states(),
                    inputs,
                    outputs,
                    input_groups,
                    output_groups,
                    parts: [&["A_cl"], &["B_cl"], &["C_cl"], &["D_cl"]],
                    own: Some(&contract::CLOSED_LOOP),
                };
                (Some(ks), Some(cls), Some(*gains))
            }
        };
        Systems {
            plant,
            sensor,
            controller,
            closed_loop,
            gains,
        }
    }

    /// Every system, in the order the scripts define them.
    pub fn all(&self) -> impl Iterator<Item = &NamedSystem> {
        [Some(&self.plant), Some(&self.sensor)]
            .into_iter()
            .chain([self.controller.as_ref(), self.closed_loop.as_ref()])
            .flatten()
    }
}
