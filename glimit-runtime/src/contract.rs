//! The output contract as one table: every matrix by key, TM symbol, equation, export name,
//! shape and units, and every signal of the state-space plant by name and unit.
//!
//! Everything that names a matrix or a signal takes the name from here: [`Matrices`], the
//! truth model's linearization, the exporters, the CLI and the derive's method docs. The
//! user-facing description is `docs/model-output.md`.
//!
//! [`Matrices`]: crate::Matrices

/// A matrix dimension as a function of N (modules) and U (umbilicals):
/// `per_module * N + per_umbilical * U + fixed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    /// The coefficient of N.
    pub per_module: usize,
    /// The coefficient of U.
    pub per_umbilical: usize,
    /// The constant part.
    pub fixed: usize,
}

impl Size {
    const fn fixed(n: usize) -> Size {
        Size {
            per_module: 0,
            per_umbilical: 0,
            fixed: n,
        }
    }

    const fn modules(k: usize, plus: usize) -> Size {
        Size {
            per_module: k,
            per_umbilical: 0,
            fixed: plus,
        }
    }

    const fn umbilicals(k: usize) -> Size {
        Size {
            per_module: 0,
            per_umbilical: k,
            fixed: 0,
        }
    }

    /// The dimension for N modules and U umbilicals.
    pub const fn of(self, modules: usize, umbilicals: usize) -> usize {
        self.per_module * modules + self.per_umbilical * umbilicals + self.fixed
    }
}

impl core::fmt::Display for Size {
    /// `6`, `2N`, `2N+6`, `3U`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mut first = true;
        for (k, sym) in [(self.per_module, "N"), (self.per_umbilical, "U")] {
            if k != 0 {
                if !first {
                    f.write_str("+")?;
                }
                if k != 1 {
                    write!(f, "{k}")?;
                }
                f.write_str(sym)?;
                first = false;
            }
        }
        if self.fixed != 0 || first {
            if !first {
                f.write_str("+")?;
            }
            write!(f, "{}", self.fixed)?;
        }
        Ok(())
    }
}

/// One matrix of the contract.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry {
    /// The contract key (`minv_k`): JSON key, [`Matrices`](crate::Matrices) field, snapshot
    /// name.
    pub key: &'static str,
    /// The TM's symbol (`M_X^-1 K_X`).
    pub symbol: &'static str,
    /// The TM's equation number(s) (`75`).
    pub equation: &'static str,
    /// The variable in the MATLAB/Octave and Python exports (`MinvK`).
    pub export: &'static str,
    /// Rows as a function of N and U.
    pub rows: Size,
    /// Columns as a function of N and U.
    pub cols: Size,
    /// Units of the entries.
    pub units: &'static str,
    /// What it is, in a few words (with any correction of the TM that applies).
    pub what: &'static str,
}

const N6: Size = Size::fixed(6);
const N12: Size = Size::fixed(12);
const N3: Size = Size::fixed(3);
const TWO_N: Size = Size::modules(2, 0);
const FOUR_N: Size = Size::modules(4, 0);
const TWO_N_6: Size = Size::modules(2, 6);

const fn entry(
    key: &'static str,
    symbol: &'static str,
    equation: &'static str,
    export: &'static str,
    (rows, cols): (Size, Size),
    units: &'static str,
    what: &'static str,
) -> Entry {
    Entry {
        key,
        symbol,
        equation,
        export,
        rows,
        cols,
        units,
        what,
    }
}

/// The plain matrices, in contract order (`docs/model-output.md`).
pub const MATRICES: [Entry; 17] = [
    entry(
        "mass_matrix",
        "M_X",
        "60a",
        "M_X",
        (N6, N6),
        "kg, kg m, kg m^2",
        "mass matrix",
    ),
    entry(
        "damping_matrix",
        "C_X",
        "60b",
        "C_X",
        (N6, N6),
        "N s/m, N s, N m s",
        "damping matrix",
    ),
    entry(
        "stiffness_matrix",
        "K_X",
        "60c",
        "K_X",
        (N6, N6),
        "N/m, N, N m",
        "stiffness matrix",
    ),
    entry(
        "minv_k",
        "M_X^-1 K_X",
        "75",
        "MinvK",
        (N6, N6),
        "1/s^2, m/s^2, rad/(m s^2)",
        "M_X^-1 K_X",
    ),
    entry(
        "minv_c",
        "M_X^-1 C_X",
        "75",
        "MinvC",
        (N6, N6),
        "1/s, m/s, rad/(m s)",
        "M_X^-1 C_X",
    ),
    entry(
        "position_sensor",
        "T_X^P",
        "74",
        "T_P",
        (TWO_N, N6),
        "m/m, m/rad",
        "dP = T_X^P X",
    ),
    entry(
        "accel_sensor",
        "T_X^A",
        "69",
        "T_A",
        (TWO_N, N6),
        "(m/s^2)/(m/s^2), (m/s^2)/(rad/s^2)",
        "A = T_X^A X'' + A_1 R0''",
    ),
    entry(
        "accel_base",
        "A_1",
        "69",
        "A_1",
        (TWO_N, N3),
        "(m/s^2)/(m/s^2)",
        "accelerometer reading per base acceleration",
    ),
    entry(
        "a",
        "A_p",
        "76",
        "A",
        (N12, N12),
        "SI (state x_p = [X; X'])",
        "plant state matrix",
    ),
    entry(
        "b1",
        "B_1p",
        "76",
        "B1",
        (N12, N6),
        "SI (w = [R0''; f_d])",
        "plant disturbance input matrix (errata E1)",
    ),
    entry(
        "b2",
        "B_2p",
        "76",
        "B2",
        (N12, TWO_N),
        "SI (u = [F_1x F_1z ...], N)",
        "plant control input matrix",
    ),
    entry(
        "c",
        "C_p",
        "76",
        "C",
        (TWO_N_6, N12),
        "SI (y_p = [dP; X''])",
        "plant output matrix",
    ),
    entry(
        "d1",
        "D_1p",
        "76",
        "D1",
        (TWO_N_6, N6),
        "SI",
        "plant feedthrough from w",
    ),
    entry(
        "d2",
        "D_2p",
        "76",
        "D2",
        (TWO_N_6, TWO_N),
        "SI",
        "plant feedthrough from u",
    ),
    entry(
        "c_sensor",
        "C_s",
        "69, 74, 76",
        "C_sensor",
        (FOUR_N, N12),
        "SI (y_s = [dP; A])",
        "sensor output matrix",
    ),
    entry(
        "d1_sensor",
        "D_1s",
        "69, 74, 76",
        "D1_sensor",
        (FOUR_N, N6),
        "SI",
        "sensor feedthrough from w",
    ),
    entry(
        "d2_sensor",
        "D_2s",
        "69, 74, 76",
        "D2_sensor",
        (FOUR_N, TWO_N),
        "SI",
        "sensor feedthrough from u",
    ),
];

/// The uncertainty factors (`uncertainty.<key>`, each `{left, right}`), in contract order.
/// The perturbation is `left * Delta * right`; `rows` is the left factor's rows, `cols` the
/// right factor's columns and `inner` the size of Delta.
pub const FACTORS: [Factor; 4] = [
    Factor {
        key: "stiffness",
        symbol: "Delta A_K",
        equation: "91",
        export: "unc_stiffness",
        inner: N3,
        right_cols: N12,
        what: "Delta A_p per Delta K_u (3x3) of the uncertain umbilical",
    },
    Factor {
        key: "damping",
        symbol: "Delta A_C",
        equation: "92",
        export: "unc_damping",
        inner: N3,
        right_cols: N12,
        what: "Delta A_p per Delta C_u (3x3) of the uncertain umbilical",
    },
    Factor {
        key: "cg",
        symbol: "Delta A_cg",
        equation: "93",
        export: "unc_cg",
        inner: Size::umbilicals(3),
        right_cols: N12,
        what: "Delta A_p per delta_cg I_3U, one 3-block per umbilical (errata E10)",
    },
    Factor {
        key: "cg_input",
        symbol: "Delta B_2p",
        equation: "94",
        export: "unc_cg_input",
        inner: N6,
        right_cols: TWO_N,
        what: "Delta B_2p per delta_cg I_6",
    },
];

/// One uncertainty factor pair of the contract: left is 12 x `inner`, right `inner` x
/// `right_cols`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Factor {
    /// The key under `uncertainty` (`stiffness`).
    pub key: &'static str,
    /// The TM's symbol of the perturbation.
    pub symbol: &'static str,
    /// The TM's equation.
    pub equation: &'static str,
    /// The export prefix (`unc_stiffness` gives `unc_stiffness_left`, `unc_stiffness_right`).
    pub export: &'static str,
    /// The size of Delta.
    pub inner: Size,
    /// The right factor's columns.
    pub right_cols: Size,
    /// What it perturbs.
    pub what: &'static str,
}

/// Looks a matrix up by contract key.
pub fn matrix(key: &str) -> Option<&'static Entry> {
    MATRICES.iter().find(|e| e.key == key)
}

/// A signal of the plant: a name used by every export, and its unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signal {
    /// The name (`theta_x_dot`).
    pub name: &'static str,
    /// The SI unit (`rad/s`).
    pub unit: &'static str,
}

const fn sig(name: &'static str, unit: &'static str) -> Signal {
    Signal { name, unit }
}

/// The 12 states x_p = [X; X'] (eq. 76).
pub const STATES: [Signal; 12] = [
    sig("x", "m"),
    sig("y", "m"),
    sig("z", "m"),
    sig("theta_x", "rad"),
    sig("theta_y", "rad"),
    sig("theta_z", "rad"),
    sig("x_dot", "m/s"),
    sig("y_dot", "m/s"),
    sig("z_dot", "m/s"),
    sig("theta_x_dot", "rad/s"),
    sig("theta_y_dot", "rad/s"),
    sig("theta_z_dot", "rad/s"),
];

/// The six disturbance inputs w = [R0'' (inertial axes); f_d (platform axes)] (eq. 76,
/// errata E1).
pub const DISTURBANCES: [Signal; 6] = [
    sig("R0_ddot_x", "m/s^2"),
    sig("R0_ddot_y", "m/s^2"),
    sig("R0_ddot_z", "m/s^2"),
    sig("f_d_x", "N"),
    sig("f_d_y", "N"),
    sig("f_d_z", "N"),
];

/// X'' in the plant outputs y_p = [dP; X''] (eq. 76).
pub const ACCELERATIONS: [Signal; 6] = [
    sig("x_ddot", "m/s^2"),
    sig("y_ddot", "m/s^2"),
    sig("z_ddot", "m/s^2"),
    sig("theta_x_ddot", "rad/s^2"),
    sig("theta_y_ddot", "rad/s^2"),
    sig("theta_z_ddot", "rad/s^2"),
];

/// A family of per-module signals, two per module (local x and z axes): the name of module
/// m (1-based) and axis a is `{prefix}_{m}{a}`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PerModule {
    /// The name's prefix (`F`, `dP`, `a`).
    pub prefix: &'static str,
    /// The SI unit.
    pub unit: &'static str,
    /// What it is.
    pub what: &'static str,
}

/// The 2N control inputs u = [F_1x F_1z ... F_Nx F_Nz] (eq. 41).
pub const CONTROLS: PerModule = PerModule {
    prefix: "F",
    unit: "N",
    what: "actuator force",
};

/// The 2N position-sensor outputs dP (eq. 74).
pub const POSITIONS: PerModule = PerModule {
    prefix: "dP",
    unit: "m",
    what: "position-sensor reading",
};

/// The 2N accelerometer outputs A (eq. 69).
pub const ACCELEROMETERS: PerModule = PerModule {
    prefix: "a",
    unit: "m/s^2",
    what: "accelerometer reading",
};

/// The 12 states x_c = [v; z] of the analysis controller
/// ([`Controller`](crate::analysis::control::Controller)), per rigid-body coordinate: v the
/// leaky integral of the inertial acceleration a^ = pinv(T_X^A) A (eq. 69), z the integral
/// of the relative position X^ = pinv(T_X^P) dP (eq. 74).
pub const CONTROLLER_STATES: [Signal; 12] = [
    sig("v_x", "m/s"),
    sig("v_y", "m/s"),
    sig("v_z", "m/s"),
    sig("v_theta_x", "rad/s"),
    sig("v_theta_y", "rad/s"),
    sig("v_theta_z", "rad/s"),
    sig("z_x", "m s"),
    sig("z_y", "m s"),
    sig("z_z", "m s"),
    sig("z_theta_x", "rad s"),
    sig("z_theta_y", "rad s"),
    sig("z_theta_z", "rad s"),
];

/// The platform's inertial acceleration `X'' + [R0''; 0]` (eq. 76 with the base's
/// acceleration added back), an output of the closed loop: its response to R0'' is the
/// transmissibility.
pub const INERTIAL_ACCELERATIONS: [Signal; 6] = [
    sig("x_ddot_inertial", "m/s^2"),
    sig("y_ddot_inertial", "m/s^2"),
    sig("z_ddot_inertial", "m/s^2"),
    sig("theta_x_ddot_inertial", "rad/s^2"),
    sig("theta_y_ddot_inertial", "rad/s^2"),
    sig("theta_z_ddot_inertial", "rad/s^2"),
];

/// A state-space matrix of the controller or the closed loop, which the exports write beside
/// the contract's matrices when a spec has a `[control]` table (not part of the JSON
/// contract).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Derived {
    /// The key in the `.npz` (`controller.ac`).
    pub key: &'static str,
    /// The variable in the MATLAB/Octave and Python exports (`Ac`).
    pub export: &'static str,
    /// Rows as a function of N and U.
    pub rows: Size,
    /// Columns as a function of N and U.
    pub cols: Size,
    /// Units of the entries.
    pub units: &'static str,
    /// What it is.
    pub what: &'static str,
}

const N24: Size = Size::fixed(24);
const SIX_N_6: Size = Size::modules(6, 6);

/// The controller `x_c' = Ac x_c + Bc y_s`, `u = Cc x_c + Dc y_s` (positive feedback: the
/// loop closes by substituting u into eq. 76, no further sign).
pub const CONTROLLER: [Derived; 4] = [
    Derived {
        key: "controller.ac",
        export: "Ac",
        rows: N12,
        cols: N12,
        units: "1/s",
        what: "controller state matrix (the leak on v)",
    },
    Derived {
        key: "controller.bc",
        export: "Bc",
        rows: N12,
        cols: FOUR_N,
        units: "v rows: (m/s^2 per m/s^2), (rad/s^2 per m/s^2); z rows: m/m, rad/m",
        what: "controller input matrix: v' from A, z' from dP",
    },
    Derived {
        key: "controller.cc",
        export: "Cc",
        rows: TWO_N,
        cols: N12,
        units: "N per (m/s, rad/s, m s, rad s)",
        what: "controller output matrix: u from x_c",
    },
    Derived {
        key: "controller.dc",
        export: "Dc",
        rows: TWO_N,
        cols: FOUR_N,
        units: "N/m (dP columns), 0 (A columns)",
        what: "controller feedthrough: u from dP",
    },
];

/// The closed loop from w to `y_cl = [dP; A; X''_inertial; u]`, state `[x_p; x_c]`.
pub const CLOSED_LOOP: [Derived; 4] = [
    Derived {
        key: "closed_loop.a",
        export: "A_cl",
        rows: N24,
        cols: N24,
        units: "SI (state [x_p; x_c])",
        what: "closed-loop state matrix",
    },
    Derived {
        key: "closed_loop.b",
        export: "B_cl",
        rows: N24,
        cols: N6,
        units: "SI (w = [R0''; f_d])",
        what: "closed-loop input matrix",
    },
    Derived {
        key: "closed_loop.c",
        export: "C_cl",
        rows: SIX_N_6,
        cols: N24,
        units: "SI (y_cl = [dP; A; X''_inertial; u])",
        what: "closed-loop output matrix",
    },
    Derived {
        key: "closed_loop.d",
        export: "D_cl",
        rows: SIX_N_6,
        cols: N6,
        units: "SI",
        what: "closed-loop feedthrough",
    },
];

/// A part of a signal vector: a fixed list of signals, or a per-module family (2N).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Block {
    /// The same signals for any N.
    Fixed(&'static [Signal]),
    /// Two signals per module.
    PerModule(PerModule),
}

impl Block {
    /// The number of signals for N modules.
    pub const fn count(&self, modules: usize) -> usize {
        match self {
            Block::Fixed(s) => s.len(),
            Block::PerModule(_) => 2 * modules,
        }
    }
}

/// A named group of a system's inputs or outputs (MATLAB's `InputGroup`, `OutputGroup`) and
/// its signals. A signal vector is a list of them, in order: its names, units and groups
/// all come from that one list.
pub type Grouped = (&'static str, Block);

/// The plant's inputs `[w; u]` (eq. 76).
pub const PLANT_INPUTS: [Grouped; 2] = [
    ("w", Block::Fixed(&DISTURBANCES)),
    ("u", Block::PerModule(CONTROLS)),
];

/// The plant's outputs `y_p = [dP; X'']` (eq. 76).
pub const PLANT_OUTPUTS: [Grouped; 2] = [
    ("dP", Block::PerModule(POSITIONS)),
    ("Xddot", Block::Fixed(&ACCELERATIONS)),
];

/// The sensor outputs `y_s = [dP; A]` (eqs. 69, 74), the controller's inputs.
pub const SENSOR_OUTPUTS: [Grouped; 2] = [
    ("dP", Block::PerModule(POSITIONS)),
    ("accel", Block::PerModule(ACCELEROMETERS)),
];

/// The controller's outputs u.
pub const CONTROLLER_OUTPUTS: [Grouped; 1] = [("u", Block::PerModule(CONTROLS))];

/// The closed loop's inputs w.
pub const CLOSED_LOOP_INPUTS: [Grouped; 1] = [("w", Block::Fixed(&DISTURBANCES))];

/// The closed loop's outputs `y_cl = [dP; A; X''_inertial; u]`.
pub const CLOSED_LOOP_OUTPUTS: [Grouped; 4] = [
    SENSOR_OUTPUTS[0],
    SENSOR_OUTPUTS[1],
    ("Xddot_inertial", Block::Fixed(&INERTIAL_ACCELERATIONS)),
    CONTROLLER_OUTPUTS[0],
];

#[cfg(feature = "alloc")]
mod names {
    use super::{Block, Grouped, PerModule, Signal};
    use alloc::format;
    use alloc::string::String;
    use alloc::vec::Vec;

    impl PerModule {
        /// The 2N names for N modules: `F_1x F_1z F_2x ...`.
        pub fn names(&self, modules: usize) -> Vec<String> {
            (1..=modules)
                .flat_map(|m| {
                    [
                        format!("{}_{m}x", self.prefix),
                        format!("{}_{m}z", self.prefix),
                    ]
                })
                .collect()
        }
    }

    impl Block {
        /// Names and units of the block's signals for N modules.
        pub fn signals(&self, modules: usize) -> Vec<(String, &'static str)> {
            match self {
                Block::Fixed(s) => owned(s),
                Block::PerModule(family) => family
                    .names(modules)
                    .into_iter()
                    .map(|n| (n, family.unit))
                    .collect(),
            }
        }
    }

    /// Names and units of a signal vector, as owned pairs.
    pub fn owned(signals: &[Signal]) -> Vec<(String, &'static str)> {
        signals
            .iter()
            .map(|s| (String::from(s.name), s.unit))
            .collect()
    }

    /// Names and units of the signals of `groups`, in order.
    pub fn signals(groups: &[Grouped], modules: usize) -> Vec<(String, &'static str)> {
        groups
            .iter()
            .flat_map(|(_, b)| b.signals(modules))
            .collect()
    }

    /// The inputs of the plant `[w; u]`: names and units ([`super::PLANT_INPUTS`]).
    pub fn inputs(modules: usize) -> Vec<(String, &'static str)> {
        signals(&super::PLANT_INPUTS, modules)
    }

    /// The outputs y_p = [dP; X''] of the plant: names and units.
    pub fn plant_outputs(modules: usize) -> Vec<(String, &'static str)> {
        signals(&super::PLANT_OUTPUTS, modules)
    }

    /// The sensor outputs y_s = [dP; A]: names and units.
    pub fn sensor_outputs(modules: usize) -> Vec<(String, &'static str)> {
        signals(&super::SENSOR_OUTPUTS, modules)
    }

    /// The outputs of the closed loop `y_cl = [dP; A; X''_inertial; u]`: names and units.
    pub fn closed_loop_outputs(modules: usize) -> Vec<(String, &'static str)> {
        signals(&super::CLOSED_LOOP_OUTPUTS, modules)
    }

    /// The states of the closed loop `[x_p; x_c]`: names and units.
    pub fn closed_loop_states() -> Vec<(String, &'static str)> {
        let mut v = owned(&super::STATES);
        v.extend(owned(&super::CONTROLLER_STATES));
        v
    }

    /// The 2N controls u: names and units.
    pub fn controls(modules: usize) -> Vec<(String, &'static str)> {
        signals(&super::CONTROLLER_OUTPUTS, modules)
    }
}

#[cfg(feature = "alloc")]
pub use names::{
    closed_loop_outputs, closed_loop_states, controls, inputs, owned, plant_outputs,
    sensor_outputs, signals,
};

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::String;
    use std::vec::Vec;
    use std::{format, panic};

    #[test]
    fn sizes_print_as_in_the_docs() {
        let printed: [(Size, &str); 5] = [
            (N6, "6"),
            (TWO_N, "2N"),
            (TWO_N_6, "2N+6"),
            (Size::umbilicals(3), "3U"),
            (Size::fixed(0), "0"),
        ];
        for (s, text) in printed {
            assert_eq!(format!("{s}"), text);
        }
        assert_eq!(TWO_N_6.of(4, 1), 14);
        assert_eq!(Size::umbilicals(3).of(4, 2), 6);
    }

    #[test]
    fn keys_and_export_names_are_unique() {
        let mut keys: Vec<&str> = MATRICES.iter().map(|e| e.key).collect();
        keys.extend(FACTORS.iter().map(|f| f.key));
        let mut exports: Vec<&str> = MATRICES.iter().map(|e| e.export).collect();
        exports.extend(FACTORS.iter().map(|f| f.export));
        for v in [&mut keys, &mut exports] {
            let n = v.len();
            v.sort_unstable();
            v.dedup();
            assert_eq!(v.len(), n, "{v:?}");
        }
        assert!(matrix("minv_k").is_some_and(|e| e.equation == "75"));
        assert!(matrix("no_such").is_none());
    }

    #[test]
    fn the_docs_list_every_matrix_with_its_size_and_equation() {
        let doc = include_str!("../../docs/model-output.md");
        for e in MATRICES {
            let key = format!("`{}`", e.key);
            let row = doc
                .lines()
                .find(|l| l.starts_with(&format!("| {key}")))
                .unwrap_or_else(|| panic!("docs/model-output.md has no row for {key}"));
            assert!(row.contains(e.equation), "{row}: equation {}", e.equation);
        }
    }

    #[cfg(feature = "alloc")]
    #[test]
    fn per_module_names() {
        assert_eq!(CONTROLS.names(2), ["F_1x", "F_1z", "F_2x", "F_2z"]);
        assert_eq!(sensor_outputs(1)[3], (String::from("a_1z"), "m/s^2"));
        assert_eq!(inputs(4).len(), 14);
        assert_eq!(plant_outputs(4).len(), 14);
        assert_eq!(closed_loop_outputs(3).len(), SIX_N_6.of(3, 0));
        assert_eq!(closed_loop_states().len(), N24.of(3, 2));
        assert_eq!(controls(3).len(), CONTROLLER[2].rows.of(3, 2));
    }

    #[test]
    fn signal_groups_have_the_sizes_of_the_matrices() {
        let count = |groups: &[Grouped], n: usize| -> usize {
            groups.iter().map(|(_, b)| b.count(n)).sum()
        };
        let rows = |key: &str| matrix(key).unwrap().rows;
        let cols = |key: &str| matrix(key).unwrap().cols;
        for n in [1, 3, 4] {
            assert_eq!(
                count(&PLANT_INPUTS, n),
                cols("b1").of(n, 0) + cols("b2").of(n, 0)
            );
            assert_eq!(count(&PLANT_OUTPUTS, n), rows("c").of(n, 0));
            assert_eq!(count(&SENSOR_OUTPUTS, n), rows("c_sensor").of(n, 0));
            assert_eq!(count(&SENSOR_OUTPUTS, n), CONTROLLER[1].cols.of(n, 0));
            assert_eq!(count(&CONTROLLER_OUTPUTS, n), CONTROLLER[2].rows.of(n, 0));
            assert_eq!(count(&CLOSED_LOOP_INPUTS, n), CLOSED_LOOP[1].cols.of(n, 0));
            assert_eq!(count(&CLOSED_LOOP_OUTPUTS, n), CLOSED_LOOP[2].rows.of(n, 0));
        }
        assert_eq!(STATES.len() + CONTROLLER_STATES.len(), N24.of(3, 2));
    }

    #[test]
    fn derived_names_are_unique_and_disjoint_from_the_contract() {
        let mut exports: Vec<&str> = MATRICES.iter().map(|e| e.export).collect();
        exports.extend(CONTROLLER.iter().chain(&CLOSED_LOOP).map(|d| d.export));
        let mut signals: Vec<&str> = STATES
            .iter()
            .chain(&CONTROLLER_STATES)
            .chain(&DISTURBANCES)
            .chain(&ACCELERATIONS)
            .chain(&INERTIAL_ACCELERATIONS)
            .map(|s| s.name)
            .collect();
        for v in [&mut exports, &mut signals] {
            let n = v.len();
            v.sort_unstable();
            v.dedup();
            assert_eq!(v.len(), n, "{v:?}");
        }
    }
}
