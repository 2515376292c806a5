//! Builds generated models for `thumbv7em-none-eabihf` (Cortex-M4F): `#![no_std]`, no
//! allocator, no `std`. CI runs
//! `cargo build --manifest-path tests/no-std/Cargo.toml --target thumbv7em-none-eabihf --release`.
#![no_std]
#![deny(warnings)]

use glimit::{IsolatorModel, StateSpace};

/// The reference spec, every matrix a constant.
#[derive(glimit::IsolatorModel)]
#[isolator(spec = "../../specs/glimit.toml")]
pub struct GLimit;

/// The reference spec with its 14 runtime parameters, in f32 for the FPU of the M4F.
#[derive(glimit::IsolatorModel)]
#[isolator(spec = "../../specs/glimit-symbolic.toml", scalar = f32)]
pub struct GLimitF32 {
    pub mass: f32,
    pub ixx: f32,
    pub iyy: f32,
    pub izz: f32,
    pub ixy: f32,
    pub ixz: f32,
    pub iyz: f32,
    pub cm_x: f32,
    pub cm_y: f32,
    pub cm_z: f32,
    pub k_scale_1: f32,
    pub k_scale_2: f32,
    pub c_scale_1: f32,
    pub c_scale_2: f32,
}

/// The four-module spec.
#[derive(glimit::IsolatorModel)]
#[isolator(spec = "../../specs/quad.toml")]
pub struct Quad {
    pub k_cool: f64,
}

/// The plant of a runtime configuration, checked: what firmware would call.
#[unsafe(no_mangle)]
pub extern "C" fn glimit_state_space(model: &GLimitF32, out: &mut StateSpace<f32, 6, 12>) -> bool {
    match model.try_state_space() {
        Ok(ss) => {
            *out = ss;
            true
        }
        Err(_) => false,
    }
}

/// A_p of the numeric spec, from flash.
pub static A: glimit::__private::nalgebra::SMatrix<f64, 12, 12> = GLimit::STATE_SPACE.a;

/// The four-module sensor map.
pub fn quad_sensors(k_cool: f64) -> glimit::SensorOutput<f64, 8, 16> {
    Quad { k_cool }.sensor_output()
}
