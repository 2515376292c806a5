//! The CasADi peer (feature `casadi`, bench/casadi/m4f.sh; not CI): CasADi's generated C for
//! W1 (`bench/casadi/w1.py --float`: `casadi_real` = float, `casadi_int` = int), compiled by
//! arm-none-eabi-gcc and linked as a static library, evaluated on the reference parameters
//! (glimit's W1f32 set 0), checked against glimit's f32 `state_space()`, and counted as the
//! generated functions are: a block of calls less the same block calling an empty function
//! of the same signature.

use core::hint::black_box;

use cortex_m::peripheral::SYST;
use cortex_m_semihosting::hprintln;
use glimit_firmware_compute::W1f32;

use super::{fail, paint, report, ticks, used};

/// A, B1, B2, C, D1, D2, dense and column-major (as nalgebra's): 144 + 72 + 72 + 144 + 72 + 72.
const PLANT: usize = 576;
const OFFSETS: [usize; 6] = [0, 144, 216, 288, 432, 504];
/// Room for CasADi's work vectors (its SX function needs none: `w1_work` says how many).
const WORK: usize = 64;

unsafe extern "C" {
    fn w1(arg: *const *const f32, res: *const *mut f32, iw: *mut i32, w: *mut f32, mem: i32)
    -> i32;
    fn w1_work(sz_arg: *mut i32, sz_res: *mut i32, sz_iw: *mut i32, sz_w: *mut i32) -> i32;
}

/// The empty function of `w1`'s signature.
#[inline(never)]
extern "C" fn nop_w1(
    arg: *const *const f32,
    res: *const *mut f32,
    _: *mut i32,
    _: *mut f32,
    _: i32,
) -> i32 {
    black_box((arg, res));
    0
}

/// CasADi's evaluation: checked, counted, its stack measured.
pub fn count(syst: &mut SYST, per_tick: u32) {
    let m = W1f32::reference();
    let p: [f32; 14] = [
        m.mass,
        m.ixx,
        m.iyy,
        m.izz,
        m.ixy,
        m.ixz,
        m.iyz,
        m.cm_x,
        m.cm_y,
        m.cm_z,
        m.k_scale_1,
        m.k_scale_2,
        m.c_scale_1,
        m.c_scale_2,
    ];
    let (mut sz_arg, mut sz_res, mut sz_iw, mut sz_w) = (0, 0, 0, 0);
    // SAFETY: w1_work writes the four sizes.
    unsafe { w1_work(&mut sz_arg, &mut sz_res, &mut sz_iw, &mut sz_w) };
    if sz_arg > 1 || sz_res > 6 || sz_iw as usize > WORK || sz_w as usize > WORK {
        hprintln!("casadi: w1 needs work vectors larger than the firmware's");
        fail();
    }
    let mut iw = [0i32; WORK];
    let mut w = [0f32; WORK];
    let mut out = [f32::NAN; PLANT];
    let arg = [p.as_ptr()];
    let base = out.as_mut_ptr();
    // SAFETY: every offset is within `out`.
    let res = OFFSETS.map(|k| unsafe { base.add(k) });
    let (iw, w) = (iw.as_mut_ptr(), w.as_mut_ptr());
    // SAFETY: `arg` points at 14 values, `res` at the six dense outputs (576 values in all),
    // `iw` and `w` at at least `w1_work`'s sizes.
    let call = || unsafe { w1(black_box(arg.as_ptr()), black_box(res.as_ptr()), iw, w, 0) };
    if call() != 0 {
        hprintln!("casadi: w1 failed");
        fail();
    }
    // The check: CasADi's f32 plant against glimit's f32 `state_space()`, entry by entry.
    let ss = m.state_space();
    let glimit = ss.as_slices();
    let (mut largest, mut worst, mut at) = (0f32, 0f32, 0usize);
    let k: usize = glimit.iter().map(|s| s.len()).sum();
    for (i, (g, c)) in glimit.iter().flat_map(|s| s.iter()).zip(&out).enumerate() {
        largest = largest.max(g.abs());
        let d = (c - g).abs();
        if d > worst || d.is_nan() {
            (worst, at) = (d, i);
        }
    }
    // Both are f32 evaluations of the same closed form in different operation orders (CasADi
    // inverts the inertia by its adjugate and determinant in its own order; glimit's CSE and
    // its sign placement differ): each entry is a sum of a few products of rounded terms, so
    // the two differ by some ulps of the largest terms; 1e-4 of the largest entry (~800 ulp
    // of it) is loose for that and tight for any wrong entry, sign or layout.
    let bound = 1e-4 * largest;
    hprintln!(
        "casadi check: {} entries, largest |entry| {:e}, max |casadi - glimit| {:e} at entry {} ({:e} of the largest; bound 1e-4)",
        k,
        largest,
        worst,
        at,
        worst / largest
    );
    if k != PLANT || !(worst <= bound) {
        hprintln!("casadi check failed");
        fail();
    }
    let n = 100;
    let nop = ticks(syst, || {
        for _ in 0..n {
            nop_w1(black_box(arg.as_ptr()), black_box(res.as_ptr()), iw, w, 0);
        }
    });
    let measured = ticks(syst, || {
        for _ in 0..n {
            call();
        }
    });
    report("f32 casadi_w1", per_tick, n, measured, nop);
    let sp = paint();
    call();
    hprintln!("stack f32 casadi_w1 {} bytes", used(sp));
    black_box(&out);
}
