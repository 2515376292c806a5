//! Compares the firmware's output (a file of `f64|f32 SET INDEX BITS` lines from qemu) with
//! the same computation on the host: f64 to 1e-12 relative, f32 to 1e-5 relative (f32 has
//! 24-bit significands and the closed loop runs 200 steps; both sides use IEEE arithmetic
//! without contraction, so agreement is in practice exact). Exit code 1 on a mismatch.

use std::process::ExitCode;

use glimit_firmware_compute::{SUMS, all};

fn main() -> ExitCode {
    let path = std::env::args()
        .nth(1)
        .expect("usage: glimit-firmware-host QEMU_OUTPUT");
    let text = std::fs::read_to_string(&path).expect("readable qemu output");
    let (d, s) = all();
    let mut worst = (0.0f64, 0.0f64);
    let mut seen = 0;
    for line in text.lines() {
        let parts: Vec<&str> = line.split_whitespace().collect();
        let [kind, set, index, bits] = parts[..] else {
            continue;
        };
        let (Ok(k), Ok(i)) = (set.parse::<usize>(), index.parse::<usize>()) else {
            continue;
        };
        if k >= 3 || i >= SUMS {
            continue;
        }
        let (target, host, slot) = match kind {
            "f64" => (
                f64::from_bits(u64::from_str_radix(bits, 16).unwrap()),
                d[k][i],
                &mut worst.0,
            ),
            "f32" => (
                f32::from_bits(u32::from_str_radix(bits, 16).unwrap()) as f64,
                s[k][i] as f64,
                &mut worst.1,
            ),
            _ => continue,
        };
        let rel = (target - host).abs() / host.abs().max(f64::MIN_POSITIVE);
        *slot = slot.max(rel);
        println!("{kind} set {k} sum {i}: target {target:.17e} host {host:.17e} rel {rel:.1e}");
        seen += 1;
    }
    println!(
        "worst relative difference: f64 {:.1e}, f32 {:.1e} ({seen} checksums)",
        worst.0, worst.1
    );
    if seen == 2 * 3 * SUMS && worst.0 <= 1e-12 && worst.1 <= 1e-5 {
        ExitCode::SUCCESS
    } else {
        println!("MISMATCH (or missing lines)");
        ExitCode::FAILURE
    }
}
