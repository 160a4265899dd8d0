//! The Verner 9(8) pair with float64 stages and a double-double state, for
//! a small quantity integrated over many steps: the deviation of an Encke
//! formulation (`crate::worldline::encke`).
//!
//! The right-hand side and the stage arguments y_n + h sum_j a_ij k_j are
//! float64: their rounding is ~1e-16 of the deviation and enters each step
//! once. The accumulation y_{n+1} = y_n + h sum_i b_i k_i is double-double
//! (the f64 increment times the double-double step, added to the
//! double-double state): in float64 it would add ~1e-16 of the state every
//! step, a random walk over the run (the 5.6e-10 m of a float64 calibration
//! on a 30 km deviation; docs/design.md, "Encke integration"). Proper time
//! is double-double throughout. The tableau is the double-double one of
//! `verner98_tableau`, used at its float64 high parts (their ~1e-16 relative
//! departure from the order conditions is of the stages' own rounding).
//!
//! Step control as in the double-double engine (`control`): the same PI
//! controller, an error norm per group of components, the last step landing
//! exactly on the end. The error of each group is measured against
//! `atol + rtol * size`, where the system gives the size of the full
//! quantity (the orbit, not the deviation), so `rtol` means what it means
//! for the double-double engine.

mod solution;
mod step;

pub use solution::MixedSolution;

use super::control::{clip_step, PiController};
use super::{RkError, RkStats};
use crate::dd::DD;
use std::ops::Range;
use step::Workspace;

/// A system dy/dtau = f(tau, y) with a float64 right-hand side, of
/// dimension N.
pub trait MixedSystem<const N: usize>: Sync {
    /// What the right-hand side precomputes once per step at the step's
    /// start (e.g. a reference point in double-double), used by every stage
    /// of that step.
    type Frame;
    fn frame(&self, tau: DD) -> Self::Frame;
    /// dy/dtau at (tau, y) into dydt, `frame` from the start of the step
    /// holding tau; a non-finite value fails the integration.
    fn rhs(&self, frame: &Self::Frame, tau: DD, y: &[f64; N], dydt: &mut [f64; N]);
    /// Groups of components that share one error scale.
    fn groups(&self) -> Vec<Range<usize>>;
    /// Per group, the size of the full quantity at (tau, y) (> 0) that
    /// rtol is relative to.
    fn sizes(&self, tau: DD, y: &[DD; N], out: &mut [f64]);
}

/// Settings of a mixed-precision integration.
#[derive(Clone, Debug)]
pub struct MixedOptions {
    /// Relative tolerance against the full quantities' sizes, 1e-28..=1e-12
    /// (float64 stages bound the useful range at ~1e-16 of the deviation).
    pub rtol: f64,
    /// Absolute tolerance in the units of y (>= 0, finite).
    pub atol: f64,
    /// First trial step (> 0, finite).
    pub h_init: DD,
    /// Bound on step attempts (accepted + rejected).
    pub max_steps: usize,
}

/// Integrates from (t0, y0) to t_end (> t0) with adaptive steps and the
/// order-9 dense output; the last step lands exactly on t_end.
pub fn integrate_mixed<S: MixedSystem<N>, const N: usize>(
    sys: &S,
    t0: DD,
    y0: &[DD; N],
    t_end: DD,
    opts: &MixedOptions,
) -> Result<MixedSolution<N>, RkError> {
    check(t0, y0, t_end, opts)?;
    let groups = sys.groups();
    let mut sizes = vec![0.0; groups.len()];
    let mut sizes_new = vec![0.0; groups.len()];
    let mut ws = Workspace::<N>::new();
    let mut sol = MixedSolution::new(t0, y0);
    let span = t_end - t0;
    let (mut t, mut y) = (t0, *y0);
    let mut frame = sys.frame(t);
    if !ws.eval_first(sys, &frame, t, &y) {
        return Err(RkError::NonFinite { t: t.hi });
    }
    let mut h = opts.h_init;
    let mut ctl = PiController::new();
    let mut stats = RkStats::default();
    for _ in 0..opts.max_steps {
        let last = clip_step(t, t_end, span, &mut h)?;
        if !ws.trial(sys, &frame, t, &y, h) {
            return Err(RkError::NonFinite { t: t.hi });
        }
        let t_new = if last { t_end } else { t + h };
        sys.sizes(t, &y, &mut sizes);
        sys.sizes(t_new, &ws.y_new, &mut sizes_new);
        let err = error_norm(&groups, &ws.err, &ws.err_scale, &sizes, &sizes_new, opts.rtol, opts.atol);
        if !err.is_finite() {
            return Err(RkError::NonFinite { t: t.hi });
        }
        if err > 1.0 {
            stats.rejected += 1;
            h *= ctl.rejected(err);
            continue;
        }
        // the step's end is the next step's first stage and the extension's
        // stage 17; then the interpolant
        if !ws.eval_end(sys, &frame, t_new) || !ws.dense_coeffs(sys, &frame, t, &y, h, sol.coeff_buffer()) {
            return Err(RkError::NonFinite { t: t_new.hi });
        }
        y = ws.y_new;
        t = t_new;
        sol.push_step(t, &y);
        stats.steps += 1;
        ws.end_to_first();
        frame = sys.frame(t);
        if last {
            stats.rhs_evals = ws.rhs_evals;
            sol.stats = stats;
            return Ok(sol);
        }
        h *= ctl.accepted(err);
    }
    Err(RkError::MaxSteps { t: t.hi })
}

fn check<const N: usize>(t0: DD, y0: &[DD; N], t_end: DD, opts: &MixedOptions) -> Result<(), RkError> {
    super::check_settings(opts.rtol, opts.atol, t0, t_end, Some(opts.h_init))?;
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(RkError::NonFinite { t: t0.hi });
    }
    Ok(())
}

/// Multiple of float64's unit roundoff in the float64 stage derivatives
/// (a few operations each); the error estimate cannot resolve less than
/// this times h sum |b_i - bhat_i| |k_i|.
const STAGE_ROUNDING: f64 = 8.0 * f64::EPSILON;

/// max over groups of |err_g| / (atol + rtol max(size_g, size_new_g) +
/// STAGE_ROUNDING |err_scale_g|), |.| the Euclidean length (NaN propagates).
/// The last term is the estimate's own rounding: without it a tolerance
/// below the float64 resolution of a large deviation (1.5e-10 m at rtol
/// 1e-18 on a 1.5e8 m orbit whose deviation is ~1e6 m) would shrink the
/// steps after noise, and more steps only add rounding.
fn error_norm(
    groups: &[Range<usize>],
    err: &[f64],
    err_scale: &[f64],
    sizes: &[f64],
    sizes_new: &[f64],
    rtol: f64,
    atol: f64,
) -> f64 {
    let mut worst = 0.0f64;
    let length = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    for (g, r) in groups.iter().enumerate() {
        let e = length(&err[r.clone()]);
        let sc = atol + rtol * sizes[g].max(sizes_new[g]) + STAGE_ROUNDING * length(&err_scale[r.clone()]);
        let q = if e == 0.0 { 0.0 } else { e / sc };
        if q > worst || q.is_nan() {
            worst = q;
        }
    }
    worst
}

#[cfg(test)]
mod tests;
