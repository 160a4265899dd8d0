//! XT: emission coordinates of an event. For a world line X_A(tau), the
//! proper time tau with
//!     f(tau) = t - t_A(tau) - |x - x_A(tau)| = 0     (past light cone).
//! f is strictly decreasing for a timelike world line (f' = -(u^0 - n.u) < 0
//! with n the unit vector from the satellite to the user), so the root is
//! unique and every evaluation tells on which side of it we stand.
//!
//! Two phases. Opening: Newton in float64 on `event_f64` from tau = t
//! (proper ~ coordinate time), until a step is below `F64_STOP_M`; this
//! removes the light time and leaves the f64 noise (~ulp(t)). Then
//! safeguarded Newton in double-double: Newton steps inside the bracket the
//! evaluations build, bisection when a step leaves it, the span end when a
//! step leaves the span (a root beyond it is OutsideSpan).
//! Convergence: a step below `STEP_TOL` (|tau| + |t|), or the quadratic model
//! s_{n+1} ~ C s_n^2 predicting the next step below it, with C the largest
//! ratio |s_{n+1}| / |s_n|^2 seen over consecutive Newton steps, times
//! `QUAD_SAFETY`.

use super::status::Status;
use crate::dd::DD;
use crate::spacetime::Vec4;
use crate::spacetime::{norm3, sub};
use crate::worldline::WorldLine;

/// Double-double evaluation budget per solve.
pub const MAX_EVALS: usize = 60;
/// float64 opening steps at most, and the step size that ends them (metres).
pub(crate) const F64_STEPS: usize = 4;
pub(crate) const F64_STOP_M: f64 = 1.0;
/// Relative step tolerance, about 8 u^2 (u^2 = 2^-106).
pub const STEP_TOL: f64 = 1e-31;
/// Safety factor on the predicted next Newton step.
pub(crate) const QUAD_SAFETY: f64 = 1e3;

/// Result of one light-cone solve.
#[derive(Clone, Copy, Debug)]
pub struct Emission {
    pub tau: DD,
    pub status: Status,
    /// World-line evaluations used (float64 and double-double).
    pub evals: u8,
    /// The last evaluated iterate: its proper time, X and U.
    at: DD,
    x: Vec4,
    u: Vec4,
}

impl Emission {
    fn fail(status: Status, evals: usize) -> Emission {
        let nan = [DD::NAN; 4];
        Emission { tau: DD::NAN, status, evals: evals as u8, at: DD::NAN, x: nan, u: nan }
    }

    /// A converged solve: `tau`, the evaluations used and the last
    /// evaluated iterate (its proper time, X and U), as `emission_time`
    /// returns it (for the SIMD kernels of `lanes.rs`).
    pub(crate) fn solved(tau: DD, evals: usize, at: DD, x: Vec4, u: Vec4) -> Emission {
        Emission { tau, status: Status::Ok, evals: evals.min(255) as u8, at, x, u }
    }

    /// A pair not solved (screened out by the caller): NaN, no evaluation.
    pub fn skipped(status: Status) -> Emission {
        Emission::fail(status, 0)
    }

    /// The emission point of a converged solve rounded to float64 (hi + lo
    /// of `last`'s X), for float64 uses such as visibility; None unless Ok.
    pub fn point(&self) -> Option<[f64; 4]> {
        (self.status == Status::Ok).then(|| self.last().0.map(|c| c.hi + c.lo))
    }

    /// X and U of the last evaluated iterate, X carried to `tau` by one
    /// first-order step X + U (tau - at): enough for float64 diagnostics
    /// such as the Jacobian. The final step is up to ~1e-2 m (the float64
    /// rounding of the opening), so the neglected curvature term is ~1e-20 m
    /// and the step itself needs no more than float64 (|U d| <= 1e-2 m,
    /// rounded to < 1e-18 m).
    pub fn last(&self) -> (Vec4, Vec4) {
        let d = (self.tau - self.at).hi;
        let (x, u) = (&self.x, &self.u);
        (std::array::from_fn(|k| x[k] + u[k].hi * d), *u)
    }
}

/// The light cone XT solves on: f = t - t_A - (time of flight) at the
/// world line's event X, U, in double-double, and df/dtau in float64.
pub trait Cone: Sync {
    fn residual(&self, event: &Vec4, x: &Vec4, u: &Vec4) -> (DD, f64);
}

/// Minkowski light (the paper's): time of flight |x - x_A|.
pub struct Minkowski;

impl Cone for Minkowski {
    #[inline]
    fn residual(&self, event: &Vec4, x: &Vec4, u: &Vec4) -> (DD, f64) {
        residual(event, x, u)
    }
}

/// f in double-double and f' in float64 at the world line's event X, U.
/// f' only scales the Newton step: its relative error ~1e-16 times a final
/// step of ~ulp(t) stays 16 times below `STEP_TOL` (|tau| + |t|).
#[inline]
pub(super) fn residual(event: &Vec4, x: &Vec4, u: &Vec4) -> (DD, f64) {
    let l = sub(event, x);
    let r = norm3(&l);
    let f = l[0] - r;
    let (lh, uh) = (l.map(|c| c.hi), u.map(|c| c.hi));
    let lu = lh[1] * uh[1] + lh[2] * uh[2] + lh[3] * uh[3];
    let df = if r.hi > 0.0 { lu / r.hi - uh[0] } else { -uh[0] };
    (f, df)
}

/// The float64 opening: (tau guess, curvature estimate C, evaluations).
fn opening(line: &dyn WorldLine, event: &Vec4, span: (f64, f64)) -> (f64, f64, usize) {
    let e = event.map(|c| c.hi);
    let mut tau = e[0].max(span.0).min(span.1);
    let mut curv: f64 = 0.0;
    let mut prev: Option<f64> = None;
    let mut last: Option<(f64, [f64; 4], [f64; 4])> = None;
    let mut evals = 0;
    while evals < F64_STEPS {
        let at = match &last {
            Some((from, x0, u0)) => line.event_f64_near(tau, *from, x0, u0),
            None => line.event_f64(tau),
        };
        let Ok((x, u)) = at else { break };
        last = Some((tau, x, u));
        evals += 1;
        let l = [e[0] - x[0], e[1] - x[1], e[2] - x[2], e[3] - x[3]];
        let r = (l[1] * l[1] + l[2] * l[2] + l[3] * l[3]).sqrt();
        let df = if r > 0.0 { (l[1] * u[1] + l[2] * u[2] + l[3] * u[3]) / r - u[0] } else { -u[0] };
        let step = -(l[0] - r) / df;
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN slope ends the opening
        if !(df < 0.0) || !step.is_finite() {
            break;
        }
        if let Some(p) = prev {
            curv = curv.max(step.abs() / (p * p));
        }
        prev = Some(step.abs());
        tau = (tau + step).max(span.0).min(span.1);
        if step.abs() <= F64_STOP_M {
            break;
        }
    }
    (tau, curv, evals)
}

/// Proper time at which `line` emits the photon received at `event`.
pub fn emission_time(line: &dyn WorldLine, event: &Vec4) -> Emission {
    emission_time_on(line, event, &Minkowski)
}

/// `emission_time` on the light cone `cone`. The float64 opening stays
/// Minkowski (it ends ~1 m from the root; a delay of centimetres is left to
/// the double-double phase).
pub fn emission_time_on<C: Cone>(line: &dyn WorldLine, event: &Vec4, cone: &C) -> Emission {
    if !event.iter().all(|c| c.is_finite()) {
        return Emission::fail(Status::NotFinite, 0);
    }
    let (s0, s1) = line.span();
    let (guess, mut curv, mut evals) = opening(line, event, (s0.hi, s1.hi));
    let mut tau = DD::from_f64(guess).max(s0).min(s1);
    let scale = event[0].hi.abs();
    // bracket: f(lo) > 0 > f(hi); None while unknown
    let mut lo: Option<DD> = None;
    let mut hi: Option<DD> = None;
    // the previous step, when it was a Newton step
    let mut prev_newton_step: Option<DD> = None;
    // the previous double-double evaluation (tau, X, U): the next one
    // steps from it where the line can (WorldLine::event_near)
    let mut prev: Option<(DD, Vec4, Vec4)> = None;
    for _ in 0..MAX_EVALS {
        let at = match &prev {
            Some((from, x0, u0)) => line.event_near(tau, *from, x0, u0),
            None => line.event(tau),
        };
        let (x, u) = match at {
            Ok(v) => v,
            Err(e) => return Emission::fail(e.into(), evals + 1),
        };
        prev = Some((tau, x, u));
        evals += 1;
        // a converged root one tolerance beyond an end of the span is that end
        let done =
            |t: DD| Emission { tau: t.max(s0).min(s1), status: Status::Ok, evals: evals.min(255) as u8, at: tau, x, u };
        let (f, df) = cone.residual(event, &x, &u);
        if !f.is_finite() || !df.is_finite() {
            return Emission::fail(Status::NotFinite, evals);
        }
        if f.hi == 0.0 {
            return done(tau);
        }
        if f.hi > 0.0 {
            lo = Some(tau);
        } else {
            hi = Some(tau);
        }
        let tol = DD::from_f64((tau.hi.abs() + scale + 1.0) * STEP_TOL);
        let newton = if df < 0.0 { Some(tau - f / df) } else { None };
        if let Some(n) = newton {
            // a step below the resolution ends the solve, bracket or not
            if (n - tau).abs() <= tol {
                return done(n);
            }
        }
        let (mut next, mut is_newton) = match (newton, lo, hi) {
            (Some(n), Some(a), Some(b)) if n > a && n < b => (n, true),
            (_, Some(a), Some(b)) => ((a + b).mul_pow2(0.5), false),
            (Some(n), _, _) => (n, true),
            // f' >= 0 cannot happen on a timelike line; step outward by |f|
            (None, Some(a), None) => (a + f.abs() + 1.0, false),
            (None, None, Some(b)) => (b - f.abs() - 1.0, false),
            (None, None, None) => return Emission::fail(Status::NoConvergence, evals),
        };
        // outside the span: try the end once; a root beyond it is an error
        if next > s1 || next < s0 {
            let end = if next > s1 { s1 } else { s0 };
            if end == tau {
                return Emission::fail(Status::OutsideSpan, evals);
            }
            next = end;
            is_newton = false;
        }
        let step = (next - tau).abs();
        if let (Some(a), Some(b)) = (lo, hi) {
            if (b - a).abs() <= tol {
                return done(next);
            }
        }
        if let (true, Some(p)) = (is_newton, prev_newton_step) {
            if p.hi > 0.0 {
                curv = curv.max((step / (p * p)).hi);
            }
        }
        // quadratic model: the next step would be ~ C step^2 (+ the f64
        // derivative's 1e-16 step)
        if is_newton && curv > 0.0 && curv * step.hi * step.hi * QUAD_SAFETY <= tol.hi && step.hi * 1e-15 <= tol.hi {
            return done(next);
        }
        prev_newton_step = if is_newton { Some(step) } else { None };
        tau = next;
    }
    Emission::fail(Status::NoConvergence, evals)
}
