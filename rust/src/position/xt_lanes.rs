//! XT for several events on one nominal world line at once, one event per
//! SIMD lane: `xt::emission_time`'s float64 opening and double-double
//! Newton iteration, operation for operation, with the world line evaluated
//! in lanes (`worldline/nominal_lanes.rs`).
//!
//! The lanes follow the path almost every solve takes: the opening's
//! Newton steps until one is below `F64_STOP_M`, then double-double Newton
//! steps (never a bisection, never the span's end: nominal lines have no
//! end) until one of the scalar stopping rules holds. A lane that would
//! leave that path anywhere (a non-finite value, f = 0, a non-negative
//! slope, a bisection, a world-line evaluation off its lane path, the
//! evaluation budget) is marked and solved again by `emission_time` itself;
//! so every lane returns the scalar solve's bits, status and evaluation
//! count. Lanes that have converged keep their result while the others go on.

#![cfg(target_arch = "x86_64")]

use super::xt::{Emission, F64_STEPS, F64_STOP_M, MAX_EVALS, QUAD_SAFETY, STEP_TOL};
use crate::dd::lanes::{Lane, DL};
use crate::dd::DD;
use crate::spacetime::Vec4;
use crate::worldline::nominal::NominalWorldLine;
use crate::worldline::nominal_lanes::{event, event_f64_near, event_near, V4};
use crate::worldline::WorldLine;

/// `f64::max` for the curvature estimate (both finite and >= 0 or NaN `b`).
#[inline(always)]
unsafe fn max<V: Lane>(a: V, b: V) -> V {
    V::select(a.lt(b), b, a)
}

/// Emission times of `events` (exactly `V::N`) on `w`, and the lanes to
/// solve again with the scalar code (bit i).
///
/// # Safety
///
/// The CPU features of `V`, inlined into a function compiled with them.
#[inline(always)]
pub unsafe fn solve<V: Lane>(w: &NominalWorldLine, events: &[Vec4], out: &mut [Emission]) -> u32 {
    let n = V::N;
    let zero = V::splat(0.0);
    let inf = V::splat(f64::INFINITY);
    let mut ev: V4<V> = [DL::splat(DD::ZERO); 4];
    for (k, c) in ev.iter_mut().enumerate() {
        let mut v = [DD::ZERO; 8];
        for (i, e) in events[..n].iter().enumerate() {
            v[i] = e[k];
        }
        *c = DL::load(&v);
    }
    let mut redo = zero.lt(zero); // all false
    for c in &ev {
        redo = V::or(redo, V::not(c.hi.abs().lt(inf)));
    }
    // --- the float64 opening (`xt::opening`)
    let e = [ev[0].hi, ev[1].hi, ev[2].hi, ev[3].hi];
    let mut tau = e[0];
    let mut curv = zero;
    let mut prev = zero;
    let mut has_prev = zero.lt(zero);
    let mut evals = zero;
    let mut active = V::not(redo);
    let (mut from, mut x0, mut u0) = (zero, [zero; 4], [zero; 4]);
    for it in 0..F64_STEPS {
        let (x, u) = if it == 0 {
            // libm's sin and cos, lane by lane, as the scalar code calls them
            let t = tau.to_array();
            let (mut xa, mut ua) = ([[0.0; 8]; 4], [[0.0; 8]; 4]);
            for i in 0..n {
                let (x, u) = w.event_f64(t[i]).unwrap_or(([f64::NAN; 4], [f64::NAN; 4]));
                for k in 0..4 {
                    (xa[k][i], ua[k][i]) = (x[k], u[k]);
                }
            }
            let mut x = [zero; 4];
            let mut u = [zero; 4];
            for k in 0..4 {
                (x[k], u[k]) = (V::from_array(&xa[k]), V::from_array(&ua[k]));
            }
            (x, u)
        } else {
            let (x, u, off) = event_f64_near(w, tau, from, &x0, &u0);
            redo = V::or(redo, V::and(active, off));
            (x, u)
        };
        // inactive lanes keep their last evaluation
        for k in 0..4 {
            x0[k] = V::select(active, x[k], x0[k]);
            u0[k] = V::select(active, u[k], u0[k]);
        }
        from = V::select(active, tau, from);
        evals = V::select(active, evals.add(V::splat(1.0)), evals);
        let l = [e[0].sub(x[0]), e[1].sub(x[1]), e[2].sub(x[2]), e[3].sub(x[3])];
        let r = l[1].mul(l[1]).add(l[2].mul(l[2])).add(l[3].mul(l[3])).sqrt();
        let lu = l[1].mul(u[1]).add(l[2].mul(u[2])).add(l[3].mul(u[3]));
        let df = V::select(zero.lt(r), lu.div(r).sub(u[0]), u[0].neg());
        let step = l[0].sub(r).neg().div(df);
        let go_on = V::and(active, V::and(df.lt(zero), step.abs().lt(inf)));
        let astep = step.abs();
        curv = V::select(V::and(go_on, has_prev), max(curv, astep.div(prev.mul(prev))), curv);
        prev = V::select(go_on, astep, prev);
        has_prev = V::or(has_prev, go_on);
        tau = V::select(go_on, tau.add(step), tau);
        active = V::and(go_on, V::not(astep.le(V::splat(F64_STOP_M))));
        if V::bits(active) == 0 {
            break;
        }
    }
    // --- double-double Newton (`xt::emission_time`'s loop, its Newton path)
    let scale = e[0].abs();
    let mut tau = DL::<V>::from_f64(tau);
    let (mut lo, mut hi) = (tau, tau);
    let (mut has_lo, mut has_hi) = (zero.lt(zero), zero.lt(zero));
    let mut pns = tau; // previous Newton step
    let mut has_pns = zero.lt(zero);
    let mut live = V::not(redo);
    let (mut from, mut xp, mut up) = (tau, [tau; 4], [tau; 4]);
    // results of converged lanes
    let mut res_tau = tau;
    let mut res_at = tau;
    let (mut res_x, mut res_u) = ([tau; 4], [tau; 4]);
    let mut res_evals = zero;
    let mut done = zero.lt(zero);
    for it in 0..MAX_EVALS {
        let (x, u, off) = if it == 0 { event(w, tau) } else { event_near(w, tau, from, &xp, &up) };
        redo = V::or(redo, V::and(live, off));
        live = V::and(live, V::not(off));
        (from, xp, up) = (tau, x, u);
        evals = evals.add(V::splat(1.0));
        // residual (`xt::residual`)
        let l = [ev[0].sub(x[0]), ev[1].sub(x[1]), ev[2].sub(x[2]), ev[3].sub(x[3])];
        let (r, tiny) = l[1].mul_fma(l[1]).add(l[2].mul_fma(l[2])).add(l[3].mul_fma(l[3])).sqrt();
        let f = l[0].sub(r);
        let lu = l[1].hi.mul(u[1].hi).add(l[2].hi.mul(u[2].hi)).add(l[3].hi.mul(u[3].hi));
        let df = V::select(zero.lt(r.hi), lu.div(r.hi).sub(u[0].hi), u[0].hi.neg());
        let odd = V::or(V::or(tiny, V::not(f.hi.abs().lt(inf))), V::or(V::not(df.abs().lt(inf)), f.hi.eq(zero)));
        // a non-negative slope leaves the Newton path
        let odd = V::or(odd, V::not(df.lt(zero)));
        redo = V::or(redo, V::and(live, odd));
        live = V::and(live, V::not(odd));
        let fpos = zero.lt(f.hi);
        lo = DL::select(V::and(live, fpos), tau, lo);
        has_lo = V::or(has_lo, V::and(live, fpos));
        hi = DL::select(V::and(live, V::not(fpos)), tau, hi);
        has_hi = V::or(has_hi, V::and(live, V::not(fpos)));
        let tol_hi = tau.hi.abs().add(scale).add(V::splat(1.0)).mul(V::splat(STEP_TOL));
        let tol = DL::<V>::from_f64(tol_hi);
        let nt = tau.sub(f.div_f64(df));
        // a step below the resolution ends the solve
        let conv = V::and(live, nt.sub(tau).abs().le(tol));
        let mut fin_tau = nt;
        let mut fin = conv;
        live = V::and(live, V::not(conv));
        // the next iterate: Newton inside the bracket (else a bisection: redo)
        let both = V::and(has_lo, has_hi);
        let inside = V::and(lo.lt(nt), nt.lt(hi));
        let bisect = V::and(live, V::and(both, V::not(inside)));
        redo = V::or(redo, bisect);
        live = V::and(live, V::not(bisect));
        let step = nt.sub(tau).abs();
        let bracket = V::and(live, V::and(both, hi.sub(lo).abs().le(tol)));
        fin_tau = DL::select(bracket, nt, fin_tau);
        fin = V::or(fin, bracket);
        live = V::and(live, V::not(bracket));
        let grow = V::and(has_pns, zero.lt(pns.hi));
        curv = V::select(V::and(live, grow), max(curv, step.div(pns.mul(pns)).hi), curv);
        let quad = V::and(
            V::and(zero.lt(curv), curv.mul(step.hi).mul(step.hi).mul(V::splat(QUAD_SAFETY)).le(tol.hi)),
            step.hi.mul(V::splat(1e-15)).le(tol.hi),
        );
        let quad = V::and(live, quad);
        fin_tau = DL::select(quad, nt, fin_tau);
        fin = V::or(fin, quad);
        live = V::and(live, V::not(quad));
        // record the lanes that finished at this evaluation
        res_tau = DL::select(fin, fin_tau, res_tau);
        res_at = DL::select(fin, tau, res_at);
        for k in 0..4 {
            res_x[k] = DL::select(fin, x[k], res_x[k]);
            res_u[k] = DL::select(fin, u[k], res_u[k]);
        }
        res_evals = V::select(fin, evals, res_evals);
        done = V::or(done, fin);
        pns = DL::select(live, step, pns);
        has_pns = V::or(has_pns, live);
        tau = DL::select(live, nt, tau);
        if V::bits(live) == 0 {
            break;
        }
    }
    // the budget ran out (NoConvergence): the scalar code reports it
    redo = V::or(redo, V::not(done));
    let mut t = [DD::ZERO; 8];
    let mut at = [DD::ZERO; 8];
    let (mut xs, mut us) = ([[DD::ZERO; 8]; 4], [[DD::ZERO; 8]; 4]);
    res_tau.store(&mut t);
    res_at.store(&mut at);
    for k in 0..4 {
        res_x[k].store(&mut xs[k]);
        res_u[k].store(&mut us[k]);
    }
    let ne = res_evals.to_array();
    let bad = V::bits(redo);
    for i in 0..n {
        if bad & (1 << i) == 0 {
            let x = [xs[0][i], xs[1][i], xs[2][i], xs[3][i]];
            let u = [us[0][i], us[1][i], us[2][i], us[3][i]];
            out[i] = Emission::solved(t[i], ne[i] as usize, at[i], x, u);
        }
    }
    bad
}
