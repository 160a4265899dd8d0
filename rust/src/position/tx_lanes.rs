//! TX's closed formula (`tx::locate`) for several configurations at once,
//! one per SIMD lane, operation for operation as the scalar FMA copy
//! (`locate_g::<true>`), so every lane has the scalar bits.
//!
//! The lanes follow the common case: finite emissions, chi neither zero
//! nor null, Delta clearly positive, both roots finite. A configuration
//! off that path (degenerate, no real solution, a double root within
//! rounding, a non-finite value, a tiny square root) is marked, and the
//! caller locates it with the scalar `locate`. The per-lane choice of
//! xi = e_k (the largest |chi_k|) is a select among the four contractions.

#![cfg(target_arch = "x86_64")]

use super::status::Status;
use super::tx::{Location, CHI_NULL_REL, CHI_ZERO_REL, DELTA_REL};
use crate::dd::lanes::{Lane, DL};
use crate::dd::DD;
use crate::spacetime::{eps_basis_bivector, Vec4};

type L4<V> = [DL<V>; 4];

#[inline(always)]
unsafe fn sub4<V: Lane>(a: &L4<V>, b: &L4<V>) -> L4<V> {
    [a[0].sub(b[0]), a[1].sub(b[1]), a[2].sub(b[2]), a[3].sub(b[3])]
}

#[inline(always)]
unsafe fn add4<V: Lane>(a: &L4<V>, b: &L4<V>) -> L4<V> {
    [a[0].add(b[0]), a[1].add(b[1]), a[2].add(b[2]), a[3].add(b[3])]
}

/// `spacetime::minors2_g::<true>`.
#[inline(always)]
unsafe fn minors2<V: Lane>(u: &L4<V>, v: &L4<V>) -> [DL<V>; 6] {
    // (no closures here: a closure would not inherit the target features)
    [minor(u, v, 0, 1), minor(u, v, 0, 2), minor(u, v, 0, 3), minor(u, v, 1, 2), minor(u, v, 1, 3), minor(u, v, 2, 3)]
}

#[inline(always)]
unsafe fn minor<V: Lane>(u: &L4<V>, v: &L4<V>, i: usize, j: usize) -> DL<V> {
    u[i].mul_fma(v[j]).sub(u[j].mul_fma(v[i]))
}

/// `spacetime::eps3_minors_g::<true>`.
#[inline(always)]
unsafe fn eps3_minors<V: Lane>(u: &L4<V>, m: &[DL<V>; 6]) -> L4<V> {
    let (m01, m02, m03, m12, m13, m23) = (m[0], m[1], m[2], m[3], m[4], m[5]);
    [
        det3(u, [1, 2, 3], [m23, m13, m12]),
        det3(u, [0, 2, 3], [m23, m03, m02]).neg(),
        det3(u, [0, 1, 3], [m13, m03, m01]),
        det3(u, [0, 1, 2], [m12, m02, m01]).neg(),
    ]
}

/// u[p] m_qr - u[q] m_pr + u[r] m_pq for columns (p, q, r).
#[inline(always)]
unsafe fn det3<V: Lane>(u: &L4<V>, c: [usize; 3], m: [DL<V>; 3]) -> DL<V> {
    u[c[0]].mul_fma(m[0]).sub(u[c[1]].mul_fma(m[1])).add(u[c[2]].mul_fma(m[2]))
}

/// `spacetime::eta_g::<true>`.
#[inline(always)]
unsafe fn eta<V: Lane>(a: &L4<V>, b: &L4<V>) -> DL<V> {
    a[1].mul_fma(b[1]).add(a[2].mul_fma(b[2])).add(a[3].mul_fma(b[3])).sub(a[0].mul_fma(b[0]))
}

/// `spacetime::euclid2` (float64 sum of squares of the high parts).
#[inline(always)]
unsafe fn euclid2<V: Lane>(a: &L4<V>) -> V {
    a[0].hi.mul(a[0].hi).add(a[1].hi.mul(a[1].hi)).add(a[2].hi.mul(a[2].hi)).add(a[3].hi.mul(a[3].hi))
}

/// `DD::abs(x) > DD::abs(y)`.
#[inline(always)]
unsafe fn abs_gt<V: Lane>(x: DL<V>, y: DL<V>) -> V::Mask {
    let (a, b) = (x.abs(), y.abs());
    V::or(b.hi.lt(a.hi), V::and(b.hi.eq(a.hi), b.lo.lt(a.lo)))
}

/// Both roots of the configurations `g[lane]` (exactly `V::N`) into `out`,
/// and the lanes the caller must locate with the scalar code (bit i).
///
/// # Safety
///
/// The CPU features of `V`, inlined into a function compiled with them.
#[inline(always)]
pub unsafe fn locate<V: Lane>(g: &[[Vec4; 4]], out: &mut [Location]) -> u32 {
    let n = V::N;
    let zero = V::splat(0.0);
    let inf = V::splat(f64::INFINITY);
    let mut gl = [[DL::<V>::splat(DD::ZERO); 4]; 4];
    for (a, ga) in gl.iter_mut().enumerate() {
        for (k, c) in ga.iter_mut().enumerate() {
            let mut v = [DD::ZERO; 8];
            for (i, x) in g[..n].iter().enumerate() {
                v[i] = x[a][k];
            }
            *c = DL::load(&v);
        }
    }
    let mut redo = zero.lt(zero);
    for ga in &gl {
        for c in ga {
            redo = V::or(redo, V::not(c.hi.abs().lt(inf)));
        }
    }
    let g4 = gl[3];
    let e = [sub4(&gl[0], &g4), sub4(&gl[1], &g4), sub4(&gl[2], &g4)];
    let m23 = minors2(&e[1], &e[2]);
    let chi_low = eps3_minors(&e[0], &m23);
    let chi = [chi_low[0].neg(), chi_low[1], chi_low[2], chi_low[3]];
    let chi_e2 = euclid2(&chi);
    let size2 = euclid2(&e[0]).mul(euclid2(&e[1])).mul(euclid2(&e[2]));
    let zero_chi = V::not(V::splat(CHI_ZERO_REL * CHI_ZERO_REL).mul(size2).lt(chi_e2));
    redo = V::or(redo, zero_chi);
    let omega = [eta(&e[0], &e[0]).mul_pow2(0.5), eta(&e[1], &e[1]).mul_pow2(0.5), eta(&e[2], &e[2]).mul_pow2(0.5)];
    // k = the first index of the largest |chi_low| (the scalar fold)
    let mut kbest = zero;
    let mut best = chi_low[0];
    for (i, c) in chi_low.iter().enumerate().skip(1) {
        let gt = abs_gt(*c, best);
        kbest = V::select(gt, V::splat(i as f64), kbest);
        best = DL::select(gt, *c, best);
    }
    let (m31, m12) = (minors2(&e[2], &e[0]), minors2(&e[0], &e[1]));
    let mut h = [DL::<V>::splat(DD::ZERO); 6];
    for (i, hi) in h.iter_mut().enumerate() {
        *hi = m23[i].mul_fma(omega[0]).add(m31[i].mul_fma(omega[1])).add(m12[i].mul_fma(omega[2]));
    }
    // y_low = eps_basis_bivector(k, h) for each lane's k: the contraction's
    // components are +-h[pair] or zero, a fixed pattern per k
    let mut y_low = [DL::<V>::splat(DD::ZERO); 4];
    for k in 0..4 {
        let is_k = kbest.eq(V::splat(k as f64));
        let pattern = eps_basis_bivector(k, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0].map(DD::from_f64));
        for nu in 0..4 {
            let p = pattern[nu].hi;
            let v = if p == 0.0 {
                DL::<V>::splat(DD::ZERO)
            } else if p > 0.0 {
                h[p as usize - 1]
            } else {
                h[(-p) as usize - 1].neg()
            };
            y_low[nu] = DL::select(is_k, v, y_low[nu]);
        }
    }
    let s = DL::<V>::splat(DD::ONE).div(best).neg();
    let ys = [y_low[0].mul_fma(s), y_low[1].mul_fma(s), y_low[2].mul_fma(s), y_low[3].mul_fma(s)];
    let y_star = [ys[0].neg(), ys[1], ys[2], ys[3]];
    let a = eta(&chi, &chi);
    let b = eta(&y_star, &chi);
    let c = eta(&y_star, &y_star);
    let null = a.hi.abs().le(V::splat(CHI_NULL_REL).mul(chi_e2));
    redo = V::or(redo, null);
    let chi_neg = a.hi.lt(zero);
    let delta = b.mul_fma(b).sub(a.mul_fma(c));
    let noise = b.hi.mul(b.hi).add(a.hi.mul(c.hi).abs()).mul(V::splat(DELTA_REL));
    // Delta within rounding of zero, or negative: the scalar path
    redo = V::or(redo, V::not(noise.lt(delta.hi)));
    let (sq, tiny) = delta.sqrt();
    redo = V::or(redo, tiny);
    let bpos = V::not(b.hi.lt(zero)); // b.hi >= 0 (NaN lanes are redone)
    let sb = V::select(bpos, V::splat(1.0), V::splat(-1.0));
    let q = b.add(sq.mul_f64(sb)).neg();
    redo = V::or(redo, q.hi.eq(zero));
    let lam_same = c.div(q);
    let lam_opp = q.div(a);
    let lam = [DL::select(bpos, lam_opp, lam_same), DL::select(bpos, lam_same, lam_opp)];
    let mut roots = [[DL::<V>::splat(DD::ZERO); 4]; 2];
    let mut adm = [zero.lt(zero); 2];
    for i in 0..2 {
        redo = V::or(redo, V::not(lam[i].hi.abs().lt(inf)));
        let sc = [chi[0].mul_fma(lam[i]), chi[1].mul_fma(lam[i]), chi[2].mul_fma(lam[i]), chi[3].mul_fma(lam[i])];
        let y = add4(&y_star, &sc);
        let mut ok = V::not(y[0].hi.lt(zero));
        for c in &y {
            ok = V::and(ok, c.hi.abs().lt(inf));
        }
        for ea in &e {
            ok = V::and(ok, V::not(y[0].sub(ea[0]).hi.lt(zero)));
        }
        // y^0 >= 0 also fails for NaN: `ok` needs y finite, checked above
        adm[i] = ok;
        roots[i] = add4(&g4, &y);
    }
    let mut r = [[[DD::ZERO; 8]; 4]; 2];
    for i in 0..2 {
        for k in 0..4 {
            roots[i][k].store(&mut r[i][k]);
        }
    }
    let (a0, a1, neg) = (V::bits(adm[0]), V::bits(adm[1]), V::bits(chi_neg));
    let bad = V::bits(redo);
    for l in 0..n {
        if bad & (1 << l) == 0 {
            let root = |i: usize| [r[i][0][l], r[i][1][l], r[i][2][l], r[i][3][l]];
            out[l] = Location {
                roots: [root(0), root(1)],
                admissible: [a0 & (1 << l) != 0, a1 & (1 << l) != 0],
                chi_class: if neg & (1 << l) != 0 { -1 } else { 1 },
                double_root: false,
                base: Status::Ok,
            };
        }
    }
    bad
}
