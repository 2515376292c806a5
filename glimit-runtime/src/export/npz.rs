//! The `.npz` archive (`numpy.load`): every contract matrix under its contract key, the
//! uncertainty factors as `uncertainty.<key>.left` / `.right`, the controller's and the
//! closed loop's matrices, every system's signal names and units, and the `meta` JSON.
//!
//! An `.npz` is a zip archive of `.npy` files; numpy reads stored (uncompressed) entries, so
//! this module writes them itself: a stored entry is its bytes and a CRC-32, which is
//! simpler than a zip crate that would need `std` in this `no_std`-capable crate (see the
//! comment in `Cargo.toml`). Format references: NumPy's NEP 1 (`.npy` version 1.0) and
//! PKWARE's APPNOTE.TXT 6.3 sections 4.3.7 (local header), 4.3.12 (central directory) and
//! 4.3.16 (end of central directory), without zip64.

use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;

use nalgebra::DMatrix;

use super::{ExportError, Meta, Systems, finite_exports};
use crate::matrices::Matrices;

/// The `.npz` bytes of `m` and `systems`, with `meta` when given; or which entry is not
/// finite.
///
/// Keys: the contract's (`mass_matrix`, ..., `d2_sensor`), `uncertainty.<key>.left` and
/// `.right`, `controller.ac` ... and `closed_loop.a` ... (with a controller), for every
/// system `S` of `systems` (`sys`, `sys_sensor`, `K`, `sys_cl`) `S.state_names`,
/// `S.input_names`, `S.output_names` and the same with `_units` (1-d unicode arrays), and
/// `meta` (a 0-d unicode array holding the JSON of [`Meta::value`]).
pub fn npz(m: &Matrices, systems: &Systems, meta: Option<&Meta>) -> Result<Vec<u8>, ExportError> {
    finite_exports(m, systems)?;
    let mut zip = Zip::default();
    for (key, x) in m.named() {
        zip.add(&format!("{key}.npy"), &npy_f64(x))?;
    }
    for (key, pair) in m.named_factors() {
        zip.add(&format!("uncertainty.{key}.left.npy"), &npy_f64(&pair.left))?;
        zip.add(
            &format!("uncertainty.{key}.right.npy"),
            &npy_f64(&pair.right),
        )?;
    }
    for s in systems.all() {
        for (d, x) in s.own_matrices() {
            zip.add(&format!("{}.npy", d.key), &npy_f64(x))?;
        }
        for (what, signals) in [
            ("state", &s.states),
            ("input", &s.inputs),
            ("output", &s.outputs),
        ] {
            let names: Vec<&str> = signals.iter().map(|(n, _)| n.as_str()).collect();
            let units: Vec<&str> = signals.iter().map(|(_, u)| *u).collect();
            zip.add(
                &format!("{}.{what}_names.npy", s.name),
                &npy_str(&names, true),
            )?;
            zip.add(
                &format!("{}.{what}_units.npy", s.name),
                &npy_str(&units, true),
            )?;
        }
    }
    if let Some(meta) = meta {
        let text = meta.value(m).to_string();
        zip.add("meta.npy", &npy_str(&[&text], false))?;
    }
    zip.finish()
}

/// The `.npy` 1.0 header for `descr` and `shape`: magic, version, little-endian u16 length,
/// a Python dict literal padded with spaces and a newline to a multiple of 64 bytes.
fn npy_header(descr: &str, shape: &str) -> Vec<u8> {
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    let unpadded = 6 + 2 + 2 + dict.len() + 1;
    dict.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    // At most 63 bytes of padding on a short dict: far below u16::MAX.
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// A matrix as a C-order (row-major) little-endian f64 array of its shape.
fn npy_f64(m: &DMatrix<f64>) -> Vec<u8> {
    let mut out = npy_header("<f8", &format!("({}, {})", m.nrows(), m.ncols()));
    for row in m.row_iter() {
        for x in row.iter() {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    out
}

/// Strings as a fixed-width UTF-32 (`<U`) array: 1-d of their count, or 0-d for one string
/// (`vector == false`).
fn npy_str(items: &[&str], vector: bool) -> Vec<u8> {
    let width = items
        .iter()
        .map(|s| s.chars().count())
        .max()
        .unwrap_or(0)
        .max(1);
    let shape = if vector {
        format!("({},)", items.len())
    } else {
        String::from("()")
    };
    let mut out = npy_header(&format!("<U{width}"), &shape);
    for s in items {
        let mut n = 0;
        for c in s.chars() {
            out.extend_from_slice(&u32::from(c).to_le_bytes());
            n += 1;
        }
        for _ in n..width {
            out.extend_from_slice(&0u32.to_le_bytes());
        }
    }
    out
}

/// CRC-32 of ISO 3309 / ITU-T V.42 (the zip checksum): reflected polynomial 0xEDB88320.
pub(crate) fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = (crc >> 1) ^ (0xEDB8_8320 & (crc & 1).wrapping_neg());
        }
    }
    !crc
}

/// A zip archive of stored entries, written into memory.
#[derive(Default)]
struct Zip {
    bytes: Vec<u8>,
    central: Vec<u8>,
    entries: u16,
}

/// MS-DOS date of 1980-01-01 (the earliest zip can say): a fixed time keeps the archive
/// reproducible, byte for byte.
const DOS_DATE: u16 = (1 << 5) | 1;

impl Zip {
    fn add(&mut self, name: &str, data: &[u8]) -> Result<(), ExportError> {
        let too_large = || ExportError::TooLarge(String::from(name));
        let size = u32::try_from(data.len()).map_err(|_| too_large())?;
        let offset = u32::try_from(self.bytes.len()).map_err(|_| too_large())?;
        let name_len = u16::try_from(name.len()).map_err(|_| too_large())?;
        self.entries = self.entries.checked_add(1).ok_or_else(too_large)?;
        let crc = crc32(data);
        // Version 2.0, no flags, method 0 (stored), time 0, date, CRC, sizes, name length,
        // no extra field: the part the local header and the central record share.
        let mut common = Vec::with_capacity(26);
        for v in [20u16, 0, 0, 0, DOS_DATE] {
            common.extend_from_slice(&v.to_le_bytes());
        }
        for v in [crc, size, size] {
            common.extend_from_slice(&v.to_le_bytes());
        }
        common.extend_from_slice(&name_len.to_le_bytes());
        common.extend_from_slice(&0u16.to_le_bytes());
        self.bytes.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        self.bytes.extend_from_slice(&common);
        self.bytes.extend_from_slice(name.as_bytes());
        self.bytes.extend_from_slice(data);
        // Central record: made by version 2.0, the shared part, no comment, disk 0, no
        // attributes, the local header's offset, the name.
        self.central
            .extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        self.central.extend_from_slice(&20u16.to_le_bytes());
        self.central.extend_from_slice(&common);
        for v in [0u16, 0, 0] {
            self.central.extend_from_slice(&v.to_le_bytes());
        }
        self.central.extend_from_slice(&0u32.to_le_bytes());
        self.central.extend_from_slice(&offset.to_le_bytes());
        self.central.extend_from_slice(name.as_bytes());
        Ok(())
    }

    fn finish(mut self) -> Result<Vec<u8>, ExportError> {
        let too_large = || ExportError::TooLarge(String::from("the archive"));
        let offset = u32::try_from(self.bytes.len()).map_err(|_| too_large())?;
        let size = u32::try_from(self.central.len()).map_err(|_| too_large())?;
        self.bytes.extend_from_slice(&self.central);
        self.bytes.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        for v in [0u16, 0, self.entries, self.entries] {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        self.bytes.extend_from_slice(&size.to_le_bytes());
        self.bytes.extend_from_slice(&offset.to_le_bytes());
        self.bytes.extend_from_slice(&0u16.to_le_bytes());
        Ok(self.bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_check_value() {
        // The catalogued check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn npy_headers_are_aligned_and_terminated() {
        for h in [npy_header("<f8", "(12, 0)"), npy_header("<U17", "(3,)")] {
            assert_eq!(h.len() % 64, 0, "{h:?}");
            assert_eq!(h.last(), Some(&b'\n'));
            let len = u16::from_le_bytes([h[8], h[9]]) as usize;
            assert_eq!(len + 10, h.len());
        }
        let s = npy_str(&["ab", "c"], true);
        let header = npy_header("<U2", "(2,)").len();
        assert_eq!(s.len(), header + 2 * 2 * 4);
        assert_eq!(&s[header + 8..header + 12], &u32::from('c').to_le_bytes());
    }
}
