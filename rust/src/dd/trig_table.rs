//! sin_cos for |x| below ~1e5 rad (every phase the orbits produce), tuned
//! for latency: one reduction x = m pi/256 + b straight to |b| <= pi/512,
//! m = 128 k + j with |j| <= 64, a 65-entry table of sin/cos(j pi/256)
//! (|j pi/256| <= pi/4: no cancellation in either), and two short independent
//! series for sin b and cos b (no square root), so the dependent chain is
//! about half that of the general path in trig.rs.
//!
//! Reduction: m = round(x 256/pi) <= 2^23; with pi/256 = c0 + c1 + c2 + ...
//! (the four-part pi/2 scaled by 2^-7, exact), x.hi - m c0 is exact
//! (Sterbenz: m != 0 and |b| <= pi/512 put x.hi within a factor 2 of m c0),
//! the next terms (x.lo, the low part of m c0, m c1) are summed by TwoSum,
//! and what remains (rounding parts and m c2, all below 1e-26) in float64:
//! absolute error < 1e-42; the omitted m c3 < 4e-45. Relative to |b| >=
//! `NEAR_ZERO`, or to results >= sin(pi/512) when j != 0, that is < 1e-33.
//! Closer to a zero of sin or cos the caller uses the general path.
//!
//! Series on |b| <= 6.14e-3 (y = b^2 <= 3.77e-5):
//!   sin b = b + b y (S1 + y (S2 + y P(y))),  P = s3 + y (s4 + y s5) in float64,
//!   cos b = 1 + y (C1 + y (C2 + y Q(y))),    Q = c3 + y (c4 + y c5) in float64;
//! first omitted terms b^13/13! and b^12/12! < 7e-36 relative; the float64
//! tails carry terms < 1.1e-17 (sin) and < 7.5e-17 (cos) relative, so their
//! rounding stays below 0.7 u^2.

use super::eft::{fast_two_sum, two_sum};
use super::fma_path::{mul_dd_g, mul_f64_g, two_prod_g};
use super::trig::{sin_cos_series, PIO2};
use super::DD;
use std::sync::OnceLock;

/// pi/256 in four parts (the pi/2 parts of trig.rs divided by 128, exact).
pub(super) const PI256: [f64; 4] = [PIO2[0] / 128.0, PIO2[1] / 128.0, PIO2[2] / 128.0, PIO2[3] / 128.0];
pub(super) const INV_PI256: f64 = 256.0 / std::f64::consts::PI;
/// Largest |m| of the fast path (|x| < 2^23 pi/256 ~ 1.03e5 rad).
pub(super) const FAST_MAX_M: f64 = 8_388_608.0;
/// Below this |b| with j = 0 the result is next to a zero: general path.
pub(super) const NEAR_ZERO: f64 = 1e-9;

/// 1/3!, 1/5! (signed) and 1/2!, 1/4! as double-doubles (mpmath, 60 digits).
pub(super) const S1: DD = DD { hi: -0.16666666666666666, lo: -9.25185853854297e-18 };
pub(super) const S2: DD = DD { hi: 0.008333333333333333, lo: 1.1564823173178714e-19 };
pub(super) const C1: DD = DD { hi: -0.5, lo: 0.0 };
pub(super) const C2: DD = DD { hi: 0.041666666666666664, lo: 2.3129646346357427e-18 };
/// -1/7!, 1/9!, -1/11! and -1/6!, 1/8!, -1/10! in float64.
pub(super) const SF: [f64; 3] = [-1.984126984126984e-4, 2.7557319223985893e-6, -2.505210838544172e-8];
pub(super) const CF: [f64; 3] = [-1.388888888888889e-3, 2.48015873015873e-5, -2.755731922398589e-7];

/// (sin, cos)(j pi/256), j = 0..=64 (|node| <= pi/4, so neither series
/// cancels), from the Taylor series of the node formed as the reduction
/// forms m (c0 + c1 + c2) (28 terms: truncation < 1e-40).
pub(super) fn table() -> &'static [(DD, DD); 65] {
    static T: OnceLock<[(DD, DD); 65]> = OnceLock::new();
    T.get_or_init(|| {
        std::array::from_fn(|j| {
            let j = j as f64;
            let node = DD::from_prod(j, PI256[0]) + DD::from_prod(j, PI256[1]) + DD::from_prod(j, PI256[2]);
            sin_cos_series(node, 28)
        })
    })
}

/// (sin x, cos x) when |round(x 256/pi)| <= FAST_MAX_M and x is not next
/// to a zero of the result; None otherwise (the caller's general path).
#[inline(always)]
pub(super) fn sin_cos_fast<const FMA: bool>(x: DD) -> Option<(DD, DD)> {
    let m = super::trig::round_nearest(x.hi * INV_PI256);
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN goes to the general path
    if !(m.abs() <= FAST_MAX_M) {
        return None;
    }
    let b = if m == 0.0 {
        x
    } else {
        let (p0h, p0l) = two_prod_g::<FMA>(m, PI256[0]);
        let (p1h, p1l) = two_prod_g::<FMA>(m, PI256[1]);
        let s = x.hi - p0h; // exact (Sterbenz)
        let (e1, f1) = two_sum(x.lo, -p0l);
        let (e2, f2) = two_sum(e1, -p1h);
        let rest = ((f1 + f2) - p1l) - m * PI256[2];
        let (h, l) = two_sum(s, e2);
        let (h, l) = fast_two_sum(h, l + rest);
        DD { hi: h, lo: l }
    };
    // m = 128 k + j with |j| <= 64: x = k pi/2 + j pi/256 + b; k rounds
    // |m| / 128 half away from zero, so -x takes the mirror path (odd sin,
    // even cos, bit for bit)
    let mi = m as i64;
    let k = mi.signum() * ((mi.abs() + 64) >> 7);
    let j = mi - 128 * k;
    if j == 0 && b.hi.abs() < NEAR_ZERO {
        return None;
    }
    let mul = mul_dd_g::<FMA>;
    let y = mul(b, b);
    let yh = y.hi;
    let p = SF[0] + yh * (SF[1] + yh * SF[2]);
    let q = CF[0] + yh * (CF[1] + yh * CF[2]);
    let ts = S1 + mul(y, S2 + mul_f64_g::<FMA>(y, p));
    let tc = C1 + mul(y, C2 + mul_f64_g::<FMA>(y, q));
    let sb = b + mul(mul(b, y), ts);
    let cb = 1.0 + mul(y, tc);
    let (s, c) = if j == 0 {
        (sb, cb)
    } else {
        let (sj, cj) = table()[j.unsigned_abs() as usize];
        let sj = if j < 0 { -sj } else { sj };
        (mul(sj, cb) + mul(cj, sb), mul(cj, cb) - mul(sj, sb))
    };
    Some(match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    })
}
