//! Double-doubles in SIMD lanes, one independent value per lane: 4 lanes in
//! AVX2 registers, 8 in AVX-512, for kernels that run the same chain for
//! several users at once (`position/lanes.rs`) or for several satellites
//! of one solve (`position/centre.rs`).
//!
//! Bit-identity with the scalar path is by construction: every lane
//! performs exactly the IEEE operations of the scalar function it mirrors,
//! in the same order, with the same choice of fused or unfused steps. The
//! scalar code has two kinds of products, and so do the lanes:
//!
//! - `mul_fma` / `mul_f64_fma`: the `fma_path` copies with `FMA = true`
//!   (TwoProd as one fused multiply-subtract), for code the scalar path runs
//!   inside `fma_dispatch!` (the lanes only run where the CPU has FMA, so
//!   the scalar path on the same CPU runs those copies too);
//! - `mul` / `mul_f64` / `div_f64` / `div`: the operators of `ops.rs` and
//!   `div.rs`, TwoProd by Dekker's splitting, for code the scalar path
//!   writes with `*` and `/`.
//!
//! Both make the crate-wide `fma` helper (the cross terms) fused only where
//! the build targets FMA (`cfg(target_feature = "fma")`), as `eft.rs` does.
//! `finish` (a non-finite high part gives the plain f64 operation, lo = 0)
//! is a per-lane select, so inf and NaN lanes follow the scalar rules too.
//!
//! `Lane` abstracts the register: `F4` (AVX2 + FMA, `__m256d`) and `F8`
//! (AVX-512F, `__m512d`). Every method is `unsafe` and `#[inline(always)]`:
//! it must be inlined into a function compiled with the matching
//! `#[target_feature]`, called only where `cpu.rs` detected the features.

#![cfg(target_arch = "x86_64")]
// One safety condition for every method (the module doc and `Lane`'s): the CPU
// features of the register type, inlined into a function compiled with them.
#![allow(clippy::missing_safety_doc)]

use super::DD;
use std::arch::x86_64::*;

/// A register of `N` f64 lanes and its comparison masks.
///
/// # Safety
///
/// Every method requires the CPU features of the implementation (AVX2 and
/// FMA for `F4`, AVX-512F for `F8`) and must be inlined into a function
/// compiled with them.
pub trait Lane: Copy {
    const N: usize;
    type Mask: Copy;
    unsafe fn splat(x: f64) -> Self;
    /// Lanes from `p[0..N]`.
    unsafe fn load(p: &[f64]) -> Self;
    /// Lanes into `p[0..N]`.
    unsafe fn store(self, p: &mut [f64]);
    unsafe fn add(self, o: Self) -> Self;
    unsafe fn sub(self, o: Self) -> Self;
    unsafe fn mul(self, o: Self) -> Self;
    unsafe fn div(self, o: Self) -> Self;
    unsafe fn sqrt(self) -> Self;
    /// The largest integer <= self (exact).
    unsafe fn floor(self) -> Self;
    /// fl(a * b - c), one rounding.
    unsafe fn fmsub(a: Self, b: Self, c: Self) -> Self;
    /// fl(a * b + c), one rounding.
    unsafe fn fmadd(a: Self, b: Self, c: Self) -> Self;
    unsafe fn neg(self) -> Self;
    unsafe fn abs(self) -> Self;
    /// Ordered comparisons (false where either is NaN).
    unsafe fn lt(self, o: Self) -> Self::Mask;
    unsafe fn le(self, o: Self) -> Self::Mask;
    unsafe fn eq(self, o: Self) -> Self::Mask;
    /// `m ? a : b` lane by lane.
    unsafe fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    unsafe fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    unsafe fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    unsafe fn not(a: Self::Mask) -> Self::Mask;
    /// Bit i set where lane i of the mask is set.
    unsafe fn bits(m: Self::Mask) -> u32;
    /// The lanes as an array (the first `N` entries).
    #[inline(always)]
    unsafe fn to_array(self) -> [f64; 8] {
        let mut a = [0.0; 8];
        self.store(&mut a);
        a
    }
    /// Lanes from the first `N` entries of an array.
    #[inline(always)]
    unsafe fn from_array(a: &[f64; 8]) -> Self {
        Self::load(a)
    }
}

/// Four f64 lanes in AVX2 (with FMA).
#[derive(Clone, Copy)]
pub struct F4(pub __m256d);

/// Eight f64 lanes in AVX-512F.
#[derive(Clone, Copy)]
pub struct F8(pub __m512d);

impl Lane for F4 {
    const N: usize = 4;
    type Mask = __m256d;
    #[inline(always)]
    unsafe fn splat(x: f64) -> Self {
        F4(_mm256_set1_pd(x))
    }
    #[inline(always)]
    unsafe fn load(p: &[f64]) -> Self {
        F4(_mm256_loadu_pd(p[..4].as_ptr()))
    }
    #[inline(always)]
    unsafe fn store(self, p: &mut [f64]) {
        _mm256_storeu_pd(p[..4].as_mut_ptr(), self.0)
    }
    #[inline(always)]
    unsafe fn add(self, o: Self) -> Self {
        F4(_mm256_add_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn sub(self, o: Self) -> Self {
        F4(_mm256_sub_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn mul(self, o: Self) -> Self {
        F4(_mm256_mul_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn div(self, o: Self) -> Self {
        F4(_mm256_div_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn sqrt(self) -> Self {
        F4(_mm256_sqrt_pd(self.0))
    }
    #[inline(always)]
    unsafe fn floor(self) -> Self {
        F4(_mm256_round_pd::<0x09>(self.0)) // toward -inf, no exceptions
    }
    #[inline(always)]
    unsafe fn fmsub(a: Self, b: Self, c: Self) -> Self {
        F4(_mm256_fmsub_pd(a.0, b.0, c.0))
    }
    #[inline(always)]
    unsafe fn fmadd(a: Self, b: Self, c: Self) -> Self {
        F4(_mm256_fmadd_pd(a.0, b.0, c.0))
    }
    #[inline(always)]
    unsafe fn neg(self) -> Self {
        F4(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)))
    }
    #[inline(always)]
    unsafe fn abs(self) -> Self {
        F4(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0))
    }
    #[inline(always)]
    unsafe fn lt(self, o: Self) -> __m256d {
        _mm256_cmp_pd(self.0, o.0, _CMP_LT_OQ)
    }
    #[inline(always)]
    unsafe fn le(self, o: Self) -> __m256d {
        _mm256_cmp_pd(self.0, o.0, _CMP_LE_OQ)
    }
    #[inline(always)]
    unsafe fn eq(self, o: Self) -> __m256d {
        _mm256_cmp_pd(self.0, o.0, _CMP_EQ_OQ)
    }
    #[inline(always)]
    unsafe fn select(m: __m256d, a: Self, b: Self) -> Self {
        F4(_mm256_blendv_pd(b.0, a.0, m))
    }
    #[inline(always)]
    unsafe fn and(a: __m256d, b: __m256d) -> __m256d {
        _mm256_and_pd(a, b)
    }
    #[inline(always)]
    unsafe fn or(a: __m256d, b: __m256d) -> __m256d {
        _mm256_or_pd(a, b)
    }
    #[inline(always)]
    unsafe fn not(a: __m256d) -> __m256d {
        _mm256_xor_pd(a, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)))
    }
    #[inline(always)]
    unsafe fn bits(m: __m256d) -> u32 {
        _mm256_movemask_pd(m) as u32
    }
}

impl Lane for F8 {
    const N: usize = 8;
    type Mask = __mmask8;
    #[inline(always)]
    unsafe fn splat(x: f64) -> Self {
        F8(_mm512_set1_pd(x))
    }
    #[inline(always)]
    unsafe fn load(p: &[f64]) -> Self {
        F8(_mm512_loadu_pd(p[..8].as_ptr()))
    }
    #[inline(always)]
    unsafe fn store(self, p: &mut [f64]) {
        _mm512_storeu_pd(p[..8].as_mut_ptr(), self.0)
    }
    #[inline(always)]
    unsafe fn add(self, o: Self) -> Self {
        F8(_mm512_add_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn sub(self, o: Self) -> Self {
        F8(_mm512_sub_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn mul(self, o: Self) -> Self {
        F8(_mm512_mul_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn div(self, o: Self) -> Self {
        F8(_mm512_div_pd(self.0, o.0))
    }
    #[inline(always)]
    unsafe fn sqrt(self) -> Self {
        F8(_mm512_sqrt_pd(self.0))
    }
    #[inline(always)]
    unsafe fn floor(self) -> Self {
        F8(_mm512_roundscale_pd::<0x09>(self.0)) // toward -inf, no exceptions
    }
    #[inline(always)]
    unsafe fn fmsub(a: Self, b: Self, c: Self) -> Self {
        F8(_mm512_fmsub_pd(a.0, b.0, c.0))
    }
    #[inline(always)]
    unsafe fn fmadd(a: Self, b: Self, c: Self) -> Self {
        F8(_mm512_fmadd_pd(a.0, b.0, c.0))
    }
    #[inline(always)]
    unsafe fn neg(self) -> Self {
        F8(_mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(i64::MIN))))
    }
    #[inline(always)]
    unsafe fn abs(self) -> Self {
        F8(_mm512_castsi512_pd(_mm512_and_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(i64::MAX))))
    }
    #[inline(always)]
    unsafe fn lt(self, o: Self) -> __mmask8 {
        _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0)
    }
    #[inline(always)]
    unsafe fn le(self, o: Self) -> __mmask8 {
        _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0)
    }
    #[inline(always)]
    unsafe fn eq(self, o: Self) -> __mmask8 {
        _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0)
    }
    #[inline(always)]
    unsafe fn select(m: __mmask8, a: Self, b: Self) -> Self {
        F8(_mm512_mask_blend_pd(m, b.0, a.0))
    }
    #[inline(always)]
    unsafe fn and(a: __mmask8, b: __mmask8) -> __mmask8 {
        a & b
    }
    #[inline(always)]
    unsafe fn or(a: __mmask8, b: __mmask8) -> __mmask8 {
        a | b
    }
    #[inline(always)]
    unsafe fn not(a: __mmask8) -> __mmask8 {
        !a
    }
    #[inline(always)]
    unsafe fn bits(m: __mmask8) -> u32 {
        m as u32
    }
}

/// `N` double-doubles: hi parts and lo parts.
#[derive(Clone, Copy)]
pub struct DL<V: Lane> {
    pub hi: V,
    pub lo: V,
}

#[inline(always)]
pub(super) unsafe fn two_sum<V: Lane>(a: V, b: V) -> (V, V) {
    let s = a.add(b);
    let bb = s.sub(a);
    (s, a.sub(s.sub(bb)).add(b.sub(bb)))
}

#[inline(always)]
pub(super) unsafe fn fast_two_sum<V: Lane>(a: V, b: V) -> (V, V) {
    let s = a.add(b);
    (s, b.sub(s.sub(a)))
}

/// TwoProd as one fused step (`fma_path::two_prod_g::<true>`).
#[inline(always)]
unsafe fn two_prod_fma<V: Lane>(a: V, b: V) -> (V, V) {
    let p = a.mul(b);
    (p, V::fmsub(a, b, p))
}

/// Veltkamp's split of `eft.rs` (with its rescaling beyond 2^996).
#[cfg(not(target_feature = "fma"))]
#[inline(always)]
unsafe fn split<V: Lane>(a: V) -> (V, V) {
    let splitter = V::splat(134_217_729.0);
    let big = V::not(a.abs().le(V::splat(6.696928794914171e299)));
    let b = V::select(big, a.mul(V::splat(3.725290298461914e-9)), a);
    let t = splitter.mul(b);
    let hi = t.sub(t.sub(b));
    let lo = b.sub(hi);
    let back = V::splat(268_435_456.0);
    (V::select(big, hi.mul(back), hi), V::select(big, lo.mul(back), lo))
}

/// TwoProd of the operators (`eft::two_prod`): Dekker's splitting where the
/// build does not target FMA, one fused step where it does.
#[inline(always)]
unsafe fn two_prod<V: Lane>(a: V, b: V) -> (V, V) {
    #[cfg(target_feature = "fma")]
    {
        two_prod_fma(a, b)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        let p = a.mul(b);
        let (ah, al) = split(a);
        let (bh, bl) = split(b);
        let e = ah.mul(bh).sub(p).add(ah.mul(bl)).add(al.mul(bh)).add(al.mul(bl));
        (p, e)
    }
}

/// The crate-wide `eft::fma` helper: fused only where the build targets FMA.
#[inline(always)]
unsafe fn fma_helper<V: Lane>(a: V, b: V, c: V) -> V {
    #[cfg(target_feature = "fma")]
    {
        V::fmadd(a, b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a.mul(b).add(c)
    }
}

/// `ops::finish`: (zh, zl) where zh is finite, else (plain, 0).
#[inline(always)]
unsafe fn finish<V: Lane>(zh: V, zl: V, plain: V) -> DL<V> {
    let ok = zh.abs().lt(V::splat(f64::INFINITY));
    DL { hi: V::select(ok, zh, plain), lo: V::select(ok, zl, V::splat(0.0)) }
}

impl<V: Lane> DL<V> {
    #[inline(always)]
    pub unsafe fn splat(x: DD) -> Self {
        DL { hi: V::splat(x.hi), lo: V::splat(x.lo) }
    }

    #[inline(always)]
    pub unsafe fn from_f64(x: V) -> Self {
        DL { hi: x, lo: V::splat(0.0) }
    }

    /// Lanes from `N` DDs.
    #[inline(always)]
    pub unsafe fn load(x: &[DD]) -> Self {
        let mut h = [0.0; 8];
        let mut l = [0.0; 8];
        for i in 0..V::N {
            h[i] = x[i].hi;
            l[i] = x[i].lo;
        }
        DL { hi: V::load(&h), lo: V::load(&l) }
    }

    /// Lanes into `N` DDs.
    #[inline(always)]
    pub unsafe fn store(self, out: &mut [DD]) {
        let mut h = [0.0; 8];
        let mut l = [0.0; 8];
        self.hi.store(&mut h);
        self.lo.store(&mut l);
        for i in 0..V::N {
            out[i] = DD { hi: h[i], lo: l[i] };
        }
    }

    /// `m ? a : b` lane by lane.
    #[inline(always)]
    pub unsafe fn select(m: V::Mask, a: Self, b: Self) -> Self {
        DL { hi: V::select(m, a.hi, b.hi), lo: V::select(m, a.lo, b.lo) }
    }

    /// `DD::abs`.
    #[inline(always)]
    pub unsafe fn abs(self) -> Self {
        let zero = V::splat(0.0);
        let neg = V::or(self.hi.lt(zero), V::and(self.hi.eq(zero), self.lo.lt(zero)));
        Self::select(neg, self.neg(), self)
    }

    /// `self <= y` as `DD`'s PartialOrd (hi first, then lo; false with NaN).
    #[inline(always)]
    pub unsafe fn le(self, y: Self) -> V::Mask {
        V::or(self.hi.lt(y.hi), V::and(self.hi.eq(y.hi), self.lo.le(y.lo)))
    }

    /// `self < y` as `DD`'s PartialOrd.
    #[inline(always)]
    pub unsafe fn lt(self, y: Self) -> V::Mask {
        V::or(self.hi.lt(y.hi), V::and(self.hi.eq(y.hi), self.lo.lt(y.lo)))
    }

    #[inline(always)]
    pub unsafe fn neg(self) -> Self {
        DL { hi: self.hi.neg(), lo: self.lo.neg() }
    }

    /// `ops::add_dd` (Alg. 6).
    #[inline(always)]
    pub unsafe fn add(self, y: Self) -> Self {
        let (sh, sl) = two_sum(self.hi, y.hi);
        let (th, tl) = two_sum(self.lo, y.lo);
        let c = sl.add(th);
        let (vh, vl) = fast_two_sum(sh, c);
        let w = tl.add(vl);
        let (zh, zl) = fast_two_sum(vh, w);
        finish(zh, zl, self.hi.add(y.hi))
    }

    /// `x - y` as the operator: `add_dd(x, -y)`.
    #[inline(always)]
    pub unsafe fn sub(self, y: Self) -> Self {
        self.add(y.neg())
    }

    /// `ops::add_f64` (Alg. 4): DD + f64 (also `f64 + DD`).
    #[inline(always)]
    pub unsafe fn add_f64(self, y: V) -> Self {
        let (sh, sl) = two_sum(self.hi, y);
        let v = self.lo.add(sl);
        let (zh, zl) = fast_two_sum(sh, v);
        finish(zh, zl, self.hi.add(y))
    }

    /// `fma_path::mul_dd_g::<true>`.
    #[inline(always)]
    pub unsafe fn mul_fma(self, y: Self) -> Self {
        let (ch, cl1) = two_prod_fma(self.hi, y.hi);
        self.mul_tail(y, ch, cl1)
    }

    /// The operator `*` (`ops::mul_dd`, TwoProd as `eft::two_prod`).
    #[inline(always)]
    pub unsafe fn mul(self, y: Self) -> Self {
        let (ch, cl1) = two_prod(self.hi, y.hi);
        self.mul_tail(y, ch, cl1)
    }

    #[inline(always)]
    unsafe fn mul_tail(self, y: Self, ch: V, cl1: V) -> Self {
        let tl0 = self.lo.mul(y.lo);
        let tl1 = fma_helper(self.hi, y.lo, tl0);
        let cl2 = fma_helper(self.lo, y.hi, tl1);
        let cl3 = cl1.add(cl2);
        let (zh, zl) = fast_two_sum(ch, cl3);
        finish(zh, zl, self.hi.mul(y.hi))
    }

    /// `fma_path::mul_f64_g::<true>`.
    #[inline(always)]
    pub unsafe fn mul_f64_fma(self, y: V) -> Self {
        let (ch, cl1) = two_prod_fma(self.hi, y);
        self.mul_f64_tail(y, ch, cl1)
    }

    /// The operator `DD * f64` (`ops::mul_f64`).
    #[inline(always)]
    pub unsafe fn mul_f64(self, y: V) -> Self {
        let (ch, cl1) = two_prod(self.hi, y);
        self.mul_f64_tail(y, ch, cl1)
    }

    #[inline(always)]
    unsafe fn mul_f64_tail(self, y: V, ch: V, cl1: V) -> Self {
        #[cfg(target_feature = "fma")]
        let (zh, zl) = fast_two_sum(ch, fma_helper(self.lo, y, cl1));
        #[cfg(not(target_feature = "fma"))]
        let (zh, zl) = {
            let cl2 = self.lo.mul(y);
            let (th, tl1) = fast_two_sum(ch, cl2);
            let tl2 = tl1.add(cl1);
            fast_two_sum(th, tl2)
        };
        finish(zh, zl, self.hi.mul(y))
    }

    /// `DD::mul_pow2`.
    #[inline(always)]
    pub unsafe fn mul_pow2(self, p: f64) -> Self {
        DL { hi: self.hi.mul(V::splat(p)), lo: self.lo.mul(V::splat(p)) }
    }

    /// The operator `DD / f64` (`div::div_f64`, Alg. 15).
    #[inline(always)]
    pub unsafe fn div_f64(self, y: V) -> Self {
        let th = self.hi.div(y);
        let (ph, pl) = two_prod(th, y);
        let dh = self.hi.sub(ph);
        let dt = dh.sub(pl);
        let d = dt.add(self.lo);
        let tl = d.div(y);
        let (zh, zl) = fast_two_sum(th, tl);
        finish(zh, zl, self.hi.div(y))
    }

    /// The operator `DD / DD` (`div::div_dd`).
    #[inline(always)]
    pub unsafe fn div(self, y: Self) -> Self {
        let q1 = self.hi.div(y.hi);
        let r = self.add(y.mul_f64(q1).neg());
        let q2 = r.hi.div(y.hi);
        let (p, e) = two_prod(q2, y.hi);
        let r2 = r.hi.sub(p).sub(e).add(r.lo).sub(q2.mul(y.lo));
        let q3 = r2.div(y.hi);
        let (h, l) = fast_two_sum(q1, q2);
        let z = DL { hi: h, lo: l }.add_f64(q3);
        finish(z.hi, z.lo, self.hi.div(y.hi))
    }

    /// `DD::sqrt` for lanes with hi >= 1e-270 (finite or inf), and its
    /// exact results for 0, negative and NaN lanes; the mask marks the lanes
    /// in (0, 1e-270), whose scalar path rescales first: the caller
    /// recomputes those with the scalar code.
    #[inline(always)]
    pub unsafe fn sqrt(self) -> (Self, V::Mask) {
        let zero = V::splat(0.0);
        let q = self.hi.sqrt();
        let (p, e) = two_prod(q, q);
        let r = self.hi.sub(p).sub(e).add(self.lo);
        let c = r.div(V::splat(2.0).mul(q));
        let (hi, lo) = fast_two_sum(q, c);
        let pos = zero.lt(self.hi);
        let inf = self.hi.eq(V::splat(f64::INFINITY));
        let both_zero = V::and(self.hi.eq(zero), self.lo.eq(zero));
        let nan = V::splat(f64::NAN);
        // not positive (or NaN): +0 for (0, 0), else NaN
        let bad_hi = V::select(both_zero, zero, nan);
        let out_hi = V::select(pos, V::select(inf, self.hi, hi), bad_hi);
        let out_lo = V::select(pos, V::select(inf, zero, lo), bad_hi);
        let tiny = V::and(pos, self.hi.lt(V::splat(1e-270)));
        (DL { hi: out_hi, lo: out_lo }, tiny)
    }
}
