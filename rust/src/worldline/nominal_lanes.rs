//! Nominal world lines evaluated at several proper times at once, one per
//! SIMD lane (`dd/lanes.rs`): `NominalWorldLine::eval` / `position` and the
//! small-step rotation of `event_near`, with exactly the operations of the
//! scalar FMA copies (`eval_impl::<true>`, `step_impl::<true>`), so every
//! lane has the scalar bits. Lanes whose phase the scalar sin_cos sends off
//! its table path come back marked; the caller evaluates those with the
//! scalar code.

#![cfg(target_arch = "x86_64")]

use super::nominal::{NominalWorldLine, NEAR_MAX_RAD};
use crate::dd::lanes::{Lane, DL};
use crate::dd::trig_lanes::sin_cos;

/// Four double-double components in lanes.
pub type V4<V> = [DL<V>; 4];

/// X(tau), (sin a, cos a) and the lanes to redo (the scalar `position_sc`).
///
/// # Safety
///
/// The CPU features of `V`, inlined into a function compiled with them.
#[inline(always)]
unsafe fn position_sc<V: Lane>(w: &NominalWorldLine, tau: DL<V>) -> (V4<V>, DL<V>, DL<V>, V::Mask) {
    let (sa, ca, other) = sin_cos(DL::<V>::splat(w.orbit.a0).add(DL::<V>::splat(w.rate).mul_fma(tau)));
    let (p, q) = (&w.p, &w.q);
    let x = [
        DL::<V>::splat(w.gamma).mul_fma(tau),
        ca.mul_fma(DL::<V>::splat(p[0])).add(sa.mul_fma(DL::<V>::splat(q[0]))),
        ca.mul_fma(DL::<V>::splat(p[1])).add(sa.mul_fma(DL::<V>::splat(q[1]))),
        sa.mul_fma(DL::<V>::splat(q[2])),
    ];
    (x, sa, ca, other)
}

/// X(tau) and U(tau) (`NominalWorldLine::eval`), and the lanes to redo.
///
/// # Safety
///
/// As `position_sc`.
#[inline(always)]
pub unsafe fn event<V: Lane>(w: &NominalWorldLine, tau: DL<V>) -> (V4<V>, V4<V>, V::Mask) {
    let (x, sa, ca, other) = position_sc(w, tau);
    let (rp, rq) = (&w.rp, &w.rq);
    let u = [
        DL::<V>::splat(w.gamma),
        ca.mul_fma(DL::<V>::splat(rq[0])).sub(sa.mul_fma(DL::<V>::splat(rp[0]))),
        ca.mul_fma(DL::<V>::splat(rq[1])).sub(sa.mul_fma(DL::<V>::splat(rp[1]))),
        ca.mul_fma(DL::<V>::splat(rq[2])),
    ];
    (x, u, other)
}

/// X(tau) alone (`WorldLine::position`), and the lanes to redo.
///
/// # Safety
///
/// As `position_sc`.
#[inline(always)]
pub unsafe fn position<V: Lane>(w: &NominalWorldLine, tau: DL<V>) -> (V4<V>, V::Mask) {
    let (x, _, _, other) = position_sc(w, tau);
    (x, other)
}

/// `event_near(tau, from, x0, u0)`: the rotation of `step_impl` where the
/// scalar code takes it, and the lanes where it would evaluate afresh
/// (|Delta a| beyond `NEAR_MAX_RAD` or a non-finite start), to redo.
///
/// # Safety
///
/// As `position_sc`.
#[inline(always)]
pub unsafe fn event_near<V: Lane>(
    w: &NominalWorldLine,
    tau: DL<V>,
    from: DL<V>,
    x0: &V4<V>,
    u0: &V4<V>,
) -> (V4<V>, V4<V>, V::Mask) {
    let d = tau.sub(from);
    let da = V::splat(w.rate.hi).mul(d.hi);
    let inf = V::splat(f64::INFINITY);
    let mut fine = da.abs().le(V::splat(NEAR_MAX_RAD));
    for c in x0.iter().chain(u0) {
        fine = V::and(fine, c.hi.abs().lt(inf));
    }
    let c1 = V::splat(-0.5).mul(da).mul(da);
    let s3 = da.neg().mul(da).div(V::splat(6.0));
    let r2d = DL::<V>::splat(w.rate).mul_fma(DL::<V>::splat(w.rate).mul_fma(d));
    let zero = DL::<V>::splat(crate::dd::DD::ZERO);
    let mut x = [DL::<V>::splat(w.gamma).mul_fma(tau), zero, zero, zero];
    let mut u = [DL::<V>::splat(w.gamma), zero, zero, zero];
    for k in 1..4 {
        let xt = x0[k].hi.mul(c1).add(u0[k].hi.mul(d.hi).mul(s3));
        x[k] = x0[k].add(u0[k].mul_fma(d)).add_f64(xt);
        let ut = u0[k].hi.mul(c1).sub(x0[k].hi.mul(r2d.hi).mul(s3));
        u[k] = u0[k].sub(x0[k].mul_fma(r2d)).add_f64(ut);
    }
    (x, u, V::not(fine))
}

/// `NominalWorldLine::event_f64_near` in lanes, and the lanes where the
/// scalar code would evaluate afresh instead (|Delta a| > 1e-3 rad or a
/// non-finite start).
///
/// # Safety
///
/// As `position_sc`.
#[inline(always)]
pub unsafe fn event_f64_near<V: Lane>(
    w: &NominalWorldLine,
    tau: V,
    from: V,
    x0: &[V; 4],
    u0: &[V; 4],
) -> ([V; 4], [V; 4], V::Mask) {
    let one = V::splat(1.0);
    let inf = V::splat(f64::INFINITY);
    let da = V::splat(w.rate.hi).mul(tau.sub(from));
    let mut fine = da.abs().le(V::splat(1e-3));
    for c in x0.iter().chain(u0) {
        fine = V::and(fine, c.abs().lt(inf));
    }
    let d2 = da.mul(da);
    let c = one.sub(d2.mul(V::splat(0.5).sub(d2.mul(V::splat(1.0 / 24.0).sub(d2.div(V::splat(720.0)))))));
    let s =
        da.mul(one.sub(d2.mul(V::splat(1.0 / 6.0).sub(d2.mul(V::splat(1.0 / 120.0).sub(d2.div(V::splat(5040.0))))))));
    let (r, ir) = (V::splat(w.rate.hi), V::splat(1.0 / w.rate.hi));
    let mut x = [V::splat(w.gamma.hi).mul(tau), one, one, one];
    let mut u = [V::splat(w.gamma.hi), one, one, one];
    for k in 1..4 {
        x[k] = x0[k].mul(c).add(u0[k].mul(ir).mul(s));
        u[k] = u0[k].mul(c).sub(x0[k].mul(r).mul(s));
    }
    (x, u, V::not(fine))
}
