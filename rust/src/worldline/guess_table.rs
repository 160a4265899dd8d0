//! A float64 cubic-Hermite table of a perturbed world line, for the XT
//! solver's opening Newton steps only (`WorldLine::event_f64`).
//!
//! Nodes every `GUESS_STEP_M` of proper time hold X and U rounded to
//! float64; between nodes X is the cubic Hermite interpolant of (X, U) and
//! U its derivative. Interpolation error: h^4/384 max|X''''| ~ R (h w)^4 /
//! 384 ~ 3e-4 m for Galileo (w h ~ 7.5e-3 rad), below the float64 rounding
//! of t (~4e-3 m at 19 h) that the opening lives with anyway; the
//! double-double Newton steps that follow use the full dense output.

use crate::constants::C_M_S;
use crate::spacetime::Vec4;
use crate::worldline::EvalError;

/// Node spacing: 60 s of proper time, metres.
pub const GUESS_STEP_M: f64 = 60.0 * C_M_S;

pub struct GuessTable {
    tau0: f64,
    h: f64,
    /// The sampled span's end as given (the last node's time).
    span_end: f64,
    /// Per node: X (4) then U (4).
    nodes: Vec<[f64; 8]>,
}

/// Intervals and spacing of the nodes over `span` (finite, ordered).
fn layout(span: (f64, f64)) -> Option<(usize, f64)> {
    let (a, b) = span;
    if !(a.is_finite() && b.is_finite() && b > a) {
        return None;
    }
    let n = ((b - a) / GUESS_STEP_M).ceil().max(1.0) as usize;
    Some((n, (b - a) / n as f64))
}

impl GuessTable {
    /// Samples `event` at nodes spanning [span.0, span.1] (finite, ordered).
    pub fn build(span: (f64, f64), event: impl Fn(f64) -> Result<(Vec4, Vec4), EvalError>) -> Option<GuessTable> {
        let (a, b) = span;
        let (n, h) = layout(span)?;
        let mut nodes = Vec::with_capacity(n + 1);
        for j in 0..=n {
            let tau = if j == n { b } else { a + h * j as f64 };
            let (x, u) = event(tau).ok()?;
            let mut row = [0.0; 8];
            for k in 0..4 {
                row[k] = x[k].hi;
                row[4 + k] = u[k].hi;
            }
            nodes.push(row);
        }
        Some(GuessTable { tau0: a, h, span_end: b, nodes })
    }

    /// The nodes: what `from_nodes` takes back (the rest follows from the span).
    pub(crate) fn nodes(&self) -> &[[f64; 8]] {
        &self.nodes
    }

    /// The table `build` makes for a line of proper-time `span` whose node
    /// values are `nodes`; None unless their count is the one `build` lays
    /// out for that span.
    pub(crate) fn from_nodes(span: (f64, f64), nodes: Vec<[f64; 8]>) -> Option<GuessTable> {
        let (n, h) = layout(span)?;
        (nodes.len() == n + 1).then_some(GuessTable { tau0: span.0, h, span_end: span.1, nodes })
    }

    /// X and U at tau in float64; OutsideSpan beyond the sampled span.
    pub fn eval(&self, tau: f64) -> Result<([f64; 4], [f64; 4]), EvalError> {
        if !tau.is_finite() {
            return Err(EvalError::NotFinite);
        }
        let n = self.nodes.len() - 1;
        let end = self.tau0 + self.h * n as f64;
        if !(tau >= self.tau0 && tau <= end.max(self.span_end)) {
            return Err(EvalError::OutsideSpan);
        }
        // rounding may put the span's own end a hair beyond the last node
        let s = ((tau - self.tau0) / self.h).clamp(0.0, n as f64);
        let j = (s.floor() as usize).min(n - 1);
        let t = s - j as f64;
        let (p, q) = (&self.nodes[j], &self.nodes[j + 1]);
        // Hermite basis on [0, 1] and its derivative (divided by h for U)
        let t2 = t * t;
        let t3 = t2 * t;
        let (h00, h10, h01, h11) = (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t, -2.0 * t3 + 3.0 * t2, t3 - t2);
        let (d00, d10, d01, d11) =
            (6.0 * t2 - 6.0 * t, 3.0 * t2 - 4.0 * t + 1.0, -6.0 * t2 + 6.0 * t, 3.0 * t2 - 2.0 * t);
        let mut x = [0.0; 4];
        let mut u = [0.0; 4];
        for k in 0..4 {
            let (x0, x1, m0, m1) = (p[k], q[k], p[4 + k] * self.h, q[4 + k] * self.h);
            x[k] = h00 * x0 + h10 * m0 + h01 * x1 + h11 * m1;
            u[k] = (d00 * x0 + d10 * m0 + d01 * x1 + d11 * m1) / self.h;
        }
        Ok((x, u))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::worldline::nominal::{Constellation, NominalWorldLine};
    use crate::worldline::WorldLine;

    #[test]
    fn guess_table_matches_the_analytic_nominal_line_within_its_interpolation_bound() {
        // oracle: the nominal circle's own float64 formulas; bound R (w h)^4 / 384 ~ 3e-4 m
        let line = NominalWorldLine::new(Constellation::Galileo.orbit(2, false).unwrap());
        let span = (0.0, 1.5e14);
        let g = GuessTable::build(span, |tau| line.event(crate::dd::DD::from_f64(tau))).unwrap();
        let mut tau = 0.0;
        while tau <= span.1 {
            let (x, u) = g.eval(tau).unwrap();
            let (xe, ue) = line.event_f64(tau).unwrap();
            for k in 0..4 {
                assert!((x[k] - xe[k]).abs() < 1e-3 + 4.0 * f64::EPSILON * xe[k].abs(), "x[{k}] at {tau}");
                // U: the float64 rounding of t (~ulp(t) ~ 8e-3 m) over h, times the
                // basis derivative (<= 1.5): ~1e-12 at t ~ 1e14 m
                assert!((u[k] - ue[k]).abs() < 1e-11, "u[{k}] at {tau}: {} vs {}", u[k], ue[k]);
            }
            tau += 0.37 * GUESS_STEP_M;
        }
        assert!(g.eval(span.1).is_ok() && g.eval(span.0).is_ok());
        assert_eq!(g.eval(span.1 * (1.0 + 1e-12)).unwrap_err(), EvalError::OutsideSpan);
        assert_eq!(g.eval(-1.0).unwrap_err(), EvalError::OutsideSpan);
        assert_eq!(g.eval(f64::NAN).unwrap_err(), EvalError::NotFinite);
    }
}
