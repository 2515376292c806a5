//! Multiply-add for generated code: `x * y + z`, fused into one instruction where the
//! hardware has one.
//!
//! Generated code writes every product that is added to something exactly once as
//! `fma(x, y, z)`. Where the build targets hardware fused multiply-add
//! (`target_feature = "fma"`, e.g. `-C target-cpu=native` or `x86-64-v3` on x86-64) and
//! `std` is linked (it provides [`f64::mul_add`], which is `const`), that is one FMA
//! instruction with a single rounding. Everywhere else it is `x * y + z`, two roundings, to
//! the bit what the unfused expression gives: a default x86-64 build and the Cortex-M4F
//! firmware compute identical numbers, and a build with FMA differs from them only by the
//! rounding of the products it fused (the fused result is the more accurate one).
//!
//! This is the contraction that C compilers apply on their own (`-ffp-contract=fast`, gcc's
//! default); Rust never contracts floating point, so the generator says where it may.

/// Whether [`fma`] and [`fmaf`] are fused in this build.
pub const FUSED: bool = cfg!(all(feature = "std", target_feature = "fma"));

/// `x * y + z`, with one rounding where [`FUSED`] (see the [module docs](self)).
#[inline(always)]
#[must_use]
pub const fn fma(x: f64, y: f64, z: f64) -> f64 {
    #[cfg(all(feature = "std", target_feature = "fma"))]
    {
        x.mul_add(y, z)
    }
    #[cfg(not(all(feature = "std", target_feature = "fma")))]
    {
        x * y + z
    }
}

/// `x * y + z` in `f32`, with one rounding where [`FUSED`] (see the [module docs](self)).
#[inline(always)]
#[must_use]
pub const fn fmaf(x: f32, y: f32, z: f32) -> f32 {
    #[cfg(all(feature = "std", target_feature = "fma"))]
    {
        x.mul_add(y, z)
    }
    #[cfg(not(all(feature = "std", target_feature = "fma")))]
    {
        x * y + z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fused_exactly_when_the_build_says_so() {
        // 0.1 * 10 is 1 + 2^-54 exactly: one rounding keeps the 2^-54, two lose it.
        let (x, y, z) = (0.1_f64, 10.0, -1.0);
        let unfused = x * y + z;
        assert_eq!(unfused, 0.0);
        if FUSED {
            assert_eq!(fma(x, y, z), 1.0 / 18_014_398_509_481_984.0); // 2^-54
        } else {
            assert_eq!(fma(x, y, z).to_bits(), unfused.to_bits());
        }
        let (a, b, c) = (0.1_f32, 10.0_f32, -1.0_f32);
        if FUSED {
            assert_ne!(fmaf(a, b, c), a * b + c);
        } else {
            assert_eq!(fmaf(a, b, c).to_bits(), (a * b + c).to_bits());
        }
    }

    #[test]
    fn usable_in_const_context() {
        const X: f64 = fma(3.0, 4.0, -2.0);
        const Y: f32 = fmaf(3.0, 4.0, -2.0);
        assert_eq!((X, Y), (10.0, 10.0));
    }
}
