//! The 14-symbol reference model (`specs/glimit-symbolic.toml`), shared by the tests and the
//! benchmarks (W1).

/// The benchmark workload W1: mass, inertia, cm and per-umbilical scales at run time.
#[derive(glimit::IsolatorModel, Clone, Copy, Debug)]
#[isolator(spec = "specs/glimit-symbolic.toml")]
pub struct GLimitSymbolic {
    pub mass: f64,
    pub ixx: f64,
    pub iyy: f64,
    pub izz: f64,
    pub ixy: f64,
    pub ixz: f64,
    pub iyz: f64,
    pub cm_x: f64,
    pub cm_y: f64,
    pub cm_z: f64,
    pub k_scale_1: f64,
    pub k_scale_2: f64,
    pub c_scale_1: f64,
    pub c_scale_2: f64,
}

impl GLimitSymbolic {
    /// The value of the runtime parameter `name`.
    pub fn value(&self, name: &str) -> Option<f64> {
        Some(match name {
            "mass" => self.mass,
            "ixx" => self.ixx,
            "iyy" => self.iyy,
            "izz" => self.izz,
            "ixy" => self.ixy,
            "ixz" => self.ixz,
            "iyz" => self.iyz,
            "cm_x" => self.cm_x,
            "cm_y" => self.cm_y,
            "cm_z" => self.cm_z,
            "k_scale_1" => self.k_scale_1,
            "k_scale_2" => self.k_scale_2,
            "c_scale_1" => self.c_scale_1,
            "c_scale_2" => self.c_scale_2,
            _ => return None,
        })
    }

    /// The reference values (the `[parameters]` of the spec).
    pub const REFERENCE: GLimitSymbolic = GLimitSymbolic {
        mass: 25.0,
        ixx: 0.55,
        iyy: 0.60,
        izz: 0.95,
        ixy: 0.010,
        ixz: -0.020,
        iyz: 0.015,
        cm_x: 0.010,
        cm_y: -0.005,
        cm_z: 0.080,
        k_scale_1: 1.0,
        k_scale_2: 1.0,
        c_scale_1: 1.0,
        c_scale_2: 1.0,
    };
}
