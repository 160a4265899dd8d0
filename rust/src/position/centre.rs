//! The least squares' linearisation centre (`least_squares`): the
//! light-cone equations of N emission events E_A around an event c, one
//! double-double pass per centre, float64 work at every offset c + y.
//!
//! The double-double pass (`Centre::move_to`: per satellite the four
//! differences c - E_A, the spatial norm and r_A(c)) is the least squares'
//! only double-double work per solve; with N ~ 15 satellites in view it
//! runs the satellites 4 at a time in AVX2 lanes (with FMA; wherever
//! `dd::cpu::width` allows lanes at all), each lane the scalar operations
//! in the scalar order (`dd/lanes.rs`), so the bits are the scalar pass's
//! on every CPU (a NaN's sign aside, which Rust leaves unspecified). A lane whose squared norm is in (0, 1e-270) (where the
//! scalar square root rescales) is recomputed by the scalar code. Measured
//! on the receivers benchmark (BENCHMARKS.md), 4 lanes take ~3% off the
//! all-in-view cost against the scalar pass, 8 AVX-512 lanes nothing: the
//! pass is a short dependent chain per group, and four narrower groups
//! overlap better than two wide ones. The float64 work at an offset
//! (`Centre::at`, run at every Gauss–Newton step) takes the satellites 4 at
//! a time in AVX2 lanes too, with the scalar operations in the scalar order.

use super::bancroft::Rows;
use crate::dd::cpu::{width, Width};
use crate::dd::DD;
use crate::spacetime::{norm3, sub, Vec4};

/// The light-cone equations around a centre c: per satellite d_A = c_vec -
/// x_A_vec and rho_A = |d_A| rounded to float64, and r_A(c) = (c - E_A)^0 -
/// |d_A| (double-double at an exact centre). The residuals and unit
/// vectors at c + y for a float64 offset y are then float64 work (`at`).
pub(super) struct Centre {
    pub(super) c: Vec4,
    pub(super) d: Vec<[f64; 3]>,
    pub(super) rho: Vec<f64>,
    pub(super) r: Vec<DD>,
    /// r_A(c) in double-double (else float64, `coarse`).
    pub(super) exact: bool,
}

impl Centre {
    pub(super) fn new(c: Vec4, g: &[Vec4]) -> Centre {
        let k = g.len();
        let mut cen =
            Centre { c, d: Vec::with_capacity(k), rho: Vec::with_capacity(k), r: Vec::with_capacity(k), exact: true };
        cen.move_to(c, g);
        cen
    }

    /// A float64 centre at c = o + y from the rows h_A = E_A - o, no
    /// double-double pass: d_A = y_vec - h_A_vec, rho_A = |d_A| and r_A(c) =
    /// (y - h_A)^0 - rho_A in float64 (error a few eps |h_A|, ~1e-8 m for
    /// GNSS). It steers the first steps from Bancroft's start; the least
    /// squares replace it by a double-double centre once a step is short.
    pub(super) fn coarse(rows: &Rows, y: &[f64; 4]) -> Centre {
        let k = rows.h.len();
        let mut cen = Centre {
            c: rows.event(y),
            d: Vec::with_capacity(k),
            rho: Vec::with_capacity(k),
            r: Vec::with_capacity(k),
            exact: false,
        };
        for h in &rows.h {
            let v: [f64; 4] = std::array::from_fn(|k| y[k] - h[k]);
            let rho = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
            cen.d.push([v[1], v[2], v[3]]);
            cen.rho.push(rho);
            cen.r.push(DD::from_f64(v[0] - rho));
        }
        cen
    }

    /// The same centre at c (its storage kept): the double-double pass, in
    /// lanes where the CPU has them (see the module docs).
    pub(super) fn move_to(&mut self, c: Vec4, g: &[Vec4]) {
        self.c = c;
        self.exact = true;
        let k = g.len();
        self.d.resize(k, [0.0; 3]);
        self.rho.resize(k, 0.0);
        self.r.resize(k, DD::ZERO);
        pass_with(width(), &c, g, (&mut self.d, &mut self.rho, &mut self.r));
    }

    /// r_A(c + y) = r_A(c) + y^0 - (|d_A + y_vec| - rho_A), the difference of
    /// norms as (2 d_A . y + |y|^2) / (|d_A + y| + rho_A), so that its error
    /// is a few eps |y| (plus r_A(c)'s double-double error), and the unit
    /// vectors n_A = (d_A + y_vec) / |d_A + y_vec| of the Jacobian rows.
    /// Four satellites at a time in AVX2 lanes where `width` allows lanes
    /// (each lane the scalar operations in the scalar order: the same bits).
    pub(super) fn at(&self, y: &[f64; 4], r: &mut [f64], n: &mut [[f64; 3]]) {
        #[cfg(target_arch = "x86_64")]
        if width() != Width::Scalar {
            // SAFETY: width() reports AVX2 + FMA on this CPU
            return unsafe { x86::at_avx2(self, y, r, n) };
        }
        self.at_from(0, y, r, n);
    }

    /// `at` by the scalar code for the satellites from `first` on.
    fn at_from(&self, first: usize, y: &[f64; 4], r: &mut [f64], n: &mut [[f64; 3]]) {
        let yy = y[1] * y[1] + y[2] * y[2] + y[3] * y[3];
        for (a, (d, &rho)) in self.d.iter().zip(&self.rho).enumerate().skip(first) {
            let w = [d[0] + y[1], d[1] + y[2], d[2] + y[3]];
            let rw = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
            let dy = 2.0 * (d[0] * y[1] + d[1] * y[2] + d[2] * y[3]) + yy;
            r[a] = (self.r[a] + (y[0] - dy / (rw + rho))).hi;
            n[a] = [w[0] / rw, w[1] / rw, w[2] / rw];
        }
    }
}

/// The pass's outputs per satellite: d_A, rho_A, r_A(c).
type PassOut<'a> = (&'a mut [[f64; 3]], &'a mut [f64], &'a mut [DD]);

/// One satellite's term of the pass: d_A, rho_A and r_A(c) (the scalar code).
#[inline]
fn term(c: &Vec4, ga: &Vec4) -> ([f64; 3], f64, DD) {
    let v = sub(c, ga);
    let n = norm3(&v);
    ([v[1].hi, v[2].hi, v[3].hi], n.hi, v[0] - n)
}

/// The double-double pass at a given width (at most the CPU's): AVX2
/// lanes at either SIMD width (see the module docs).
fn pass_with(width: Width, c: &Vec4, g: &[Vec4], out: PassOut<'_>) {
    #[cfg(not(target_arch = "x86_64"))]
    let _ = width;
    #[cfg(target_arch = "x86_64")]
    if width != Width::Scalar {
        // SAFETY: width() reports AVX2 + FMA (with or without AVX-512F) on this CPU
        return unsafe { x86::pass_avx2(c, g, out) };
    }
    let (d, rho, r) = out;
    for (a, ga) in g.iter().enumerate() {
        (d[a], rho[a], r[a]) = term(c, ga);
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::*;
    use crate::dd::lanes::{Lane, DL, F4};

    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn pass_avx2(c: &Vec4, g: &[Vec4], out: PassOut<'_>) {
        pass::<F4>(c, g, out)
    }

    /// `Centre::at_from(0, ..)` four satellites at a time, the rest by it.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn at_avx2(cen: &Centre, y: &[f64; 4], r: &mut [f64], n: &mut [[f64; 3]]) {
        use std::arch::x86_64::*;
        let (add, sub, mul, div) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_div_pd);
        let k = cen.d.len().min(cen.rho.len()).min(cen.r.len()).min(r.len()).min(n.len());
        let yy = y[1] * y[1] + y[2] * y[2] + y[3] * y[3];
        let [y0, y1, y2, y3] = y.map(|v| _mm256_set1_pd(v));
        let (yyv, two) = (_mm256_set1_pd(yy), _mm256_set1_pd(2.0));
        let mut a = 0;
        while a + 4 <= k {
            let (d, rc) = (&cen.d[a..a + 4], &cen.r[a..a + 4]);
            let col = |j: usize| _mm256_setr_pd(d[0][j], d[1][j], d[2][j], d[3][j]);
            let (d0, d1, d2) = (col(0), col(1), col(2));
            let rho = _mm256_loadu_pd(cen.rho.as_ptr().add(a));
            let (w0, w1, w2) = (add(d0, y1), add(d1, y2), add(d2, y3));
            let rw = _mm256_sqrt_pd(add(add(mul(w0, w0), mul(w1, w1)), mul(w2, w2)));
            let dy = add(mul(two, add(add(mul(d0, y1), mul(d1, y2)), mul(d2, y3))), yyv);
            let q = sub(y0, div(dy, add(rw, rho)));
            // (r_A(c) + q).hi by the lanes' `ops::add_f64`, its `finish` included
            let rh = F4(_mm256_setr_pd(rc[0].hi, rc[1].hi, rc[2].hi, rc[3].hi));
            let rl = F4(_mm256_setr_pd(rc[0].lo, rc[1].lo, rc[2].lo, rc[3].lo));
            _mm256_storeu_pd(r.as_mut_ptr().add(a), DL { hi: rh, lo: rl }.add_f64(F4(q)).hi.0);
            let (mut u0, mut u1, mut u2) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            _mm256_storeu_pd(u0.as_mut_ptr(), div(w0, rw));
            _mm256_storeu_pd(u1.as_mut_ptr(), div(w1, rw));
            _mm256_storeu_pd(u2.as_mut_ptr(), div(w2, rw));
            for i in 0..4 {
                n[a + i] = [u0[i], u1[i], u2[i]];
            }
            a += 4;
        }
        cen.at_from(a, y, r, n);
    }

    /// Component k of up to 8 events, padded with the last one.
    #[inline(always)]
    fn column(e: &[Vec4], k: usize) -> [DD; 8] {
        let mut col = [e[e.len() - 1][k]; 8];
        for (x, ea) in col.iter_mut().zip(e) {
            *x = ea[k];
        }
        col
    }

    /// `term` for `V::N` satellites at a time, a partial last group padded
    /// with its last satellite; the lanes the square root marks are the
    /// scalar code's.
    #[inline(always)]
    unsafe fn pass<V: Lane>(c: &Vec4, g: &[Vec4], (d, rho, r): PassOut<'_>) {
        let n = V::N;
        for s in (0..g.len()).step_by(n) {
            let len = n.min(g.len() - s);
            // v = c - E_A per component; |v_vec|^2 as dot3's FMA copy (mul_dd_g::<true>, add_dd)
            let v: [DL<V>; 4] = std::array::from_fn(|k| DL::<V>::splat(c[k]).sub(DL::load(&column(&g[s..s + len], k))));
            let sq = v[1].mul_fma(v[1]).add(v[2].mul_fma(v[2])).add(v[3].mul_fma(v[3]));
            let (nrm, tiny) = sq.sqrt();
            let res = v[0].sub(nrm);
            let (mut vh, mut nh, mut rs) = ([[0.0; 8]; 3], [0.0; 8], [DD::ZERO; 8]);
            for k in 0..3 {
                v[k + 1].hi.store(&mut vh[k]);
            }
            nrm.hi.store(&mut nh);
            res.store(&mut rs);
            let redo = V::bits(tiny);
            for i in 0..len {
                let a = s + i;
                (d[a], rho[a], r[a]) =
                    if redo & (1 << i) != 0 { term(c, &g[a]) } else { ([vh[0][i], vh[1][i], vh[2][i]], nh[i], rs[i]) };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dd::cpu::{has_avx2_fma, has_avx512f};

    /// The pass at centre `c` at every width the CPU has against the
    /// scalar `term` of each satellite: the bits, a NaN as any NaN (Rust
    /// leaves a NaN's sign and payload unspecified).
    fn check(c: &Vec4, g: &[Vec4]) {
        let mut widths = vec![Width::Scalar];
        if has_avx2_fma() {
            widths.push(Width::Avx2);
        }
        if has_avx512f() && has_avx2_fma() {
            widths.push(Width::Avx512);
        }
        let b = |v: f64| if v.is_nan() { f64::NAN.to_bits() } else { v.to_bits() };
        let key = |(d, rho, r): &([f64; 3], f64, DD)| (d.map(b), b(*rho), b(r.hi), b(r.lo));
        let n = g.len();
        let want: Vec<_> = g.iter().map(|ga| term(c, ga)).collect();
        for &w in &widths {
            let (mut d, mut rho, mut r) = (vec![[0.0; 3]; n], vec![0.0; n], vec![DD::ZERO; n]);
            pass_with(w, c, g, (&mut d, &mut rho, &mut r));
            for a in 0..n {
                assert_eq!(key(&(d[a], rho[a], r[a])), key(&want[a]), "{w:?} n {n} satellite {a}");
            }
        }
    }

    /// A centre at GNSS scales, some components with low parts of full width.
    fn centre() -> Vec4 {
        [DD::from_f64(6.8e13) + 1e-4 / 3.0, DD::from_f64(6.4e6) / 3.0, DD::from_f64(-1.1e6), DD::ONE / 7.0]
    }

    /// A reproducible sequence in [0, 1) from `seed`.
    fn uniform(mut s: f64) -> impl FnMut() -> f64 {
        move || {
            s = (s * 3.7 + 0.123).fract();
            s
        }
    }

    /// `n` emission events within ~3e7 m and 8e7 m of light time of
    /// `centre()`; from 9 on, one at the centre itself (norm 0), one with a
    /// NaN and one with an infinite component.
    fn satellites(n: usize, next: &mut impl FnMut() -> f64) -> Vec<Vec4> {
        let c = centre();
        let mut g: Vec<Vec4> = (0..n)
            .map(|_| {
                let p = [3e7 * (2.0 * next() - 1.0), 3e7 * (2.0 * next() - 1.0), 3e7 * (2.0 * next() - 1.0)];
                [c[0] - 8e7 * next(), c[1] + p[0] / 3.0, c[2] + p[1] / 7.0, c[3] + p[2] / 11.0]
            })
            .collect();
        if n >= 9 {
            g[2] = c;
            g[7][3] = DD::NAN;
            g[8][0] = DD::from_f64(f64::INFINITY);
        }
        g
    }

    /// Oracle: the scalar `term` per satellite (`check`), for any number of
    /// satellites (partial groups), GNSS distances, a satellite at the
    /// centre itself (norm 0) and non-finite events.
    #[test]
    fn lanes_have_the_scalar_terms_bits() {
        let mut next = uniform(0.427);
        for n in [1, 4, 7, 8, 9, 15, 17, 48] {
            check(&centre(), &satellites(n, &mut next));
        }
    }

    /// Oracle: the scalar `at_from(0, ..)`; `at` (four satellites at a time
    /// in lanes where the CPU has them) must give its bits, NaN as any NaN,
    /// for every count (partial groups), offsets from zero to 1e7 m and
    /// non-finite terms (a satellite at the centre, NaN and infinite events).
    #[test]
    fn at_has_the_scalar_codes_bits() {
        let mut next = uniform(0.613);
        let b = |v: f64| if v.is_nan() { f64::NAN.to_bits() } else { v.to_bits() };
        for k in [1, 3, 4, 5, 8, 9, 15, 17, 48] {
            let cen = Centre::new(centre(), &satellites(k, &mut next));
            for scale in [0.0, 1e-9, 1e-3, 1.0, 1e3, 1e7] {
                let y: [f64; 4] = std::array::from_fn(|_| scale * (2.0 * next() - 1.0));
                let (mut r, mut n) = (vec![0.0; k], vec![[0.0; 3]; k]);
                let (mut r0, mut n0) = (vec![0.0; k], vec![[0.0; 3]; k]);
                cen.at(&y, &mut r, &mut n);
                cen.at_from(0, &y, &mut r0, &mut n0);
                for a in 0..k {
                    assert_eq!(b(r[a]), b(r0[a]), "k {k} y {y:?} satellite {a}: r");
                    assert_eq!(n[a].map(b), n0[a].map(b), "k {k} y {y:?} satellite {a}: n");
                }
            }
        }
    }

    /// Oracle: as above (`check`), for satellites whose squared distance
    /// from the centre is in (0, 1e-270), which the lanes' square root marks
    /// for the scalar code (its rescaled range), beside ordinary ones in
    /// the same groups. The centre has zero low parts, so the offsets are exact.
    #[test]
    fn lanes_leave_the_tiny_norms_to_the_scalar_code() {
        let c: Vec4 = [DD::from_f64(6.8e13), DD::from_f64(2e6), DD::from_f64(-4e6), DD::from_f64(1e6)];
        let far = |k: f64| [c[0] - 7e7, c[1] + 2e7 * k, c[2] - 1e7, c[3] + 1.5e7 / k];
        let tiny = [
            [c[0] - 1.0, c[1] + 1e-140, c[2], c[3]],
            [c[0] - 1.0, c[1], c[2] + 3e-150, c[3] - 2e-150],
            [c[0] - 1.0, c[1], c[2], c[3] + 1e-151],
            // found by search: here the unscaled square root's last bit differs from the scalar code's
            [c[0] - 1.0, c[1], c[2] + 3.425075333549742e-154, c[3] + 3.425075333549742e-154 / 3.0],
        ];
        for ga in &tiny {
            let v = sub(&c, ga);
            let sq = crate::spacetime::dot3(&v, &v);
            assert!(sq.hi > 0.0 && sq.hi < 1e-270, "{sq:?} is not in the rescaled range");
        }
        let g = vec![far(1.0), tiny[0], far(2.0), tiny[1], far(3.0), tiny[2], far(0.5), tiny[3], far(4.0)];
        check(&c, &g);
        check(&c, &tiny);
    }
}
