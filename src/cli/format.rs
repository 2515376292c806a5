//! Every number the command-line tool prints, formatted in one place: what each formatter
//! is for, and its cut-offs, side by side. The numbers themselves come from the library
//! (`glimit::analysis`); these functions only choose how they read. The plots' axis labels
//! (`report::plot::tick_label`, `hz_label`) are the plots' own.
//!
//! | formatter | for | plain decimal within | else |
//! |---|---|---|---|
//! | [`number`] | eigenvalues, time constants, frequencies of modes | `1e-4 <= |x| < 1e6` (and 0) | `{:e}` with the same digits |
//! | [`significant`] | a figure to a number of significant digits (tables of the report's files) | always | - |
//! | [`short`] | three significant digits, trailing zeros dropped (the residual acceleration) | `1e-3 <= |x| < 1e7` | `{:.2e}` |
//! | [`micro_g`] | an RMS acceleration in micro-g | `1e-3 <= |u| < 1e6` (and 0) | `{:.2e}` |
//! | [`number_down`] | a margin rounded towards zero, never above what was reached | always | `none` when not finite |
//! | [`time_cell`] | a time step in a CSV, without float noise | nine decimals, trailing zeros dropped | - |
//! | [`length_text`] | a travel or a limit | mm from 0.1 mm up | micrometres below; `unbounded` when not finite |
//! | [`db_text`] | a transmissibility in dB in a table column | above -200 dB | `< -200`, `pole`, `n/a` |
//! | [`modulus_text`] | an eigenvalue modulus of the sampled loop | 8 decimals, `1 - 3.2e-12` within 5e-9 of 1 | 4 significant digits from 10 |

use glimit::analysis::freq::db;
use glimit::analysis::robust::travel::MICRO_G;

/// `x` with `digits` decimals where that reads well (0, or 1e-4 <= |x| < 1e6), else in
/// scientific notation: an extreme spec's eigenvalues print in a few characters.
pub fn number(x: f64, digits: usize) -> String {
    if x == 0.0 || (1e-4..1e6).contains(&x.abs()) {
        format!("{x:.digits$}")
    } else {
        format!("{x:.digits$e}")
    }
}

/// `v` with `digits` significant digits in plain decimal (`0.174`, `126.8`).
pub fn significant(v: f64, digits: i32) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (digits - 1 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// `1.6`, `0.43`, `0.0125`, `12.5`: three significant digits, no trailing zeros (`2.50e-7`
/// below 0.001, `1.00e9` from 1e7).
pub fn short(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    if !(1e-3..1e7).contains(&x.abs()) {
        return format!("{x:.2e}");
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `x` with `decimals` digits after the point, rounded towards zero.
pub fn number_down(x: f64, decimals: i32) -> String {
    if !x.is_finite() {
        return String::from("none");
    }
    let scale = 10f64.powi(decimals);
    format!("{:.*}", decimals as usize, (x * scale).trunc() / scale)
}

/// A time in plain decimal, without the float noise of `k h` (`0.35`, not
/// `0.35000000000000003`): nine decimals, trailing zeros dropped.
pub fn time_cell(t: f64) -> String {
    let s = format!("{t:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// A length: `9.61 mm`, or `0.85 um` below 0.1 mm; `unbounded` when not finite.
pub fn length_text(m: f64) -> String {
    // A travel whose step response does not settle (an unstable loop) is unbounded, not
    // `inf mm`.
    if !m.is_finite() {
        return String::from("unbounded");
    }
    if m.abs() >= 1e-4 || m == 0.0 {
        format!("{:.2} mm", m * 1e3)
    } else {
        format!("{:.2} um", m * 1e6)
    }
}

/// A dB figure: `-21.9`, `< -200` for zero (or less), `pole` where the response is
/// unbounded (a pole on the imaginary axis), `n/a` where there is none.
pub fn db_text(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() && db(v) > -200.0 => format!("{:7.1}", db(v)),
        Some(v) if v.is_finite() => format!("{:>7}", "< -200"),
        Some(_) => format!("{:>7}", "pole"),
        None => format!("{:>7}", "n/a"),
    }
}

/// A band RMS (m/s^2) in micro-g: `0.43`, `3.1e-4`.
pub fn micro_g(x: f64) -> String {
    let u = x / MICRO_G;
    if u == 0.0 || (1e-3..1e6).contains(&u.abs()) {
        short(u)
    } else {
        format!("{u:.2e}")
    }
}

/// A largest eigenvalue modulus: 8 decimals near 1 (`1 - 3.20e-12` closer than that), else
/// 4 significant digits.
pub fn modulus_text(m: f64) -> String {
    if (m - 1.0).abs() < 5e-9 && m != 1.0 {
        if m < 1.0 {
            format!("1 - {:.2e}", 1.0 - m)
        } else {
            format!("1 + {:.2e}", m - 1.0)
        }
    } else if m < 10.0 {
        format!("{m:.8}")
    } else {
        format!("{m:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each formatter on both sides of its cut-offs (the others are tested where they are
    /// used: `significant` and `time_cell` in `report`, `short`, `micro_g` and
    /// `modulus_text` in `report::noise`).
    #[test]
    fn each_cut_off_on_both_sides() {
        assert_eq!(number(1e-4, 2), "0.00");
        assert_eq!(number(9.9e-5, 2), "9.90e-5");
        assert_eq!(number(999_999.0, 1), "999999.0");
        assert_eq!(number(1e6, 1), "1.0e6");
        assert_eq!(number(0.0, 3), "0.000");
        assert_eq!(number_down(2.399, 1), "2.3");
        // A miss keeps its sign, however small.
        assert_eq!(number_down(-0.05, 1), "-0.0");
        assert_eq!(number_down(f64::NEG_INFINITY, 1), "none");
        assert_eq!(length_text(9.61e-3), "9.61 mm");
        assert_eq!(length_text(1e-4), "0.10 mm");
        assert_eq!(length_text(8.5e-7), "0.85 um");
        assert_eq!(length_text(0.0), "0.00 mm");
        assert_eq!(length_text(f64::INFINITY), "unbounded");
        assert_eq!(db_text(Some(0.1)), "  -20.0");
        assert_eq!(db_text(Some(0.0)), " < -200");
        assert_eq!(db_text(Some(f64::INFINITY)), "   pole");
        assert_eq!(db_text(None), "    n/a");
    }
}
