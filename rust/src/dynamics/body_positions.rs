//! Body positions only, re-expressed from the bodies' dense output for fast
//! evaluation inside every satellite stage.
//!
//! The engine's interpolant on each accepted step is a polynomial of degree
//! 9 in theta = (t - t_i)/h. Sampling its position components at 9 nodes in
//! (0, 1] and solving for the 9 coefficients of theta^1..theta^9 (the
//! constant term is the stored step state, exact) reproduces that polynomial
//! up to rounding, and evaluation then touches only the 3 position
//! components of each body instead of all 6: half the work of the full
//! dense output, which dominated the satellite right-hand side.

use crate::dd::DD;
use crate::rk::lincomb::poly_eval;
use crate::rk::step_containing;
use crate::rk::Solution;

const DEG: usize = 9;

/// Chebyshev-like nodes in (0, 1] and the inverse of V[j][k] = node_j^(k+1).
fn nodes_and_inverse() -> ([DD; DEG], [[DD; DEG]; DEG]) {
    let mut nodes = [DD::ZERO; DEG];
    for (j, n) in nodes.iter_mut().enumerate() {
        // Chebyshev points of the second kind mapped to (0, 1], 0 excluded
        let ang = DD::PI * ((j + 1) as f64) / (DEG as f64);
        *n = (DD::ONE - ang.cos()).mul_pow2(0.5);
    }
    // Gauss-Jordan with partial pivoting on [V | I], in double-double
    let mut a = [[DD::ZERO; 2 * DEG]; DEG];
    for (j, row) in a.iter_mut().enumerate() {
        let mut p = nodes[j];
        for v in row.iter_mut().take(DEG) {
            *v = p;
            p *= nodes[j];
        }
        row[DEG + j] = DD::ONE;
    }
    for col in 0..DEG {
        let piv = (col..DEG).max_by(|&r, &s| a[r][col].abs().partial_cmp(&a[s][col].abs()).unwrap()).unwrap();
        a.swap(col, piv);
        let inv = DD::ONE / a[col][col];
        for v in a[col].iter_mut() {
            *v *= inv;
        }
        let pivot_row = a[col];
        for (r, row) in a.iter_mut().enumerate() {
            let f = row[col];
            if r != col && f.hi != 0.0 {
                for (v, p) in row.iter_mut().zip(pivot_row.iter()) {
                    *v -= f * *p;
                }
            }
        }
    }
    let mut inv = [[DD::ZERO; DEG]; DEG];
    for k in 0..DEG {
        for j in 0..DEG {
            inv[k][j] = a[k][DEG + j];
        }
    }
    (nodes, inv)
}

/// Positions of `n` bodies (state layout 6 per body) per accepted step.
pub struct PositionTable {
    n: usize,
    times: Vec<DD>,
    /// Per step: 3n start positions, then DEG * 3n coefficients (power-major).
    data: Vec<DD>,
}

impl PositionTable {
    pub fn build(sol: &Solution, n: usize) -> PositionTable {
        let (nodes, inv) = nodes_and_inverse();
        let m = 3 * n;
        let steps = sol.steps();
        let times: Vec<DD> = (0..=steps).map(|i| sol.step_time(i)).collect();
        let mut data = Vec::with_capacity(steps * (DEG + 1) * m);
        let mut full = vec![DD::ZERO; 6 * n];
        let mut samples = vec![DD::ZERO; DEG * m];
        for i in 0..steps {
            let y0 = sol.step_state(i);
            let h = times[i + 1] - times[i];
            for (j, &th) in nodes.iter().enumerate() {
                // node 1.0 is the step end, returned exactly by the engine
                let t = if j == DEG - 1 { times[i + 1] } else { times[i] + h * th };
                sol.eval_into(t, &mut full).expect("node inside the bodies' span");
                for b in 0..n {
                    for k in 0..3 {
                        samples[j * m + 3 * b + k] = full[6 * b + k] - y0[6 * b + k];
                    }
                }
            }
            for b in 0..n {
                for k in 0..3 {
                    data.push(y0[6 * b + k]);
                }
            }
            for row in inv.iter() {
                for c in 0..m {
                    let mut acc = DD::ZERO;
                    for j in 0..DEG {
                        acc += row[j] * samples[j * m + c];
                    }
                    data.push(acc);
                }
            }
        }
        PositionTable { n, times, data }
    }

    /// Index of the step whose closed interval holds t (the last step for
    /// its end time), None outside the span: the same step `eval_into` uses.
    pub fn step_of(&self, t: DD) -> Option<usize> {
        step_containing(&self.times, t)
    }

    /// The first out.len() (<= 3n) position components at t (x, y, z per
    /// body, so 3 = the Earth alone); false outside the span. Each component
    /// is its own Horner chain: a prefix has the same bits as the full call.
    pub fn eval_into(&self, t: DD, out: &mut [DD]) -> bool {
        let Some(i) = self.step_of(t) else { return false };
        let theta = (t - self.times[i]) / (self.times[i + 1] - self.times[i]);
        let m = 3 * self.n;
        let k = out.len().min(m);
        let d = &self.data[i * (DEG + 1) * m..(i + 1) * (DEG + 1) * m];
        // start positions + sum_k d_k theta^k, components interleaved
        poly_eval(&d[..k], &d[m..], m, theta, DEG, &mut out[..k]);
        true
    }

    /// The 3n velocity components dx/dt at t in float64, the derivative of
    /// the same polynomials (1/h) sum_k k d_k theta^(k-1) from the leading
    /// parts of their coefficients (~1e-15 relative); false outside the span.
    /// For terms whose own size is far below the double-double level (the
    /// GCRS metric's d_T W, ~1e-8 of its neighbours).
    pub fn velocities_f64(&self, t: DD, out: &mut [f64]) -> bool {
        let Some(i) = self.step_of(t) else { return false };
        let h = (self.times[i + 1] - self.times[i]).to_f64();
        let theta = ((t - self.times[i]).to_f64()) / h;
        let m = 3 * self.n;
        let d = &self.data[i * (DEG + 1) * m + m..(i + 1) * (DEG + 1) * m];
        for (c, o) in out.iter_mut().enumerate().take(m) {
            let mut acc = 0.0;
            for k in (0..DEG).rev() {
                acc = acc * theta + (k as f64 + 1.0) * d[k * m + c].hi;
            }
            *o = acc / h;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_vandermonde_times_vandermonde_is_identity() {
        let (nodes, inv) = nodes_and_inverse();
        for (r, inv_r) in inv.iter().enumerate() {
            for c in 0..DEG {
                let mut acc = DD::ZERO;
                for j in 0..DEG {
                    acc += inv_r[j] * nodes[j].powi(c as i32 + 1);
                }
                let expect = if r == c { 1.0 } else { 0.0 };
                // conditioning ~1e4 on 1e-32 rounding
                assert!((acc - expect).hi.abs() < 1e-26, "({r},{c}): {}", acc.hi);
            }
        }
    }
}
