//! Double-double ("double-word") arithmetic: an unevaluated sum `hi + lo`
//! of two f64 with `|lo| <= ulp(hi)/2`, about 106 significant bits.
//!
//! Algorithms follow Joldes, Muller & Popescu, "Tight and rigorous error
//! bounds for basic building blocks of double-word arithmetic", ACM TOMS 44
//! (2017); the algorithm numbers in comments are theirs. The "sloppy"
//! addition (their Alg. 5) is never used: it loses all accuracy under
//! cancellation. Bounds are in units of u^2 = 2^-106; the measured errors are
//! tabulated in docs/design.md and enforced by tests/test_dd_mpmath.py.
//!
//! Files: eft.rs (TwoSum, FastTwoSum, TwoProd), ops.rs (+ - * and
//! operators), div.rs (the divisions), explog.rs (exp, ln, ldexp), trig.rs
//! (sin_cos, atan2), trig_table.rs (sin_cos below 1e5 rad), fma_path.rs
//! (products with FMA, the dispatch macro), simd4.rs (four DDs in AVX2
//! lanes), lanes.rs (DDs in 4 AVX2 or 8 AVX-512 lanes, one value per lane,
//! bit for bit the scalar operations), cpu.rs (run-time CPU-feature
//! detection, which picks the FMA, AVX2 and AVX-512 copies), sample.rs (deterministic operands for tests/timing).
//! This module depends on nothing else in the crate.
//!
//! Non-finite values: NaN in gives NaN out; inf in gives inf or NaN as in
//! IEEE arithmetic (exceptions: the exact limits exp(-inf) = 0 and atan2
//! with an infinite argument); domain errors (sqrt of a negative, log of a
//! non-positive, sin/cos beyond 2^50 rad) give NaN. Nothing panics.

pub mod cpu;
mod div;
pub mod eft;
mod explog;
pub mod fma_path;
pub mod lanes;
mod ops;
mod sample;
pub mod simd4;
mod trig;
pub mod trig_lanes;
mod trig_table;

pub use div::div_dd_alg17;
/// Measurement-only variants (examples/dd_timing.rs times them; no
/// production code calls them).
pub use div::{div_dd_alg18, div_dd_long};
pub use eft::{fast_two_sum, two_prod, two_sum};
pub use explog::{EXP_MAX_ARG, EXP_MIN_ARG};
/// Measurement-only, as `div_dd_alg18`.
pub use ops::mul_dd_exact_cross;
pub use sample::sample_dds;
pub use trig::SIN_COS_MAX_ARG;

/// A double-double number `hi + lo`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DD {
    pub hi: f64,
    pub lo: f64,
}

impl DD {
    pub const ZERO: DD = DD { hi: 0.0, lo: 0.0 };
    pub const ONE: DD = DD { hi: 1.0, lo: 0.0 };
    pub const NAN: DD = DD { hi: f64::NAN, lo: f64::NAN };
    /// pi to 106+ bits.
    pub const PI: DD = DD { hi: std::f64::consts::PI, lo: 1.2246467991473532e-16 };
    /// 2 pi.
    pub const TAU: DD = DD { hi: std::f64::consts::TAU, lo: 2.4492935982947064e-16 };
    /// pi / 2.
    pub const FRAC_PI_2: DD = DD { hi: std::f64::consts::FRAC_PI_2, lo: 6.123233995736766e-17 };

    /// Builds a DD from a pair that is already normalised
    /// (`hi == fl(hi + lo)`, so `|lo| <= ulp(hi)/2`); see `is_normalised`.
    #[inline(always)]
    pub const fn from_parts(hi: f64, lo: f64) -> DD {
        DD { hi, lo }
    }

    /// Normalises an arbitrary pair `(a, b)` into a DD equal to `a + b`.
    #[inline(always)]
    pub fn from_sum(a: f64, b: f64) -> DD {
        let (hi, lo) = two_sum(a, b);
        DD::finite_or(hi, lo)
    }

    /// Exact product of two f64 as a DD.
    #[inline(always)]
    pub fn from_prod(a: f64, b: f64) -> DD {
        let (hi, lo) = two_prod(a, b);
        DD::finite_or(hi, lo)
    }

    #[inline(always)]
    pub const fn from_f64(x: f64) -> DD {
        DD { hi: x, lo: 0.0 }
    }

    /// The pair (hi, lo).
    #[inline(always)]
    pub fn to_parts(self) -> (f64, f64) {
        (self.hi, self.lo)
    }

    /// Nearest f64 (the high part: a normalised DD rounds to it).
    #[inline(always)]
    pub fn to_f64(self) -> f64 {
        self.hi
    }

    /// True when `hi == fl(hi + lo)` (the double-word condition every
    /// operation assumes of its inputs and guarantees of its results) or the
    /// pair is not finite.
    #[inline(always)]
    pub fn is_normalised(self) -> bool {
        !(self.hi.is_finite() && self.lo.is_finite()) || self.hi + self.lo == self.hi
    }

    #[inline(always)]
    pub fn is_finite(self) -> bool {
        self.hi.is_finite()
    }

    #[inline(always)]
    pub fn is_nan(self) -> bool {
        self.hi.is_nan()
    }

    /// Keeps a non-finite high part visible: error-free transforms of inf
    /// produce `lo = NaN`; the result is then `(hi, 0)` for inf and NaN for NaN.
    #[inline(always)]
    fn finite_or(hi: f64, lo: f64) -> DD {
        if hi.is_finite() {
            DD { hi, lo }
        } else {
            DD { hi, lo: 0.0 }
        }
    }

    #[inline(always)]
    pub fn abs(self) -> DD {
        if self.hi < 0.0 || (self.hi == 0.0 && self.lo < 0.0) {
            -self
        } else {
            self
        }
    }

    /// `self * self`, bit-identical to the product; without FMA it forms the
    /// equal cross products once (one TwoProd fewer).
    #[inline(always)]
    pub fn sqr(self) -> DD {
        ops::sqr_dd(self)
    }

    /// `self * p` exactly for `p` a power of two (barring overflow and
    /// underflow); see `ldexp` for an integer exponent.
    #[inline(always)]
    pub fn mul_pow2(self, p: f64) -> DD {
        DD { hi: self.hi * p, lo: self.lo * p }
    }

    /// Square root: f64 guess q refined by one Newton (Karp–Markstein) step
    /// with the residual a - q^2 formed exactly. sqrt(+-0) = +0, sqrt(inf) =
    /// inf, NaN for negative or NaN input.
    pub fn sqrt(self) -> DD {
        if self.hi.is_nan() || self.hi <= 0.0 {
            return if self.hi == 0.0 && self.lo == 0.0 { DD::ZERO } else { DD::NAN };
        }
        if self.hi.is_infinite() {
            return DD::from_f64(self.hi);
        }
        // Tiny inputs: scale by an even power of two so that the residual's
        // low part stays normal.
        if self.hi < 1e-270 {
            return self.ldexp(600).sqrt().ldexp(-300);
        }
        let q = self.hi.sqrt();
        let (p, e) = two_prod(q, q);
        // hi - p is exact (Sterbenz); r carries the rest of a - q^2
        let r = ((self.hi - p) - e) + self.lo;
        let c = r / (2.0 * q);
        let (hi, lo) = fast_two_sum(q, c);
        DD { hi, lo }
    }

    /// Integer power by binary exponentiation; negative n takes a reciprocal
    /// at the end.
    pub fn powi(self, n: i32) -> DD {
        let mut base = self;
        let mut m = n.unsigned_abs();
        let mut acc = DD::ONE;
        while m > 0 {
            if m & 1 == 1 {
                acc *= base;
            }
            m >>= 1;
            if m > 0 {
                base *= base;
            }
        }
        if n < 0 {
            DD::ONE / acc
        } else {
            acc
        }
    }

    #[inline(always)]
    pub fn max(self, o: DD) -> DD {
        if self >= o {
            self
        } else {
            o
        }
    }

    #[inline(always)]
    pub fn min(self, o: DD) -> DD {
        if self <= o {
            self
        } else {
            o
        }
    }
}

impl PartialOrd for DD {
    #[inline(always)]
    fn partial_cmp(&self, o: &DD) -> Option<std::cmp::Ordering> {
        match self.hi.partial_cmp(&o.hi) {
            Some(std::cmp::Ordering::Equal) => self.lo.partial_cmp(&o.lo),
            c => c,
        }
    }
}

impl From<f64> for DD {
    #[inline(always)]
    fn from(x: f64) -> DD {
        DD::from_f64(x)
    }
}

#[cfg(test)]
mod tests;
