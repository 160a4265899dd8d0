//! Step-size control: the adaptive driver (PI controller, Hairer–Wanner
//! starting step) and the fixed-step driver used for order checks.

use super::step::{error_norm, scaled_norm, Workspace};
use super::verner98_tableau::STAGES;
use super::{OdeSystem, RkError, RkOptions, Solution};
use crate::dd::DD;

/// Exponent base of the controller: the error estimate (the order-8
/// embedded solution) has a local error O(h^9).
const P: f64 = 9.0;
const BETA1: f64 = 0.7 / P;
const BETA2: f64 = 0.4 / P;
const SAFETY: f64 = 0.9;
const FAC_MAX: f64 = 10.0;
const FAC_MIN: f64 = 0.2;
/// Floor of the previous error in the PI term (Hairer's DOP853 uses 1e-4).
const ERR_OLD_MIN: f64 = 1e-4;
/// A step shorter than this fraction of max(|t|, span) is below DD resolution.
const H_MIN_REL: f64 = 1e-30;

/// The PI step-size controller (Gustafsson; Hairer–Wanner IV.2), shared by
/// the double-double engine and the float64-stage engine (`mixed`).
pub(super) struct PiController {
    err_old: f64,
    rejected_last: bool,
}

impl PiController {
    pub fn new() -> Self {
        PiController { err_old: ERR_OLD_MIN, rejected_last: false }
    }

    /// Step factor after a rejected attempt with error norm `err` (> 1).
    pub fn rejected(&mut self, err: f64) -> f64 {
        self.rejected_last = true;
        (SAFETY * err.powf(-BETA1)).max(FAC_MIN)
    }

    /// Step factor after an accepted step with error norm `err` (<= 1); no
    /// growth right after a rejection.
    pub fn accepted(&mut self, err: f64) -> f64 {
        let mut fac = if err == 0.0 { FAC_MAX } else { SAFETY * err.powf(-BETA1) * self.err_old.powf(BETA2) };
        fac = fac.clamp(FAC_MIN, FAC_MAX);
        if self.rejected_last {
            fac = fac.min(1.0);
        }
        self.err_old = err.max(ERR_OLD_MIN);
        self.rejected_last = false;
        fac
    }
}

/// Clips the trial step h from t so that the last step lands exactly on
/// t_end (no sliver of a last step); true when this is the last step.
/// Errs when h has fallen below double-double resolution.
pub(super) fn clip_step(t: DD, t_end: DD, span: DD, h: &mut DD) -> Result<bool, RkError> {
    let remaining = t_end - t;
    let last = *h * 1.01 >= remaining;
    if last {
        *h = remaining;
    }
    let h_floor = H_MIN_REL * t.hi.abs().max(span.hi);
    if h.hi.is_nan() || h.hi <= h_floor {
        return Err(RkError::StepSizeUnderflow { t: t.hi });
    }
    Ok(last)
}

/// Hairer–Wanner starting step (Solving ODEs I, II.4), made independent of
/// the unit of time: from |y0|, |f0| and a difference estimate of |f'|, all
/// in the error norm, with time measured in the unit T = |y0| / |f0| (the
/// book's formula mixes 1/time and 1/time^2 and is only right for T ~ 1; with
/// times in metres, T ~ 1e12, it would start ten decades too small).
/// `k[0]` holds f(t0, y0).
fn initial_step<S: OdeSystem>(
    sys: &S,
    ws: &mut Workspace,
    groups: &[std::ops::Range<usize>],
    t0: DD,
    y0: &[DD],
    span: DD,
    opts: &RkOptions,
) -> Result<DD, RkError> {
    let (rtol, atol) = (opts.rtol, opts.atol);
    let d0 = scaled_norm(groups, y0, y0, rtol, atol);
    let d1 = scaled_norm(groups, &ws.k[0], y0, rtol, atol);
    // time unit; without a usable |y0| / |f0|, the span
    let t_unit = if d0 < 1e-5 || d1 < 1e-5 { span.hi } else { (d0 / d1).min(span.hi) };
    let h0 = DD::from_f64(0.01 * t_unit);
    let y1: Vec<DD> = (0..ws.dim).map(|c| y0[c] + h0 * ws.k[0][c]).collect();
    if !ws.eval_at(sys, t0 + h0, &y1, 1) {
        return Err(RkError::NonFinite { t: (t0 + h0).hi });
    }
    let df: Vec<DD> = (0..ws.dim).map(|c| ws.k[1][c] - ws.k[0][c]).collect();
    let d2 = scaled_norm(groups, &df, y0, rtol, atol) / h0.hi;
    // the book's max(d1, d2) with both derivatives in units of t_unit
    let dm = (d1 * t_unit).max(d2 * t_unit * t_unit);
    let h1 = if dm <= 1e-15 { 1e-3 * h0.hi } else { t_unit * (0.01 / dm).powf(1.0 / (P + 1.0)) };
    Ok(DD::from_f64((100.0 * h0.hi).min(h1).min(span.hi)))
}

/// Accepts the trial step from (t, y) of size h ending at t_new: evaluates
/// f(t_new, y_new) (the next step's first stage and extension stage 17) when
/// another step follows or dense output is kept, builds the step's
/// interpolant if asked, and records the step.
// The step's pieces live in the two drivers' loops (t, y, the step, the flags) and
// in the engine's buffers; a struct for one call site pair would only rename them.
#[allow(clippy::too_many_arguments)]
fn accept<S: OdeSystem>(
    sys: &S,
    ws: &mut Workspace,
    sol: &mut Solution,
    t: &mut DD,
    y: &mut [DD],
    t_new: DD,
    h: DD,
    more: bool,
    dense: bool,
) -> Result<(), RkError> {
    if (more || dense) && !ws.eval_y_new(sys, t_new, STAGES) {
        return Err(RkError::NonFinite { t: t_new.hi });
    }
    if dense && !ws.dense_coeffs(sys, *t, y, h, sol.coeff_buffer()) {
        return Err(RkError::NonFinite { t: t.hi });
    }
    y.copy_from_slice(&ws.y_new);
    *t = t_new;
    sol.push_step(t_new, y);
    sol.stats.steps += 1;
    ws.k.swap(0, STAGES);
    Ok(())
}

pub(super) fn run_adaptive<S: OdeSystem>(
    sys: &S,
    t0: DD,
    y0: &[DD],
    t_end: DD,
    opts: &RkOptions,
) -> Result<Solution, RkError> {
    let dim = sys.dim();
    let groups = sys.norm_groups();
    let mut ws = Workspace::new(dim);
    let mut sol = Solution::new(dim, t0, y0, opts.dense);
    let span = t_end - t0;
    let mut t = t0;
    let mut y = y0.to_vec();
    if !ws.eval_at(sys, t, &y, 0) {
        return Err(RkError::NonFinite { t: t.hi });
    }
    let mut h = match opts.h_init {
        Some(h) => h,
        None => initial_step(sys, &mut ws, &groups, t0, y0, span, opts)?,
    };
    let mut ctl = PiController::new();
    let mut attempts = 0usize;
    loop {
        if attempts >= opts.max_steps {
            return Err(RkError::MaxSteps { t: t.hi });
        }
        attempts += 1;
        let last = clip_step(t, t_end, span, &mut h)?;
        if !ws.trial(sys, t, &y, h) {
            return Err(RkError::NonFinite { t: t.hi });
        }
        let err = error_norm(&groups, &ws.err, &y, &ws.y_new, opts.rtol, opts.atol);
        if !err.is_finite() {
            return Err(RkError::NonFinite { t: t.hi });
        }
        if err > 1.0 {
            sol.stats.rejected += 1;
            h *= ctl.rejected(err);
            continue;
        }
        // accept
        let t_new = if last { t_end } else { t + h };
        accept(sys, &mut ws, &mut sol, &mut t, &mut y, t_new, h, !last, opts.dense)?;
        if last {
            break;
        }
        h *= ctl.accepted(err);
    }
    sol.stats.rhs_evals = ws.rhs_evals;
    Ok(sol)
}

pub(super) fn run_fixed<S: OdeSystem>(
    sys: &S,
    t0: DD,
    y0: &[DD],
    t_end: DD,
    n_steps: usize,
    dense: bool,
) -> Result<Solution, RkError> {
    let dim = sys.dim();
    let mut ws = Workspace::new(dim);
    let mut sol = Solution::new(dim, t0, y0, dense);
    let span = t_end - t0;
    let mut y = y0.to_vec();
    if !ws.eval_at(sys, t0, &y, 0) {
        return Err(RkError::NonFinite { t: t0.hi });
    }
    let mut t = t0;
    for i in 0..n_steps {
        // t_i = t0 + i * span / n, each computed directly (no drift)
        let t_new = if i + 1 == n_steps { t_end } else { t0 + span * ((i + 1) as f64) / (n_steps as f64) };
        let h = t_new - t;
        if !ws.trial(sys, t, &y, h) {
            return Err(RkError::NonFinite { t: t.hi });
        }
        accept(sys, &mut ws, &mut sol, &mut t, &mut y, t_new, h, i + 1 < n_steps, dense)?;
    }
    sol.stats.rhs_evals = ws.rhs_evals;
    Ok(sol)
}
