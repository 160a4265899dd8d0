//! Four double-doubles at once in AVX2 registers, for kernels that run the
//! same chain on four independent values (the satellite's (t, x, y, z)
//! in the positions table, or four chains' theta). Each lane performs exactly the IEEE operations
//! of the scalar `fma_path` copies, in the same order, so the lanes give
//! the scalar bits; callers check the results for non-finite values (the
//! scalar operations' `finish` step) and fall back to the scalar path then.
//! Only inside functions compiled with `avx2` and `fma` enabled, called
//! where `cpu::has_avx2_fma()` holds.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

/// Four double-doubles: hi parts and lo parts.
#[derive(Clone, Copy)]
pub struct D4 {
    pub hi: __m256d,
    pub lo: __m256d,
}

/// `fma(a, b, c)` of `eft.rs`: fused where the build targets FMA,
/// otherwise the unfused a * b + c (as the scalar copies compute it).
#[inline(always)]
unsafe fn fma_like(a: __m256d, b: __m256d, c: __m256d) -> __m256d {
    #[cfg(target_feature = "fma")]
    {
        _mm256_fmadd_pd(a, b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        _mm256_add_pd(_mm256_mul_pd(a, b), c)
    }
}

#[inline(always)]
unsafe fn fast_two_sum(a: __m256d, b: __m256d) -> (__m256d, __m256d) {
    let s = _mm256_add_pd(a, b);
    (s, _mm256_sub_pd(b, _mm256_sub_pd(s, a)))
}

#[inline(always)]
unsafe fn two_sum(a: __m256d, b: __m256d) -> (__m256d, __m256d) {
    let s = _mm256_add_pd(a, b);
    let bb = _mm256_sub_pd(s, a);
    let e = _mm256_add_pd(_mm256_sub_pd(a, _mm256_sub_pd(s, bb)), _mm256_sub_pd(b, bb));
    (s, e)
}

/// x + y lane by lane: `ops::add_dd` (Alg. 6) without its `finish`.
///
/// # Safety
///
/// The CPU must have AVX2 and FMA (`cpu::has_avx2_fma()`); call it from a
/// function compiled with `#[target_feature(enable = "avx2,fma")]`.
#[inline(always)]
pub unsafe fn add(x: D4, y: D4) -> D4 {
    let (sh, sl) = two_sum(x.hi, y.hi);
    let (th, tl) = two_sum(x.lo, y.lo);
    let c = _mm256_add_pd(sl, th);
    let (vh, vl) = fast_two_sum(sh, c);
    let w = _mm256_add_pd(tl, vl);
    let (hi, lo) = fast_two_sum(vh, w);
    D4 { hi, lo }
}

/// x * y lane by lane: `fma_path::mul_dd_g::<true>` without its `finish`.
///
/// # Safety
///
/// The CPU must have AVX2 and FMA (`cpu::has_avx2_fma()`); call it from a
/// function compiled with `#[target_feature(enable = "avx2,fma")]`.
#[inline(always)]
pub unsafe fn mul(x: D4, y: D4) -> D4 {
    let ch = _mm256_mul_pd(x.hi, y.hi);
    let cl1 = _mm256_fmsub_pd(x.hi, y.hi, ch);
    let tl0 = _mm256_mul_pd(x.lo, y.lo);
    let tl1 = fma_like(x.hi, y.lo, tl0);
    let cl2 = fma_like(x.lo, y.hi, tl1);
    let cl3 = _mm256_add_pd(cl1, cl2);
    let (hi, lo) = fast_two_sum(ch, cl3);
    D4 { hi, lo }
}

/// x / y lane by lane: `fma_path::div_dd_g::<true>` without its `finish`
/// steps (nor those of the products and sums inside it). Where every step
/// is finite these do nothing, so a lane whose result is finite has the
/// scalar bits: a non-finite step makes the result non-finite (the
/// divisions are by y.hi, and y.hi = inf makes the first product NaN), and
/// the caller then takes the scalar division for that lane.
///
/// # Safety
///
/// The CPU must have AVX2 and FMA (`cpu::has_avx2_fma()`); call it from a
/// function compiled with `#[target_feature(enable = "avx2,fma")]`.
#[inline(always)]
pub unsafe fn div(x: D4, y: D4) -> D4 {
    let q1 = _mm256_div_pd(x.hi, y.hi);
    // -(y * q1) as `mul_f64_g::<true>`, whose form the build's target
    // features choose (Alg. 9 with the crate built for FMA, else Alg. 7)
    let ch = _mm256_mul_pd(y.hi, q1);
    let cl1 = _mm256_fmsub_pd(y.hi, q1, ch);
    #[cfg(target_feature = "fma")]
    let (mh, ml) = fast_two_sum(ch, fma_like(y.lo, q1, cl1));
    #[cfg(not(target_feature = "fma"))]
    let (mh, ml) = {
        let cl2 = _mm256_mul_pd(y.lo, q1);
        let (th, tl1) = fast_two_sum(ch, cl2);
        fast_two_sum(th, _mm256_add_pd(tl1, cl1))
    };
    let minus = _mm256_set1_pd(-0.0);
    let r = add(x, D4 { hi: _mm256_xor_pd(mh, minus), lo: _mm256_xor_pd(ml, minus) });
    let q2 = _mm256_div_pd(r.hi, y.hi);
    let p = _mm256_mul_pd(q2, y.hi);
    let e = _mm256_fmsub_pd(q2, y.hi, p);
    let r2 = _mm256_sub_pd(_mm256_add_pd(_mm256_sub_pd(_mm256_sub_pd(r.hi, p), e), r.lo), _mm256_mul_pd(q2, y.lo));
    let q3 = _mm256_div_pd(r2, y.hi);
    let (h, l) = fast_two_sum(q1, q2);
    // `ops::add_f64` of (h, l) and q3
    let (sh, sl) = two_sum(h, q3);
    let v = _mm256_add_pd(l, sl);
    let (hi, lo) = fast_two_sum(sh, v);
    D4 { hi, lo }
}

/// The same double-double in all four lanes.
///
/// # Safety
///
/// The CPU must have AVX2 and FMA (`cpu::has_avx2_fma()`); call it from a
/// function compiled with `#[target_feature(enable = "avx2,fma")]`.
#[inline(always)]
pub unsafe fn splat(hi: f64, lo: f64) -> D4 {
    D4 { hi: _mm256_set1_pd(hi), lo: _mm256_set1_pd(lo) }
}

/// Four consecutive double-doubles (hi, lo, hi, lo, ...) from memory, in
/// lane order (0, 2, 1, 3); `store` undoes the order.
///
/// # Safety
///
/// As `add`, and `p` must be valid for reading 8 consecutive f64 (any
/// alignment).
#[inline(always)]
pub unsafe fn load(p: *const f64) -> D4 {
    let a = _mm256_loadu_pd(p);
    let b = _mm256_loadu_pd(p.add(4));
    D4 { hi: _mm256_unpacklo_pd(a, b), lo: _mm256_unpackhi_pd(a, b) }
}

/// Inverse of `load`: writes (hi, lo) pairs in the original order.
///
/// # Safety
///
/// As `add`, and `p` must be valid for writing 8 consecutive f64 (any
/// alignment).
#[inline(always)]
pub unsafe fn store(v: D4, p: *mut f64) {
    _mm256_storeu_pd(p, _mm256_unpacklo_pd(v.hi, v.lo));
    _mm256_storeu_pd(p.add(4), _mm256_unpackhi_pd(v.hi, v.lo));
}

/// Whether every hi lane is finite.
///
/// # Safety
///
/// The CPU must have AVX2 and FMA (`cpu::has_avx2_fma()`); call it from a
/// function compiled with `#[target_feature(enable = "avx2,fma")]`.
#[inline(always)]
pub unsafe fn all_finite(v: D4) -> bool {
    // |hi| < inf for all lanes (NaN compares false)
    let abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), v.hi);
    let ok = _mm256_cmp_pd(abs, _mm256_set1_pd(f64::INFINITY), _CMP_LT_OQ);
    _mm256_movemask_pd(ok) == 0b1111
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dd::cpu::has_avx2_fma;
    use crate::dd::fma_path::mul_dd_g;
    use crate::dd::DD;

    /// Reproducible operands from `seed`: magnitudes 1e-20..1e20, both
    /// signs, low parts of full width.
    fn operands(mut s: f64) -> impl FnMut() -> DD {
        move || {
            s = (s * 3.7 + 0.123).fract();
            DD::from_f64((s - 0.5) * 10f64.powi((s * 40.0) as i32 - 20)) / DD::from_f64(3.0 + s)
        }
    }

    #[target_feature(enable = "avx2,fma")]
    unsafe fn lanes(x: [DD; 4], y: [DD; 4]) -> ([DD; 4], [DD; 4]) {
        let (a, b) = (load(x.as_ptr() as *const f64), load(y.as_ptr() as *const f64));
        let (mut s, mut p) = ([DD::ZERO; 4], [DD::ZERO; 4]);
        store(add(a, b), s.as_mut_ptr() as *mut f64);
        store(mul(a, b), p.as_mut_ptr() as *mut f64);
        (s, p)
    }

    #[target_feature(enable = "fma")]
    unsafe fn scalar_mul(x: DD, y: DD) -> DD {
        mul_dd_g::<true>(x, y)
    }

    #[target_feature(enable = "avx2,fma")]
    unsafe fn lanes_div(x: [DD; 4], y: [DD; 4]) -> [DD; 4] {
        let mut q = [DD::ZERO; 4];
        store(div(load(x.as_ptr() as *const f64), load(y.as_ptr() as *const f64)), q.as_mut_ptr() as *mut f64);
        q
    }

    #[target_feature(enable = "fma")]
    unsafe fn scalar_div(x: DD, y: DD) -> DD {
        crate::dd::fma_path::div_dd_g::<true>(x, y)
    }

    /// Oracle: the FMA copy of the `/` operator (itself the operator's bits
    /// in 1e-280..1e290, where Dekker's splitting is exact), lane by lane:
    /// the bits wherever the lane's quotient is finite,
    /// over magnitudes 1e-20..1e20, exact and near-exact quotients, zeros,
    /// infinities, NaN and overflowing quotients.
    #[test]
    fn division_lanes_have_the_operators_bits_where_finite() {
        if !has_avx2_fma() {
            return;
        }
        let mut next = operands(0.5772);
        let special = [
            DD::ZERO,
            DD::ONE,
            DD::from_f64(f64::INFINITY),
            DD::from_f64(f64::NAN),
            DD::from_f64(f64::MAX),
            DD::from_f64(1e-300),
        ];
        let (mut finite, mut total) = (0, 0);
        for i in 0..5000 {
            let mut x: [DD; 4] = std::array::from_fn(|_| next());
            let mut y: [DD; 4] = std::array::from_fn(|_| next());
            if i % 5 == 0 {
                x[2] = y[2] * DD::from_f64(3.0); // an exact quotient
            }
            if i % 11 == 0 {
                x[i % 4] = special[i % special.len()];
                y[(i + 1) % 4] = special[(i / 11) % special.len()];
            }
            // SAFETY: AVX2 and FMA checked above.
            let q = unsafe { lanes_div(x, y) };
            for k in 0..4 {
                let want = unsafe { scalar_div(x[k], y[k]) };
                // the operator (Dekker's TwoProd) agrees where its splitting neither overflows
                // nor leaves the normal range
                if [x[k].hi, y[k].hi, want.hi].iter().all(|v| *v == 0.0 || (1e-280..1e290).contains(&v.abs())) {
                    assert_eq!(want.to_parts(), (x[k] / y[k]).to_parts(), "FMA copy lane {k}");
                }
                total += 1;
                if q[k].hi.is_finite() {
                    finite += 1;
                    assert_eq!(q[k].to_parts(), want.to_parts(), "lane {k}: {:?} / {:?}", x[k], y[k]);
                }
            }
        }
        assert!(finite > total * 9 / 10, "{finite} of {total} lanes finite");
    }

    /// Oracle: the scalar operations (`+` and the FMA copy of the product),
    /// lane by lane, bit for bit, over magnitudes 1e-20..1e20 and both signs,
    /// cancellation included.
    #[test]
    fn lanes_have_the_scalar_bits() {
        if !has_avx2_fma() {
            return;
        }
        let mut next = operands(0.2718);
        for i in 0..5000 {
            let x: [DD; 4] = std::array::from_fn(|_| next());
            let mut y: [DD; 4] = std::array::from_fn(|_| next());
            if i % 7 == 0 {
                y[1] = -x[1] * (1.0 + 1e-20); // near-total cancellation in one lane
            }
            // SAFETY: AVX2 and FMA checked above.
            let (sum, prod) = unsafe { lanes(x, y) };
            for k in 0..4 {
                assert_eq!(sum[k], x[k] + y[k], "sum lane {k}");
                assert_eq!(prod[k], unsafe { scalar_mul(x[k], y[k]) }, "product lane {k}");
            }
        }
    }
}
