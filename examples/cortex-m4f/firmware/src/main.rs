//! The Cortex-M4F firmware: runs the report's discrete controller closed around the
//! generated W1 plant (`glimit_firmware_compute::run`) in f64 and in f32, prints every
//! step's state digest and every 25th step's state as exact bit patterns over semihosting
//! (the host recomputes and compares them), then counts instructions (SysTick under
//! `qemu -icount shift=0`), measures stacks (stack painting), and exits qemu.
#![no_std]
#![no_main]

use core::hint::black_box;

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use glimit::nalgebra::SVector;
use glimit::{SensorOutput, StateSpace};
use glimit_firmware_compute::{Loop, NS, NU, NW, NX, STEPS, Scalar, W1, W1f32, base, run};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    hprintln!("panic");
    fail()
}

fn fail() -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

const PAINT: u32 = 0xA5A5_5A5A;
const DEPTH: usize = 256 * 1024;

/// Fills the `DEPTH` bytes below the current stack pointer with a pattern.
#[inline(never)]
fn paint() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    let bottom = sp - DEPTH;
    for addr in (bottom..sp - 256).step_by(4) {
        // SAFETY: addresses below the live stack, in RAM, not used by anything else yet.
        unsafe { core::ptr::write_volatile(addr as *mut u32, PAINT) };
    }
    sp
}

/// The deepest address below `sp` that was written since `paint`.
#[inline(never)]
fn used(sp: usize) -> usize {
    let bottom = sp - DEPTH;
    let mut addr = bottom;
    // SAFETY: reads of the painted region.
    while addr < sp && unsafe { core::ptr::read_volatile(addr as *const u32) } == PAINT {
        addr += 4;
    }
    sp - addr
}

macro_rules! measured {
    ($module:ident, $t:ty, $model:ty, $kind:literal) => {
        /// The measured functions in one scalar type, one symbol each
        /// (`glimit_firmware::double::step`; their `.text` is what `nm` reports), the empty
        /// functions of the same signatures whose cost is subtracted, and the counting.
        mod $module {
            use super::*;
            /// One control step.
            #[inline(never)]
            pub fn step(l: &mut Loop<$t>, w: &SVector<$t, NW>) {
                l.step(w);
            }
            /// The controller alone: what a real target runs each sample.
            #[inline(never)]
            pub fn control(l: &mut Loop<$t>, y: &SVector<$t, NS>, u: &mut SVector<$t, NU>) {
                *u = l.control(y);
            }
            /// A payload mass change: update_state_space, sensor_output, the ZOH.
            #[inline(never)]
            pub fn set_mass(l: &mut Loop<$t>, mass: $t) -> bool {
                l.set_mass(mass)
            }
            /// The ZOH of the plant with its actuators.
            #[inline(never)]
            pub fn discretize(l: &mut Loop<$t>) -> bool {
                l.discretize()
            }
            /// The generated `update_state_space()`.
            #[inline(never)]
            pub fn update(m: &$model, ss: &mut StateSpace<$t, NU, NX>) {
                m.update_state_space(ss);
            }
            /// The generated `state_space()`, returned as `let ss = m.state_space()`
            /// receives it: built in the caller's slot (`*ss = m.state_space()` over a live
            /// plant would add a copy of it, 1905 instructions in f32).
            #[inline(never)]
            pub fn state_space(m: &$model) -> StateSpace<$t, NU, NX> {
                m.state_space()
            }
            /// The generated `state_space_to()`: every entry, into the caller's plant.
            #[inline(never)]
            pub fn state_space_to(m: &$model, ss: &mut StateSpace<$t, NU, NX>) {
                m.state_space_to(ss);
            }
            /// The generated `sensor_output()`, returned as `state_space()` is.
            #[inline(never)]
            pub fn sensor_output(m: &$model) -> SensorOutput<$t, NU, 12> {
                m.sensor_output()
            }
            #[inline(never)]
            pub fn nop_loop(l: &mut Loop<$t>, w: &SVector<$t, NW>) {
                black_box((l, w));
            }
            #[inline(never)]
            pub fn nop_control(l: &mut Loop<$t>, y: &SVector<$t, NS>, u: &mut SVector<$t, NU>) {
                black_box((l, y, u));
            }
            #[inline(never)]
            pub fn nop_model(m: &$model, ss: &mut StateSpace<$t, NU, NX>) {
                black_box((m, ss));
            }

            /// Counts each measured function on the scenario's values, and measures stacks.
            pub fn count(syst: &mut SYST, per_tick: u32) {
                let fresh = || match Loop::<$t>::new(<$t as Scalar>::model()) {
                    Some(l) => l,
                    None => fail(),
                };
                // The control step, over the scenario's first steps (the trajectory's own values:
                // soft-float f64 costs depend on the operands).
                let n = glimit_firmware_compute::MASS_CHANGE_AT as u32;
                let mut l = fresh();
                let measured = ticks(syst, || {
                    for k in 0..n as usize {
                        let w = base::<$t>(k);
                        step(black_box(&mut l), black_box(&w));
                    }
                });
                let mut l = fresh();
                let nop = ticks(syst, || {
                    for k in 0..n as usize {
                        let w = base::<$t>(k);
                        nop_loop(black_box(&mut l), black_box(&w));
                    }
                });
                report(concat!($kind, " control_step"), per_tick, n, measured, nop);
                // The controller alone, on the sensor readings of the same steps.
                let mut l = fresh();
                let mut ys = [SVector::<$t, NS>::zeros(); glimit_firmware_compute::MASS_CHANGE_AT];
                for (k, y) in ys.iter_mut().enumerate() {
                    *y = l.sense(&base::<$t>(k));
                    l.step(&base::<$t>(k));
                }
                let mut u = SVector::<$t, NU>::zeros();
                let mut l = fresh();
                let measured = ticks(syst, || {
                    for y in &ys {
                        control(black_box(&mut l), black_box(y), black_box(&mut u));
                    }
                });
                let mut l = fresh();
                let nop = ticks(syst, || {
                    for y in &ys {
                        nop_control(black_box(&mut l), black_box(y), black_box(&mut u));
                    }
                });
                report(concat!($kind, " controller"), per_tick, n, measured, nop);
                // The generated functions, on the reference model, each writing into storage
                // its caller owns: the in-place update and `state_space_to()` into a plant,
                // `state_space()` and `sensor_output()` into the binding they initialize. The
                // empty function takes two pointers as each of them does (`self` and the
                // plant, or the return slot).
                let m = <$t as Scalar>::model();
                let mut ss = m.state_space();
                let n = 100;
                let nop = ticks(syst, || {
                    for _ in 0..n {
                        nop_model(black_box(&m), black_box(&mut ss));
                    }
                });
                let measured = ticks(syst, || {
                    for _ in 0..n {
                        update(black_box(&m), black_box(&mut ss));
                    }
                });
                report(
                    concat!($kind, " update_state_space"),
                    per_tick,
                    n,
                    measured,
                    nop,
                );
                let measured = ticks(syst, || {
                    for _ in 0..n {
                        state_space_to(black_box(&m), black_box(&mut ss));
                    }
                });
                report(
                    concat!($kind, " state_space_to"),
                    per_tick,
                    n,
                    measured,
                    nop,
                );
                let measured = ticks(syst, || {
                    for _ in 0..n {
                        let fresh = state_space(black_box(&m));
                        black_box(&fresh);
                    }
                });
                report(concat!($kind, " state_space"), per_tick, n, measured, nop);
                let measured = ticks(syst, || {
                    for _ in 0..n {
                        let sensors = sensor_output(black_box(&m));
                        black_box(&sensors);
                    }
                });
                report(concat!($kind, " sensor_output"), per_tick, n, measured, nop);
                // The three plants agree to the bit: `state_space_to()` over a plant of NaN,
                // the update over one evaluated for other parameters, and `state_space()`.
                let plant = m.state_space();
                let mut to = plant;
                for entries in to.as_mut_slices() {
                    entries.fill(<$t as Scalar>::of(f64::NAN));
                }
                state_space_to(&m, &mut to);
                let mut other = m;
                <$t as Scalar>::set_mass(
                    &mut other,
                    <$t as Scalar>::of(glimit_firmware_compute::MASS_AFTER),
                );
                let mut updated = other.state_space();
                update(&m, &mut updated);
                let same = |x: &StateSpace<$t, NU, NX>| {
                    x.as_slices()
                        .iter()
                        .flat_map(|s| s.iter())
                        .zip(plant.as_slices().iter().flat_map(|s| s.iter()))
                        .all(|(a, b)| a.bits() == b.bits())
                };
                if !same(&to) || !same(&updated) {
                    hprintln!(
                        "{}: state_space_to, update_state_space and state_space disagree",
                        $kind
                    );
                    fail();
                }
                // The re-discretization and the whole mass change.
                let n = 4;
                let mut l = fresh();
                let nop = ticks(syst, || {
                    for _ in 0..n {
                        nop_loop(black_box(&mut l), black_box(&base::<$t>(0)));
                    }
                });
                let measured = ticks(syst, || {
                    for _ in 0..n {
                        black_box(discretize(black_box(&mut l)));
                    }
                });
                report(concat!($kind, " zoh_plant"), per_tick, n, measured, nop);
                let mass = <$t as Scalar>::of(glimit_firmware_compute::MASS_AFTER);
                let measured = ticks(syst, || {
                    for _ in 0..n {
                        black_box(set_mass(black_box(&mut l), mass));
                    }
                });
                report(concat!($kind, " mass_change"), per_tick, n, measured, nop);
                // Stacks.
                let mut l = fresh();
                let w = base::<$t>(100);
                let sp = paint();
                step(black_box(&mut l), black_box(&w));
                hprintln!("stack {} control_step {} bytes", $kind, used(sp));
                let y = l.sense(&w);
                let sp = paint();
                control(black_box(&mut l), black_box(&y), black_box(&mut u));
                hprintln!("stack {} controller {} bytes", $kind, used(sp));
                let sp = paint();
                black_box(set_mass(black_box(&mut l), mass));
                hprintln!("stack {} mass_change {} bytes", $kind, used(sp));
                let sp = paint();
                update(black_box(&m), black_box(&mut ss));
                hprintln!("stack {} update_state_space {} bytes", $kind, used(sp));
                let sp = paint();
                state_space_to(black_box(&m), black_box(&mut ss));
                hprintln!("stack {} state_space_to {} bytes", $kind, used(sp));
                let sp = paint();
                black_box(&state_space(black_box(&m)));
                hprintln!("stack {} state_space {} bytes", $kind, used(sp));
            }
        }
    };
}

measured!(double, f64, W1, "f64");
measured!(single, f32, W1f32, "f32");

/// SysTick counts down from this, on the processor clock.
const RELOAD: u32 = 0x00FF_FFFF;

/// SysTick ticks `f` takes (modulo 2^24: every block measured here is far shorter), on the
/// counter `main` configured (borrowed so that nothing reconfigures it meanwhile).
#[inline(never)]
fn ticks(_syst: &mut SYST, f: impl FnOnce()) -> u32 {
    let start = SYST::get_current();
    f();
    let end = SYST::get_current();
    start.wrapping_sub(end) & RELOAD
}

/// `2 n` instructions: a `subs; bne` loop.
#[inline(never)]
fn known_loop(n: u32) {
    // SAFETY: a register-only countdown loop.
    unsafe {
        core::arch::asm!("1:", "subs {0}, {0}, #1", "bne 1b", inout(reg) n => _,
            options(nomem, nostack));
    }
}

/// Prints `name` as instructions per call: `(ticks(f) - ticks(nop)) * per_tick / calls`.
fn report(name: &str, per_tick: u32, calls: u32, measured: u32, nop: u32) {
    let total = u64::from(measured.wrapping_sub(nop) & RELOAD) * u64::from(per_tick);
    // Tenths of an instruction; the resolution is per_tick / calls.
    let tenths = (10 * total + u64::from(calls) / 2) / u64::from(calls);
    hprintln!(
        "count {} {}.{} instructions per call ({} calls, resolution {} instructions per call)",
        name,
        tenths / 10,
        tenths % 10,
        calls,
        f64::from(per_tick) / f64::from(calls)
    );
}

/// The scenario, printed: `KIND step K DIGEST` every step, `KIND state K BITS...` every
/// 25th step and the last.
fn print_run<T: Scalar>(kind: &str) {
    let done = run::<T>(|k, l| {
        hprintln!("{} step {} {:016x}", kind, k, l.digest());
        if k % 25 == 0 || k == STEPS - 1 {
            let z = l.state();
            let mut line = Line::new();
            for v in z.iter() {
                line.push(v.bits());
            }
            hprintln!("{} state {} {}", kind, k, line);
        }
    });
    if done.is_none() {
        hprintln!("{} run: the plant cannot be discretized", kind);
        fail();
    }
}

/// The state's bit patterns, as one line of hex words.
struct Line {
    words: [u64; glimit_firmware_compute::NZ],
    len: usize,
}

impl Line {
    fn new() -> Line {
        Line {
            words: [0; glimit_firmware_compute::NZ],
            len: 0,
        }
    }

    fn push(&mut self, w: u64) {
        self.words[self.len] = w;
        self.len += 1;
    }
}

impl core::fmt::Display for Line {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for (i, w) in self.words[..self.len].iter().enumerate() {
            if i > 0 {
                f.write_str(" ")?;
            }
            write!(f, "{w:x}")?;
        }
        Ok(())
    }
}

#[entry]
fn main() -> ! {
    print_run::<f64>("f64");
    print_run::<f32>("f32");

    let Some(mut p) = cortex_m::Peripherals::take() else {
        fail()
    };
    let syst = &mut p.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_counter();
    // Calibration: a loop of a known instruction count. Under `-icount shift=0` one
    // instruction is 1 ns of virtual time; SysTick runs on the 25 MHz processor clock.
    let (small, large) = (1_000u32, 1_001_000u32);
    let t_small = ticks(syst, || known_loop(black_box(small)));
    let t_large = ticks(syst, || known_loop(black_box(large)));
    let known = 2 * (large - small);
    let dt = t_large.wrapping_sub(t_small) & RELOAD;
    // Each reading is quantized to one tick: the whole number of instructions per tick that
    // explains the loop to within one tick, or a failure.
    let per_tick = (known + dt / 2) / dt.max(1);
    if per_tick == 0 || known.abs_diff(per_tick * dt) > per_tick {
        hprintln!(
            "calibration: {} instructions took {} ticks: no whole number of instructions per tick (is qemu running with -icount shift=0?)",
            known,
            dt
        );
        fail();
    }
    hprintln!(
        "calibration: a loop of {} instructions took {} SysTick ticks: {} instructions per tick, {} counted",
        known,
        dt,
        per_tick,
        per_tick * dt
    );
    double::count(syst, per_tick);
    single::count(syst, per_tick);
    #[cfg(feature = "casadi")]
    casadi::count(syst, per_tick);
    hprintln!("done");
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

/// The CasADi peer (bench/casadi/m4f.sh).
#[cfg(feature = "casadi")]
mod casadi;
