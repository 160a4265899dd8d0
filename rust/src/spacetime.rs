//! Space-time: the four-vector type `Vec4` shared by the world lines and
//! the positioning solvers, and the Minkowski-space algebra on it
//! (t, x, y, z), c = 1, eta = diag(-1, 1, 1, 1), Levi-Civita
//! eps_{0123} = +1.

use crate::dd::fma_path::{fma_dispatch, mul_dd_g};
use crate::dd::DD;
use std::ops::{Add, Mul, Sub};

/// An event or a four-vector (t, x, y, z) in metres, double-double.
pub type Vec4 = [DD; 4];

/// eta(a, b) = -a^0 b^0 + a.b (spatial dot).
#[inline]
pub fn eta(a: &Vec4, b: &Vec4) -> DD {
    dot3(a, b) - a[0] * b[0]
}

/// `eta` with TwoProd by FMA when `FMA` (the same bits).
#[inline(always)]
pub fn eta_g<const FMA: bool>(a: &Vec4, b: &Vec4) -> DD {
    dot3_g::<FMA>(a, b) - mul_dd_g::<FMA>(a[0], b[0])
}

/// Spatial dot product of the (x, y, z) parts.
#[inline]
pub fn dot3(a: &Vec4, b: &Vec4) -> DD {
    fma_dispatch!(dot3_g(a: &Vec4 = a, b: &Vec4 = b) -> DD)
}

#[inline(always)]
pub fn dot3_g<const FMA: bool>(a: &Vec4, b: &Vec4) -> DD {
    let m = mul_dd_g::<FMA>;
    m(a[1], b[1]) + m(a[2], b[2]) + m(a[3], b[3])
}

/// Euclidean length of the spatial part.
#[inline]
pub fn norm3(a: &Vec4) -> DD {
    dot3(a, a).sqrt()
}

#[inline]
pub fn sub(a: &Vec4, b: &Vec4) -> Vec4 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

/// `sub(e, origin)` rounded to float64 (each component's hi) for every e
/// of `events`, into `out` (as long as `events`): the four components of a difference in AVX2
/// lanes where the CPU has AVX2 and FMA, each lane `sub`'s operations
/// (`dd::simd4::add` of the negated origin, a non-finite lane then as
/// `sub`'s fallback), so the same bits as the scalar loop.
pub fn differences_hi(events: &[Vec4], origin: &Vec4, out: &mut [[f64; 4]]) {
    debug_assert_eq!(events.len(), out.len(), "one output row per event");
    #[cfg(target_arch = "x86_64")]
    if crate::dd::cpu::avx2_lanes() {
        // SAFETY: the CPU has AVX2 and FMA (`avx2_lanes` checked it just above).
        return unsafe { differences_hi_avx2(events, origin, out) };
    }
    for (o, e) in out.iter_mut().zip(events) {
        *o = sub(e, origin).map(|c| c.hi);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn differences_hi_avx2(events: &[Vec4], origin: &Vec4, out: &mut [[f64; 4]]) {
    use crate::dd::simd4::{add, load, store};
    let minus = origin.map(|c| -c);
    let o = load(minus.as_ptr() as *const f64);
    for (row, e) in out.iter_mut().zip(events) {
        let mut d = [DD::ZERO; 4];
        store(add(load(e.as_ptr() as *const f64), o), d.as_mut_ptr() as *mut f64);
        // `add_dd`'s `finish`: a non-finite sum is the float64 sum of the hi parts
        *row = std::array::from_fn(|k| if d[k].hi.is_finite() { d[k].hi } else { e[k].hi + minus[k].hi });
    }
}

#[inline]
pub fn add(a: &Vec4, b: &Vec4) -> Vec4 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

#[inline(always)]
pub fn scale_g<const FMA: bool>(a: &Vec4, s: DD) -> Vec4 {
    a.map(|c| mul_dd_g::<FMA>(c, s))
}

/// Index lowering (and raising: eta is its own inverse): flips the time sign.
#[inline]
pub fn flip_time(a: &Vec4) -> Vec4 {
    [-a[0], a[1], a[2], a[3]]
}

/// Sum of squares of all four components in float64 (a Euclidean size for
/// tolerances).
#[inline]
pub fn euclid2(a: &Vec4) -> f64 {
    a.iter().map(|c| c.hi * c.hi).sum()
}

pub fn is_finite(a: &Vec4) -> bool {
    a.iter().all(|c| c.is_finite())
}

/// The six 2x2 minors m[(i, j)] = u^i v^j - u^j v^i for i < j, in the order
/// (01, 02, 03, 12, 13, 23).
#[inline]
pub fn minors2<T: Copy + Mul<Output = T> + Sub<Output = T>>(u: &[T; 4], v: &[T; 4]) -> [T; 6] {
    let m = |i: usize, j: usize| u[i] * v[j] - u[j] * v[i];
    [m(0, 1), m(0, 2), m(0, 3), m(1, 2), m(1, 3), m(2, 3)]
}

/// `minors2` of double-double vectors, TwoProd by FMA when `FMA` (the same bits).
#[inline(always)]
pub fn minors2_g<const FMA: bool>(u: &Vec4, v: &Vec4) -> [DD; 6] {
    let m = |i: usize, j: usize| mul_dd_g::<FMA>(u[i], v[j]) - mul_dd_g::<FMA>(u[j], v[i]);
    [m(0, 1), m(0, 2), m(0, 3), m(1, 2), m(1, 3), m(2, 3)]
}

/// w_mu = eps_{mu a b c} u^a v^b w^c (a covector, lower index), by expansion
/// of det[delta_mu; u; v; w] along its first row.
pub fn eps3(u: &Vec4, v: &Vec4, w: &Vec4) -> Vec4 {
    eps3_minors_g::<false>(u, &minors2(v, w))
}

/// `eps3(u, v, w)` from the minors m = minors2(v, w); TwoProd by FMA when
/// `FMA` (the same bits).
#[inline(always)]
pub fn eps3_minors_g<const FMA: bool>(u: &Vec4, m: &[DD; 6]) -> Vec4 {
    // 3x3 determinant of rows (u, v, w) restricted to columns (p, q, r), p<q<r
    let x = mul_dd_g::<FMA>;
    let d = |p: usize, q: usize, r: usize, mqr: DD, mpr: DD, mpq: DD| x(u[p], mqr) - x(u[q], mpr) + x(u[r], mpq);
    let (m01, m02, m03, m12, m13, m23) = (m[0], m[1], m[2], m[3], m[4], m[5]);
    [d(1, 2, 3, m23, m13, m12), -d(0, 2, 3, m23, m03, m02), d(0, 1, 3, m13, m03, m01), -d(0, 1, 2, m12, m02, m01)]
}

/// Position of the pair (i, j), i < j, in the `minors2` order.
const PAIR: [[usize; 4]; 4] = [[9, 0, 1, 2], [0, 9, 3, 4], [1, 3, 9, 5], [2, 4, 5, 9]];

/// w_nu = eps_{nu k r s} B^{r s} (sum over r < s) for the antisymmetric B
/// given by its minors-ordered components `b` (w_k = 0): the contraction of
/// eps with the basis vector e_k in its second slot and a bivector.
pub fn eps_basis_bivector(k: usize, b: &[DD; 6]) -> Vec4 {
    let mut w = [DD::ZERO; 4];
    for (nu, slot) in w.iter_mut().enumerate() {
        let (sign, pair) = DUAL[nu][k];
        if sign != 0 {
            *slot = if sign > 0 { b[pair] } else { -b[pair] };
        }
    }
    w
}

/// DUAL[nu][k] = (parity of the permutation (nu, k, r, s), index of the
/// pair (r, s) = the two remaining indices in increasing order); (0, 0) for
/// nu = k. Computed at compile time.
const DUAL: [[(i8, usize); 4]; 4] = dual_table();

const fn dual_table() -> [[(i8, usize); 4]; 4] {
    let mut t = [[(0i8, 0usize); 4]; 4];
    let mut nu = 0;
    while nu < 4 {
        let mut k = 0;
        while k < 4 {
            if nu != k {
                let (mut r, mut s) = (9, 9);
                let mut i = 0;
                while i < 4 {
                    if i != nu && i != k {
                        if r == 9 {
                            r = i
                        } else {
                            s = i
                        }
                    }
                    i += 1;
                }
                let p = [nu, k, r, s];
                let mut inv = 0;
                let mut a = 0;
                while a < 4 {
                    let mut b = a + 1;
                    while b < 4 {
                        if p[a] > p[b] {
                            inv += 1;
                        }
                        b += 1;
                    }
                    a += 1;
                }
                t[nu][k] = (if inv % 2 == 0 { 1 } else { -1 }, PAIR[r][s]);
            }
            k += 1;
        }
        nu += 1;
    }
    t
}

/// det of the 4x4 matrix whose rows are r[0..4] (Laplace expansion in
/// complementary 2x2 minors of rows (0,1) and (2,3)).
/// Generic over the scalar (DD or f64).
pub fn det4<T: Copy + Mul<Output = T> + Sub<Output = T> + Add<Output = T>>(r: &[[T; 4]; 4]) -> T {
    let a = minors2(&r[0], &r[1]);
    let b = minors2(&r[2], &r[3]);
    // pairs (01|23) (02|13) (03|12) (12|03) (13|02) (23|01) with signs + - + + - +
    a[0] * b[5] - a[1] * b[4] + a[2] * b[3] + a[3] * b[2] - a[4] * b[1] + a[5] * b[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(a: [f64; 4]) -> Vec4 {
        a.map(DD::from_f64)
    }

    /// Oracle: `sub` one event at a time. `differences_hi` (AVX2 lanes here)
    /// must give its bits: random double-doubles at GNSS scales (t ~ 1e13 m,
    /// x ~ 3e7 m, lo parts of full width), cancelling pairs, and non-finite
    /// components (an infinite sum, NaN, overflow to infinity), where the
    /// scalar `finish` falls back to the sum of the hi parts.
    #[test]
    fn differences_hi_has_the_bits_of_sub() {
        let mut st = 11u64;
        let mut u = || (crate::tests::splitmix64(&mut st) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        let mut dd = |scale: f64| {
            let hi = u() * scale;
            DD { hi, lo: u() * hi.abs() * f64::EPSILON * 0.5 }
        };
        let o: Vec4 = [dd(1.3e13), dd(3e7), dd(3e7), dd(3e7)];
        let mut events: Vec<Vec4> = (0..200).map(|_| [dd(1.3e13), dd(3e7), dd(3e7), dd(3e7)]).collect();
        events.push(o); // exact cancellation
        events.push([o[0] + DD::from_f64(1e-3), o[1], -o[2], o[3] * 1e-20]);
        events.push([DD::from_f64(f64::INFINITY), DD::from_f64(f64::NAN), DD::from_f64(f64::MAX), dd(1.0)]);
        let big: Vec4 = [DD::from_f64(-f64::MAX), DD::from_f64(f64::NEG_INFINITY), DD::ZERO, DD::from_f64(f64::NAN)];
        let bits = |v: &[[f64; 4]]| -> Vec<u64> { v.iter().flatten().map(|x| x.to_bits()).collect() };
        for origin in [o, big] {
            let mut out = vec![[0.0; 4]; events.len()];
            differences_hi(&events, &origin, &mut out);
            let want: Vec<[f64; 4]> = events.iter().map(|e| sub(e, &origin).map(|c| c.hi)).collect();
            // NaN payloads and signs aside (unspecified in Rust), the bits agree
            let norm = |v: &[[f64; 4]]| -> Vec<u64> {
                bits(v).into_iter().map(|b| if f64::from_bits(b).is_nan() { u64::MAX } else { b }).collect()
            };
            assert_eq!(norm(&out), norm(&want));
        }
    }

    /// Oracle: the plain (no FMA) copy; the dispatched dot3 must give its bits.
    #[test]
    fn dot3_fma_copy_has_the_plain_bits() {
        for i in 0..500 {
            let f = i as f64;
            let a =
                [DD::ZERO, DD::from_f64(3e7 * (0.7 * f).sin()) / 3.0, DD::from_f64(1e-3 * f), DD::from_f64(-2e7) / 7.0];
            let b = [DD::ZERO, DD::from_f64(1.3e-5) / 3.0, DD::from_f64((0.1 * f).cos()), DD::from_f64(5e6 * f) / 11.0];
            assert_eq!(dot3(&a, &b), dot3_g::<false>(&a, &b));
        }
    }

    #[test]
    fn det4_matches_permutation_sum() {
        // oracle: the Leibniz formula over all 24 permutations in f64 on
        // small integers (exact)
        let rows = [v([2., -1., 3., 5.]), v([0., 4., -2., 1.]), v([7., 1., 1., -3.]), v([-1., 2., 6., 2.])];
        let mut leibniz = 0.0;
        let perms = permutations();
        for (p, s) in perms {
            let mut prod = s;
            for (i, &j) in p.iter().enumerate() {
                prod *= rows[i][j].hi;
            }
            leibniz += prod;
        }
        assert_eq!(det4(&rows).hi, leibniz);
    }

    #[test]
    fn eps3_contracted_with_fourth_vector_is_det4() {
        let rows = [v([2., -1., 3., 5.]), v([0., 4., -2., 1.]), v([7., 1., 1., -3.]), v([-1., 2., 6., 2.])];
        let w = eps3(&rows[1], &rows[2], &rows[3]);
        let s = w[0] * rows[0][0] + w[1] * rows[0][1] + w[2] * rows[0][2] + w[3] * rows[0][3];
        assert_eq!(s.hi, det4(&rows).hi);
        // and eps_{0123} = +1
        let e = [v([1., 0., 0., 0.]), v([0., 1., 0., 0.]), v([0., 0., 1., 0.]), v([0., 0., 0., 1.])];
        assert_eq!(det4(&e).hi, 1.0);
        assert_eq!(eps3(&e[1], &e[2], &e[3])[0].hi, 1.0);
    }

    #[test]
    fn eps_basis_bivector_matches_eps3_with_a_basis_vector() {
        // eps_{nu k r s} u^r v^s = eps3(xi_k, u, v)_nu with xi_k the basis vector
        let u = v([2., -1., 3., 5.]);
        let w = v([0.5, 4., -2., 1.]);
        for k in 0..4 {
            let mut xi = [DD::ZERO; 4];
            xi[k] = DD::ONE;
            let a = eps3(&xi, &u, &w);
            let b = eps_basis_bivector(k, &minors2(&u, &w));
            for nu in 0..4 {
                assert_eq!(a[nu].hi, b[nu].hi, "k {k} nu {nu}");
            }
        }
    }

    fn permutations() -> Vec<([usize; 4], f64)> {
        let mut out = Vec::new();
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    for d in 0..4 {
                        let p = [a, b, c, d];
                        let mut seen = [false; 4];
                        if p.iter().any(|&i| std::mem::replace(&mut seen[i], true)) {
                            continue;
                        }
                        let mut inv = 0;
                        for i in 0..4 {
                            for j in i + 1..4 {
                                if p[i] > p[j] {
                                    inv += 1;
                                }
                            }
                        }
                        out.push((p, if inv % 2 == 0 { 1.0 } else { -1.0 }));
                    }
                }
            }
        }
        out
    }
}
