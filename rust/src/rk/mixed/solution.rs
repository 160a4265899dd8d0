//! The result of a mixed-precision integration: double-double step states
//! and the float64 coefficients of every step's order-9 interpolant.

use crate::dd::DD;
use crate::rk::verner98_tableau::DEGREE;
use crate::rk::{step_containing, RkError, RkStats};

/// What `MixedSolution::parts` returns: times, step states, coefficient rows, counters.
pub(crate) type MixedParts<'a, const N: usize> = (&'a [DD], &'a [[DD; N]], &'a [[f64; N]], RkStats);

/// Accepted steps and their dense output; immutable once built.
#[derive(Clone, Debug)]
pub struct MixedSolution<const N: usize> {
    /// t_0 < t_1 < ... < t_n = t_end.
    times: Vec<DD>,
    states: Vec<[DD; N]>,
    /// DEGREE rows per step: d_1..d_9 of y(t_i + theta h) = y_i + sum_k d_k theta^k.
    coeffs: Vec<[f64; N]>,
    pub stats: RkStats,
}

impl<const N: usize> MixedSolution<N> {
    pub(super) fn new(t0: DD, y0: &[DD; N]) -> Self {
        MixedSolution { times: vec![t0], states: vec![*y0], coeffs: Vec::new(), stats: RkStats::default() }
    }

    pub(super) fn push_step(&mut self, t: DD, y: &[DD; N]) {
        self.times.push(t);
        self.states.push(*y);
    }

    pub(super) fn coeff_buffer(&mut self) -> &mut Vec<[f64; N]> {
        &mut self.coeffs
    }

    /// Times, step states, coefficients and counters: what `from_parts`
    /// needs to rebuild the same solution (`worldline::state`).
    pub(crate) fn parts(&self) -> MixedParts<'_, N> {
        (&self.times, &self.states, &self.coeffs, self.stats)
    }

    /// A solution from `parts` again; None unless the lengths agree (at
    /// least one time, a state per time, DEGREE coefficient rows per step)
    /// and the times increase.
    pub(crate) fn from_parts(
        times: Vec<DD>,
        states: Vec<[DD; N]>,
        coeffs: Vec<[f64; N]>,
        stats: RkStats,
    ) -> Option<Self> {
        let steps = times.len().checked_sub(1)?;
        let increasing = times.windows(2).all(|w| w[0] < w[1]);
        if states.len() != times.len() || coeffs.len() != steps * DEGREE || !increasing {
            return None;
        }
        Some(MixedSolution { times, states, coeffs, stats })
    }

    /// The accepted step end points t_0 < ... < t_n (t_0 first, t_n = t_end).
    pub fn step_times(&self) -> &[DD] {
        &self.times
    }

    /// The state at step time i.
    pub fn step_state(&self, i: usize) -> &[DD; N] {
        &self.states[i]
    }

    /// y(t) for t in the span: the stored states at step ends, else the
    /// step's state plus its float64 polynomial at theta = (t - t_i)/h
    /// (float64 theta: ~1e-16 of the change over the step).
    pub fn eval(&self, t: DD) -> Result<[DD; N], RkError> {
        let Some(i) = step_containing(&self.times, t) else {
            return Err(RkError::OutsideSpan { t: t.hi });
        };
        if t == self.times[i] {
            return Ok(self.states[i]);
        }
        if t == self.times[i + 1] {
            return Ok(self.states[i + 1]);
        }
        let theta = ((t - self.times[i]) / (self.times[i + 1] - self.times[i])).hi;
        let d = &self.coeffs[i * DEGREE..(i + 1) * DEGREE];
        let mut p = d[DEGREE - 1];
        for row in d[..DEGREE - 1].iter().rev() {
            for (pc, dc) in p.iter_mut().zip(row) {
                *pc = dc + theta * *pc;
            }
        }
        let y = &self.states[i];
        Ok(std::array::from_fn(|c| y[c] + theta * p[c]))
    }
}
