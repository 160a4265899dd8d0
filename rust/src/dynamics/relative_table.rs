//! The Moon and the Sun seen from the Earth, rho_B(t) = x_B(t) - x_E(t), and
//! the Earth's velocity v_E(t), in float64: the bodies' dense output
//! re-expressed for the float64 right-hand side of the Encke deviation
//! (`dynamics::encke`), which needs nothing else from the bodies.
//!
//! Per step of the bodies' integration the table holds the engine's own
//! interpolant, y_i + sum_k d_k theta^k with theta = (t - t_i)/h, for these
//! components: the coefficients differenced (Moon minus Earth) in
//! double-double and rounded once, the step state as a float64 pair (high,
//! low) so that the base of rho_B carries no rounding (~1e-16 of 3.8e8 m
//! would be a 4e-8 m Moon offset held for a whole step). Evaluation rounds
//! only the change over the step (~1e-16 of it).

use crate::dd::DD;
use crate::rk::verner98_tableau::DEGREE;
use crate::rk::Solution;

/// Bodies besides the Earth (Moon, Sun).
pub const MAX_OTHERS: usize = 2;

/// rho_B for each other body and v_E, float64, over the bodies' span.
pub struct RelativeTable {
    n_others: usize,
    /// Step boundaries (the high parts of the engine's step times).
    times: Vec<f64>,
    /// Per step, W = 3 n_others + 3 values per row: the state's high parts,
    /// its low parts, then the coefficients of theta^1..theta^DEGREE.
    data: Vec<f64>,
}

impl RelativeTable {
    /// From the bodies' dense solution (6 values per body, Earth first).
    pub fn build(sol: &Solution, n_bodies: usize) -> Option<RelativeTable> {
        if !sol.has_dense_output() || !(2..=MAX_OTHERS + 1).contains(&n_bodies) {
            return None;
        }
        let n_others = n_bodies - 1;
        let w = 3 * n_others + 3;
        let dim = sol.dim();
        let steps = sol.steps();
        let times = (0..=steps).map(|i| sol.step_time(i).hi).collect();
        let mut data = Vec::with_capacity(steps * (DEGREE + 2) * w);
        // component c of the table from a state-like row (6 per body)
        let pick = |row: &[DD], c: usize| -> DD {
            if c < 3 * n_others {
                let (b, k) = (1 + c / 3, c % 3);
                row[6 * b + k] - row[k]
            } else {
                row[3 + c - 3 * n_others]
            }
        };
        for i in 0..steps {
            let y = sol.step_state(i);
            let base: Vec<DD> = (0..w).map(|c| pick(y, c)).collect();
            data.extend(base.iter().map(|v| v.hi));
            data.extend(base.iter().map(|v| v.lo));
            let d = sol.step_coeffs(i);
            for k in 0..DEGREE {
                let row = &d[k * dim..(k + 1) * dim];
                data.extend((0..w).map(|c| pick(row, c).hi));
            }
        }
        Some(RelativeTable { n_others, times, data })
    }

    /// Number of bodies besides the Earth.
    pub fn n_others(&self) -> usize {
        self.n_others
    }

    /// rho_B (B = 0.. n_others - 1, in the bodies' order after the Earth)
    /// and v_E at coordinate time t (metres); false outside the span.
    pub fn eval(&self, t: f64, rho: &mut [[f64; 3]; MAX_OTHERS], v_earth: &mut [f64; 3]) -> bool {
        let n = self.times.len() - 1;
        if !(t >= self.times[0] && t <= self.times[n]) {
            return false;
        }
        let i = (self.times.partition_point(|&x| x <= t) - 1).min(n - 1);
        let theta = (t - self.times[i]) / (self.times[i + 1] - self.times[i]);
        let w = 3 * self.n_others + 3;
        let d = &self.data[i * (DEGREE + 2) * w..(i + 1) * (DEGREE + 2) * w];
        let mut p = [0.0f64; 3 * MAX_OTHERS + 3];
        for k in (0..DEGREE).rev() {
            let row = &d[(2 + k) * w..(3 + k) * w];
            for c in 0..w {
                p[c] = (p[c] + row[c]) * theta;
            }
        }
        for c in 0..w {
            let v = d[c] + (d[w + c] + p[c]);
            if c < 3 * self.n_others {
                rho[c / 3][c % 3] = v;
            } else {
                v_earth[c - 3 * self.n_others] = v;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::bodies::{state_from_si, BodiesSolution, Body};

    /// Oracle: the bodies' double-double dense output (Moon - Earth, Sun -
    /// Earth, the Earth's velocity). Budget: 4 ulp of |rho| for the
    /// positions (3.8e8 m: 2e-7 m; the Sun's 1.5e11 m: 1e-4 m), 1e-20 for
    /// v/c; measured within ~1 ulp.
    #[test]
    fn float64_table_matches_the_double_double_dense_output() {
        let moon = state_from_si([3.56e8, -1.66e8, -9.5e7], [436.6, 817.3, 276.7]);
        let sun = state_from_si([-2.2e10, -1.3e11, -5.8e10], [2.9e4, -4.5e3, -1.9e3]);
        let t_end = DD::from_f64(3.1e13);
        let b = BodiesSolution::integrate(&[(Body::Moon, moon), (Body::Sun, sun)], t_end, 1e-18).unwrap();
        let tab = b.relative_f64().expect("Moon and Sun");
        assert_eq!(tab.n_others(), 2);
        let (mut rho, mut ve) = ([[0.0; 3]; MAX_OTHERS], [0.0; 3]);
        for i in 0..=211 {
            let t = 3.1e13 * (i as f64 / 211.0);
            assert!(tab.eval(t, &mut rho, &mut ve));
            let s = b.state(DD::from_f64(t)).unwrap();
            for (body, r) in rho.iter().enumerate() {
                for k in 0..3 {
                    let exact = s[6 * (body + 1) + k] - s[k];
                    let tol = 4.0 * f64::EPSILON * exact.hi.abs().max(1e8);
                    assert!((exact - r[k]).hi.abs() <= tol, "t {t} body {body} comp {k}: {:e}", (exact - r[k]).hi);
                }
            }
            for k in 0..3 {
                assert!((s[3 + k] - ve[k]).hi.abs() < 1e-20, "v_E[{k}] at t {t}");
            }
        }
        assert!(!tab.eval(3.2e13, &mut rho, &mut ve));
        assert!(!tab.eval(f64::NAN, &mut rho, &mut ve));
    }
}
