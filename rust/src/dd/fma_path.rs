//! The double-double products (and the DD / DD division) with TwoProd as one fused multiply-add, for
//! kernels compiled twice: a plain copy and one inside
//! `#[target_feature(enable = "fma")]`, chosen at run time by
//! `cpu::has_fma` (`fma_dispatch!`, used by `rk/lincomb.rs`, the geodesic
//! right-hand side, the world lines and the Minkowski algebra). TwoProd is exact either way and every other
//! operation is the one of `ops.rs` (the crate-wide `fma` helper included),
//! so each function returns the same bits as its operator; only the speed
//! depends on the CPU (Dekker's splitting costs ~17 flops, the FMA form 2).
//! `FMA = true` only inside FMA-enabled functions.

use super::eft::{fast_two_sum, fma, two_prod};
use super::ops::{add_dd, add_f64, finish};
use super::DD;

/// a * b = p + e exactly: one FMA when `FMA`, else Dekker's TwoProd.
#[inline(always)]
pub fn two_prod_g<const FMA: bool>(a: f64, b: f64) -> (f64, f64) {
    if FMA {
        let p = a * b;
        (p, a.mul_add(b, -p))
    } else {
        two_prod(a, b)
    }
}

/// `x * y` (DD * DD), the same bits as the operator.
#[inline(always)]
pub fn mul_dd_g<const FMA: bool>(x: DD, y: DD) -> DD {
    let (ch, cl1) = two_prod_g::<FMA>(x.hi, y.hi);
    let tl0 = x.lo * y.lo;
    let tl1 = fma(x.hi, y.lo, tl0);
    let cl2 = fma(x.lo, y.hi, tl1);
    let cl3 = cl1 + cl2;
    let (zh, zl) = fast_two_sum(ch, cl3);
    finish(zh, zl, || x.hi * y.hi)
}

/// `x * y` (DD * f64), the same bits as the operator.
#[inline(always)]
pub fn mul_f64_g<const FMA: bool>(x: DD, y: f64) -> DD {
    let (ch, cl1) = two_prod_g::<FMA>(x.hi, y);
    #[cfg(target_feature = "fma")]
    let (zh, zl) = fast_two_sum(ch, fma(x.lo, y, cl1));
    #[cfg(not(target_feature = "fma"))]
    let (zh, zl) = {
        let cl2 = x.lo * y;
        let (th, tl1) = fast_two_sum(ch, cl2);
        let tl2 = tl1 + cl1;
        fast_two_sum(th, tl2)
    };
    finish(zh, zl, || x.hi * y)
}

/// `x / y` (DD / DD), the operator's division (`div::div_dd`, QD's long
/// division with its last remainder formed in f64), the same bits.
#[inline(always)]
pub fn div_dd_g<const FMA: bool>(x: DD, y: DD) -> DD {
    let q1 = x.hi / y.hi;
    let r = add_dd(x, -mul_f64_g::<FMA>(y, q1));
    let q2 = r.hi / y.hi;
    // The last digit q3 ~ u^2 q1 needs only a few correct bits: its
    // remainder r - q2*y is formed in f64 (r.hi - p is exact by Sterbenz).
    let (p, e) = two_prod_g::<FMA>(q2, y.hi);
    let r2 = (((r.hi - p) - e) + r.lo) - q2 * y.lo;
    let q3 = r2 / y.hi;
    let (h, l) = fast_two_sum(q1, q2);
    let z = add_f64(DD { hi: h, lo: l }, q3);
    finish(z.hi, z.lo, || x.hi / y.hi)
}

/// The run-time choice between a kernel's two copies: `f::<true>(args)`
/// inside a function compiled with FMA where the CPU has it, else
/// `f::<false>(args)`; both give the same bits (TwoProd is exact either
/// way), only the speed differs. `f` is a path to a function generic over
/// `const FMA: bool` marked `#[inline(always)]`, so its whole body is
/// compiled into the FMA-enabled copy; each argument is given as
/// `name: type = value` (the copy is a free function, so a method passes
/// its receiver as an ordinary argument), e.g.
///
/// ```text
/// fma_dispatch!(NominalWorldLine::eval_impl(me: &NominalWorldLine = self, tau: DD = tau) -> (Vec4, Vec4))
/// ```
macro_rules! fma_dispatch {
    ($($f:ident)::+ ($($a:ident: $t:ty = $e:expr),* $(,)?) -> $r:ty) => {{
        #[cfg_attr(target_arch = "x86_64", target_feature(enable = "fma"))]
        unsafe fn fused($($a: $t),*) -> $r {
            $($f)::+::<true>($($a),*)
        }
        if $crate::dd::cpu::has_fma() {
            // SAFETY: has_fma() is true only on a CPU with FMA.
            unsafe { fused($($e),*) }
        } else {
            $($f)::+::<false>($($e),*)
        }
    }};
}
pub(crate) use fma_dispatch;

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    unsafe fn products_fma(x: DD, y: DD) -> (DD, DD, (f64, f64)) {
        (mul_dd_g::<true>(x, y), mul_f64_g::<true>(x, y.hi), two_prod_g::<true>(x.hi, y.hi))
    }

    /// Oracle: the operators of `ops.rs` (the plain path, Dekker's TwoProd);
    /// the FMA path must give their bits (run where the CPU has FMA).
    #[test]
    fn fma_path_products_have_the_operators_bits() {
        let mut s = 0.318_25_f64;
        let mut next = move || {
            s = (s * 3.7 + 0.123).fract();
            DD::from_f64((s - 0.5) * 10f64.powi((s * 40.0) as i32 - 20)) / DD::from_f64(3.0)
        };
        for _ in 0..2000 {
            let (x, y) = (next(), next());
            let want = (x * y, x * y.hi, two_prod(x.hi, y.hi));
            #[cfg(target_arch = "x86_64")]
            if crate::dd::cpu::has_fma() {
                // SAFETY: the CPU supports FMA (checked just above).
                assert_eq!(unsafe { products_fma(x, y) }, want);
            }
        }
    }
}
