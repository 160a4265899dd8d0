//! The result of an integration: accepted step endpoints and, when asked
//! for, the order-9 interpolant of every step.

use super::lincomb::poly_eval;
use super::verner98_tableau::DEGREE;
use super::{RkError, RkStats};
use crate::dd::DD;

/// Accepted steps of one integration and their dense output. Immutable
/// once built, so it can be shared between threads.
#[derive(Clone, Debug)]
pub struct Solution {
    dim: usize,
    /// t_0 < t_1 < ... < t_n = t_end.
    times: Vec<DD>,
    /// (n + 1) * dim states, step i at i * dim.
    states: Vec<DD>,
    /// n * DEGREE * dim polynomial coefficients (empty without dense output):
    /// step i, power k = 1..=9, component c at (i * DEGREE + k - 1) * dim + c.
    coeffs: Vec<DD>,
    dense: bool,
    pub stats: RkStats,
}

impl Solution {
    pub(super) fn new(dim: usize, t0: DD, y0: &[DD], dense: bool) -> Self {
        Solution { dim, times: vec![t0], states: y0.to_vec(), coeffs: Vec::new(), dense, stats: RkStats::default() }
    }

    /// Appends an accepted step ending at (t, y).
    pub(super) fn push_step(&mut self, t: DD, y: &[DD]) {
        self.times.push(t);
        self.states.extend_from_slice(y);
    }

    /// Buffer the dense coefficients of the step being accepted go into.
    pub(super) fn coeff_buffer(&mut self) -> &mut Vec<DD> {
        &mut self.coeffs
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Everything the solution holds: dim, step times, states, dense
    /// coefficients, whether it has dense output, and its work counters.
    pub(crate) fn parts(&self) -> (usize, &[DD], &[DD], &[DD], bool, RkStats) {
        (self.dim, &self.times, &self.states, &self.coeffs, self.dense, self.stats)
    }

    /// A solution from `parts` again; None unless the lengths agree (at least
    /// one time, dim states per time, DEGREE * dim coefficients per step when
    /// dense, none otherwise).
    pub(crate) fn from_parts(
        dim: usize,
        times: Vec<DD>,
        states: Vec<DD>,
        coeffs: Vec<DD>,
        dense: bool,
        stats: RkStats,
    ) -> Option<Solution> {
        let steps = times.len().checked_sub(1)?;
        let want_coeffs = if dense { steps * DEGREE * dim } else { 0 };
        if dim == 0 || states.len() != times.len() * dim || coeffs.len() != want_coeffs {
            return None;
        }
        Some(Solution { dim, times, states, coeffs, dense, stats })
    }

    pub fn has_dense_output(&self) -> bool {
        self.dense
    }

    pub fn t_span(&self) -> (DD, DD) {
        (self.times[0], *self.times.last().expect("at least t0"))
    }

    pub fn steps(&self) -> usize {
        self.times.len() - 1
    }

    /// Accepted step endpoint i in 0..=steps() (0 is t0).
    pub fn step_time(&self, i: usize) -> DD {
        self.times[i]
    }

    /// State at step_time(i).
    pub fn step_state(&self, i: usize) -> &[DD] {
        &self.states[i * self.dim..(i + 1) * self.dim]
    }

    /// The interpolant coefficients d_1..d_9 of step i in 0..steps() (power
    /// k at (k - 1) * dim), empty without dense output; for re-expressions of
    /// the dense output such as the bodies' float64 table.
    pub fn step_coeffs(&self, i: usize) -> &[DD] {
        if !self.dense {
            return &[];
        }
        &self.coeffs[i * DEGREE * self.dim..(i + 1) * DEGREE * self.dim]
    }

    /// Dense output y(t) for t in the span, into out (len dim). Step
    /// endpoints return the stored states exactly.
    pub fn eval_into(&self, t: DD, out: &mut [DD]) -> Result<(), RkError> {
        if out.len() != self.dim {
            return Err(RkError::DimensionMismatch { expected: self.dim, got: out.len() });
        }
        self.eval_prefix_into(t, out)
    }

    /// The first out.len() (<= dim) components of y(t), as `eval_into`
    /// (only those are evaluated).
    pub fn eval_prefix_into(&self, t: DD, out: &mut [DD]) -> Result<(), RkError> {
        let m = out.len();
        if m > self.dim {
            return Err(RkError::DimensionMismatch { expected: self.dim, got: m });
        }
        let Some(i) = step_containing(&self.times, t) else {
            return Err(RkError::OutsideSpan { t: t.hi });
        };
        if t == self.times[i] {
            out.copy_from_slice(&self.step_state(i)[..m]);
            return Ok(());
        }
        if t == self.times[i + 1] {
            out.copy_from_slice(&self.step_state(i + 1)[..m]);
            return Ok(());
        }
        if !self.dense {
            return Err(RkError::NoDenseOutput { t: t.hi });
        }
        let theta = (t - self.times[i]) / (self.times[i + 1] - self.times[i]);
        let d = &self.coeffs[i * DEGREE * self.dim..(i + 1) * DEGREE * self.dim];
        let y = self.step_state(i);
        // y + sum_k d_k theta^k (components interleaved, y added last)
        poly_eval(&y[..m], d, self.dim, theta, DEGREE, out);
        Ok(())
    }

    pub fn eval(&self, t: DD) -> Result<Vec<DD>, RkError> {
        let mut out = vec![DD::ZERO; self.dim];
        self.eval_into(t, &mut out)?;
        Ok(out)
    }
}
/// The step i of the step endpoints `times` with times[i] <= t <=
/// times[i + 1]: the last step starting at or before t, clamped to the last
/// step (so a step's end time belongs to the step before it only at the
/// span's end). None outside [times[0], times[last]], for NaN, or with no
/// step. Shared by every per-step table (the dense output, the bodies' and
/// the satellites' positions tables), so all of them pick the same piece.
///
/// The search starts at the step the mean step length predicts and walks
/// from there (the adaptive steps of an orbit change slowly, so t is
/// almost always in that step or the next), falling back to bisection
/// after `WALK` moves: the same step as the bisection alone, whatever the
/// steps, in ~70 instructions (callgrind, satellites' tables) where the
/// bisection over a few hundred double-double times took ~260.
pub(crate) fn step_containing(times: &[DD], t: DD) -> Option<usize> {
    let n = times.len().checked_sub(1).filter(|&n| n > 0)?;
    if !(t >= times[0] && t <= times[n]) {
        return None;
    }
    // the predicted step (a NaN or infinite quotient casts to 0 or saturates, then clamps)
    let mut i = (((t.hi - times[0].hi) / (times[n].hi - times[0].hi) * n as f64) as usize).min(n - 1);
    for _ in 0..WALK {
        if times[i] > t {
            i -= 1; // i >= 1: times[0] <= t
        } else if i + 1 < n && times[i + 1] <= t {
            i += 1;
        } else {
            return Some(i);
        }
    }
    Some(bisect(times, t, n))
}

/// Moves of `step_containing`'s walk before it bisects.
const WALK: usize = 4;

/// `step_containing` by bisection (t inside the span, n steps).
fn bisect(times: &[DD], t: DD, n: usize) -> usize {
    (times.partition_point(|&x| x <= t) - 1).min(n - 1)
}

#[cfg(test)]
mod step_tests {
    use super::*;

    /// Oracle: the bisection alone, on step times that are uniform, slowly
    /// varying, wildly varying (steps over 1e-6..1e3) and with repeats, at
    /// every step time, its neighbours, random points, the ends and
    /// outside.
    #[test]
    fn step_containing_is_the_bisections_step() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..40 {
            let n = 1 + case * 13;
            let mut times = vec![DD::from_f64(1e12) + DD::from_f64(uniform() * 1e-4)];
            for k in 0..n {
                let h = match case % 4 {
                    0 => 60.0,
                    1 => 60.0 * (1.0 + 0.3 * (k as f64 / 50.0).sin()),
                    2 => 10f64.powf(-6.0 + 9.0 * uniform()),
                    _ => {
                        if uniform() < 0.1 {
                            0.0
                        } else {
                            30.0
                        }
                    }
                };
                let last = *times.last().unwrap();
                times.push(last + DD::from_f64(h) + DD::from_f64(h * 1e-20));
            }
            let (first, last) = (times[0], times[n]);
            let mut probes = vec![first, last, first - DD::from_f64(1.0), last + DD::from_f64(1.0), DD::NAN];
            for &tk in &times {
                probes.extend([tk, tk + DD::from_f64(1e-9), tk - DD::from_f64(1e-9), tk + DD::from_f64(tk.hi * 1e-30)]);
            }
            for _ in 0..500 {
                probes.push(first + (last - first) * DD::from_f64(uniform()));
            }
            for t in probes {
                let inside = t >= first && t <= last;
                let want = inside.then(|| bisect(&times, t, n));
                assert_eq!(step_containing(&times, t), want, "case {case}, n {n}, t {t:?}");
            }
        }
    }
}
