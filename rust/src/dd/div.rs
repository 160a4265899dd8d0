//! Division: DD / f64 (Joldes–Muller–Popescu Alg. 15) and DD / DD. `div_dd`
//! is the one the `/` operator uses; `div_dd_alg17` (one f64 division deep)
//! is the one the geodesic right-hand side uses. `div_dd_alg18` and
//! `div_dd_long` (QD's long division as written) are measurement-only: no
//! production code calls them; they stay so that examples/dd_timing.rs can
//! time them against the others (recorded in docs/design.md).

use super::eft::{fast_two_sum, two_prod, two_sum};
use super::ops::{add_dd, add_f64, finish, mul_dd, mul_f64};
use super::DD;

/// DD / f64, Alg. 15 (DWDivFP3): relative error <= 3u^2.
#[inline(always)]
pub fn div_f64(x: DD, y: f64) -> DD {
    let th = x.hi / y;
    let (ph, pl) = two_prod(th, y);
    let dh = x.hi - ph;
    let dt = dh - pl;
    let d = dt + x.lo;
    let tl = d / y;
    let (zh, zl) = fast_two_sum(th, tl);
    finish(zh, zl, || x.hi / y)
}

/// DD / DD as used by the `/` operator: QD's long division (`div_dd_long`)
/// with its last remainder formed in f64, as accurate (2.0u^2 max observed,
/// against 4.8u^2 for Alg. 18 and 7.7u^2 for Alg. 17) and 1.3x faster; the
/// comparison is in docs/design.md. Its body is `fma_path::div_dd_g`
/// (the copy for kernels compiled with FMA shares it).
#[inline(always)]
pub fn div_dd(x: DD, y: DD) -> DD {
    super::fma_path::div_dd_g::<false>(x, y)
}

/// DD / DD, Alg. 17 (DWDivDW2): relative error <= 15u^2 + 56u^3.
#[inline(always)]
pub fn div_dd_alg17(x: DD, y: DD) -> DD {
    let th = x.hi / y.hi;
    // r = y * th by DWTimesFP1 (Alg. 7)
    let (ch, cl1) = two_prod(y.hi, th);
    let cl2 = y.lo * th;
    let (th2, tl1) = fast_two_sum(ch, cl2);
    let tl2 = tl1 + cl1;
    let (rh, rl) = fast_two_sum(th2, tl2);
    let (pih, pil) = two_sum(x.hi, -rh);
    let dh = pil - rl;
    let dl = dh + x.lo;
    let d = pih + dl;
    let tl = d / y.hi;
    let (zh, zl) = fast_two_sum(th, tl);
    finish(zh, zl, || x.hi / y.hi)
}

/// DD / DD, Alg. 18 (DWDivDW3): a double-word reciprocal of y from the exact
/// residual 1 - yh*th, then one DD product; relative error <= 9.8u^2.
/// Measurement-only (examples/dd_timing.rs); nothing else calls it.
#[inline(always)]
pub fn div_dd_alg18(x: DD, y: DD) -> DD {
    let th = 1.0 / y.hi;
    // rh = 1 - yh*th is exactly representable: one FMA, or TwoProd and two
    // exact subtractions (1 - p is exact by Sterbenz, the rest by
    // representability of the result).
    let (p, e) = two_prod(y.hi, th);
    let rh = (1.0 - p) - e;
    let rl = -(y.lo * th);
    let (eh, el) = two_sum(rh, rl);
    let d = mul_f64(DD { hi: eh, lo: el }, th);
    let m = add_f64(d, th);
    let z = mul_dd(x, m);
    finish(z.hi, z.lo, || x.hi / y.hi)
}

/// DD / DD by long division as in Bailey's QD library: three f64 quotient
/// digits q1, q2, q3, each from the remainder left by the previous ones
/// (remainders formed with Alg. 7/9 products and Alg. 6 sums).
/// Measurement-only (examples/dd_timing.rs); `div_dd` is its production form.
#[inline(always)]
pub fn div_dd_long(x: DD, y: DD) -> DD {
    let q1 = x.hi / y.hi;
    let r = add_dd(x, -mul_f64(y, q1));
    let q2 = r.hi / y.hi;
    let r = add_dd(r, -mul_f64(y, q2));
    let q3 = r.hi / y.hi;
    let (h, l) = fast_two_sum(q1, q2);
    let z = add_f64(DD { hi: h, lo: l }, q3);
    finish(z.hi, z.lo, || x.hi / y.hi)
}
