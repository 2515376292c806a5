//! The Cortex-M4F firmware: computes `glimit_firmware_compute::all()`, prints every checksum
//! as an exact bit pattern over semihosting, measures the stack one `state_space()` call
//! uses (stack painting), and exits qemu.
#![no_std]
#![no_main]

use core::hint::black_box;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use glimit_firmware_compute::{W1, W1f32, all};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    hprintln!("panic");
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

const PAINT: u32 = 0xA5A5_5A5A;
const DEPTH: usize = 32 * 1024;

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

#[inline(never)]
fn one_call_f64(m: &W1) -> f64 {
    black_box(m.state_space()).a[(6, 0)]
}

#[inline(never)]
fn one_call_f32(m: &W1f32) -> f32 {
    black_box(m.state_space()).a[(6, 0)]
}

#[entry]
fn main() -> ! {
    let (d, s) = all();
    for (k, sums) in d.iter().enumerate() {
        for (i, v) in sums.iter().enumerate() {
            hprintln!("f64 {} {} {:016x}", k, i, v.to_bits());
        }
    }
    for (k, sums) in s.iter().enumerate() {
        for (i, v) in sums.iter().enumerate() {
            hprintln!("f32 {} {} {:08x}", k, i, v.to_bits());
        }
    }
    let m = black_box(W1::set(0));
    let sp = paint();
    black_box(one_call_f64(&m));
    hprintln!("stack f64 state_space {}", used(sp));
    let m = black_box(W1f32::set(0));
    let sp = paint();
    black_box(one_call_f32(&m));
    hprintln!("stack f32 state_space {}", used(sp));
    hprintln!("done");
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}
