//! `DD::sin_cos` in SIMD lanes: the table-driven path of `trig_table.rs`
//! (`sin_cos_fast::<true>`, the copy the scalar path runs on an FMA CPU),
//! operation for operation, one argument per lane. The lanes that the
//! scalar code sends elsewhere (x = 0, |x| beyond ~1e5 rad, NaN, next to a
//! zero of the result) are marked in the returned mask; the caller computes
//! those with the scalar `DD::sin_cos`, so every lane has the scalar bits.

#![cfg(target_arch = "x86_64")]

use super::lanes::{fast_two_sum, two_sum, Lane, DL};
use super::trig_table::{table, C1, C2, CF, FAST_MAX_M, INV_PI256, NEAR_ZERO, PI256, S1, S2, SF};

/// `trig::round_nearest` lane by lane.
#[inline(always)]
unsafe fn round_nearest<V: Lane>(x: V) -> V {
    let m = V::splat(6_755_399_441_055_744.0); // 1.5 * 2^52
    x.add(m).sub(m)
}

/// (sin x, cos x) and the lanes the scalar code computes by another path.
///
/// # Safety
///
/// The CPU features of `V`, inlined into a function compiled with them.
#[inline(always)]
pub unsafe fn sin_cos<V: Lane>(x: DL<V>) -> (DL<V>, DL<V>, V::Mask) {
    let zero = V::splat(0.0);
    let m = round_nearest(x.hi.mul(V::splat(INV_PI256)));
    let m0 = m.eq(zero);
    // the reduction x - m pi/256 (b = x itself where m = 0)
    let (p0h, p0l) = (m.mul(V::splat(PI256[0])), V::fmsub(m, V::splat(PI256[0]), m.mul(V::splat(PI256[0]))));
    let p1h = m.mul(V::splat(PI256[1]));
    let p1l = V::fmsub(m, V::splat(PI256[1]), p1h);
    let s = x.hi.sub(p0h);
    let (e1, f1) = two_sum(x.lo, p0l.neg());
    let (e2, f2) = two_sum(e1, p1h.neg());
    let rest = f1.add(f2).sub(p1l).sub(m.mul(V::splat(PI256[2])));
    let (h, l) = two_sum(s, e2);
    let (h, l) = fast_two_sum(h, l.add(rest));
    let b = DL { hi: V::select(m0, x.hi, h), lo: V::select(m0, x.lo, l) };
    // m = 128 k + j, k = sign(m) floor((|m| + 64) / 128)
    let ka = m.abs().add(V::splat(64.0)).mul(V::splat(1.0 / 128.0)).floor();
    let k = V::select(m.lt(zero), ka.neg(), ka);
    let j = m.sub(k.mul(V::splat(128.0)));
    let j0 = j.eq(zero);
    let fast = m.abs().le(V::splat(FAST_MAX_M));
    let near_zero = V::and(j0, b.hi.abs().lt(V::splat(NEAR_ZERO)));
    let other = V::or(V::or(V::not(fast), near_zero), x.hi.eq(zero));
    // the series
    let y = b.mul_fma(b);
    let yh = y.hi;
    let p = V::splat(SF[0]).add(yh.mul(V::splat(SF[1]).add(yh.mul(V::splat(SF[2])))));
    let q = V::splat(CF[0]).add(yh.mul(V::splat(CF[1]).add(yh.mul(V::splat(CF[2])))));
    let ts = DL::splat(S1).add(y.mul_fma(DL::splat(S2).add(y.mul_f64_fma(p))));
    let tc = DL::splat(C1).add(y.mul_fma(DL::splat(C2).add(y.mul_f64_fma(q))));
    let sb = b.add(b.mul_fma(y).mul_fma(ts));
    let cb = y.mul_fma(tc).add_f64(V::splat(1.0));
    // the table entry of |j| (lanes with j = 0 keep the series' own values)
    let ja = j.abs().to_array();
    let (mut sh, mut sl, mut ch, mut cl) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
    let t = table();
    for i in 0..V::N {
        // |j| <= 64 for the fast lanes; others (NaN, huge) read entry 0, unused
        let idx = if ja[i] <= 64.0 { ja[i] as usize } else { 0 };
        let (sj, cj) = t[idx];
        (sh[i], sl[i], ch[i], cl[i]) = (sj.hi, sj.lo, cj.hi, cj.lo);
    }
    let sj = DL { hi: V::from_array(&sh), lo: V::from_array(&sl) };
    let cj = DL { hi: V::from_array(&ch), lo: V::from_array(&cl) };
    let sj = DL::select(j.lt(zero), sj.neg(), sj);
    let s_t = sj.mul_fma(cb).add(cj.mul_fma(sb));
    let c_t = cj.mul_fma(cb).sub(sj.mul_fma(sb));
    let sr = DL::select(j0, sb, s_t);
    let cr = DL::select(j0, cb, c_t);
    // quadrant k mod 4 (k & 3 of the integer, negative k included)
    let quad = k.sub(V::splat(4.0).mul(k.mul(V::splat(0.25)).floor()));
    let (q1, q2, q3) = (quad.eq(V::splat(1.0)), quad.eq(V::splat(2.0)), quad.eq(V::splat(3.0)));
    let (ns, nc) = (sr.neg(), cr.neg());
    let sin = DL::select(q1, cr, DL::select(q2, ns, DL::select(q3, nc, sr)));
    let cos = DL::select(q1, ns, DL::select(q2, nc, DL::select(q3, sr, cr)));
    (sin, cos, other)
}
