//! The geocentric radius R(tau) = |x_sat - x_E| of a perturbed world line,
//! its extrema over the integrated span, refined on the dense output.
//!
//! Extrema are roots of f(tau) = X.U (spatial parts; f = R dR/dtau). f is
//! sampled at every accepted step, split `per_step` ways; each sign
//! change is refined by the Illinois variant of regula falsi in double-double
//! until the bracket stops shrinking. The span's end points are candidates
//! too, so R_max and R_min are the global extrema over [0, tau_end].

use crate::dd::DD;
use crate::worldline::perturbed::PerturbedWorldLine;
use crate::worldline::{EvalError, WorldLine};

#[derive(Clone, Copy, Debug)]
pub struct RadiusExtrema {
    pub r_max_m: DD,
    pub tau_r_max_m: DD,
    pub r_min_m: DD,
    pub tau_r_min_m: DD,
}

/// Samples per accepted step used to bracket the extrema. One (the step
/// end points) suffices: R oscillates twice per orbit while the integrator
/// takes ~220 steps per orbit, so no step holds two extrema; 4 gave the
/// same extrema on every case and radius of the paper.
pub const DEFAULT_PER_STEP: usize = 1;

fn rate(line: &PerturbedWorldLine, tau: DD) -> Result<DD, EvalError> {
    line.radius_and_rate(tau).map(|(_, f)| f)
}

/// Root of f in [a, b] with f(a) f(b) < 0, by Illinois regula falsi.
fn refine_root(line: &PerturbedWorldLine, mut a: DD, mut fa: DD, mut b: DD, mut fb: DD) -> Result<DD, EvalError> {
    let mut side = 0i8;
    for _ in 0..200 {
        let width = b - a;
        if width.hi.abs() <= 4e-32 * b.hi.abs().max(a.hi.abs()) {
            break;
        }
        let mut c = a + width * (fa / (fa - fb));
        if !(c > a && c < b) {
            c = a + width.mul_pow2(0.5);
        }
        let fc = rate(line, c)?;
        if fc.hi == 0.0 {
            return Ok(c);
        }
        if (fc.hi > 0.0) == (fb.hi > 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa = fa.mul_pow2(0.5);
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb = fb.mul_pow2(0.5);
            }
            side = 1;
        }
    }
    Ok(if fa.abs() < fb.abs() { a } else { b })
}

/// The bracketing grid: accepted step times, each step split `per_step` ways.
pub fn sample_grid(line: &PerturbedWorldLine, per_step: usize) -> Vec<DD> {
    let (t0, t1) = line.span();
    let mut knots: Vec<DD> = line.step_times();
    let mut times = Vec::with_capacity(knots.len() * per_step.max(1) + 2);
    if knots.first().map_or(true, |t| *t > t0) {
        knots.insert(0, t0);
    }
    if knots.last().map_or(true, |t| *t < t1) {
        knots.push(t1);
    }
    for w in knots.windows(2) {
        let h = w[1] - w[0];
        for j in 0..per_step.max(1) {
            times.push(w[0] + h * (j as f64 / per_step.max(1) as f64));
        }
    }
    times.push(t1);
    times
}

/// Global maximum and minimum of R over the span.
pub fn radius_extrema(line: &PerturbedWorldLine, per_step: usize) -> Result<RadiusExtrema, EvalError> {
    let grid = sample_grid(line, per_step);
    let f: Vec<DD> = grid.iter().map(|&t| rate(line, t)).collect::<Result<_, _>>()?;
    let mut candidates = vec![grid[0], *grid.last().unwrap()];
    for i in 0..grid.len() - 1 {
        if f[i].hi == 0.0 {
            candidates.push(grid[i]);
        } else if (f[i].hi > 0.0) != (f[i + 1].hi > 0.0) && f[i + 1].hi != 0.0 {
            candidates.push(refine_root(line, grid[i], f[i], grid[i + 1], f[i + 1])?);
        }
    }
    let mut best = RadiusExtrema {
        r_max_m: DD::from_f64(f64::NEG_INFINITY),
        tau_r_max_m: DD::ZERO,
        r_min_m: DD::from_f64(f64::INFINITY),
        tau_r_min_m: DD::ZERO,
    };
    for tau in candidates {
        let (r, _) = line.radius_and_rate(tau)?;
        if r > best.r_max_m {
            best.r_max_m = r;
            best.tau_r_max_m = tau;
        }
        if r < best.r_min_m {
            best.r_min_m = r;
            best.tau_r_min_m = tau;
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::bodies::BodiesSolution;
    use crate::dynamics::geodesic::Case;
    use crate::worldline::nominal::Constellation;
    use crate::worldline::perturbed::{bodies_t_end_m, integrate_satellite};
    use std::sync::Arc;

    /// Earth only, started on the nominal (Schwarzschild) circle: in the
    /// linearised isotropic metric the circular proper-time speed is
    /// v_c^2 = M / [(1-phi)((1+phi)R - M) - M(1+phi)], the start speed
    /// gamma Omega R exceeds it by eps ~ M/2R, so R_max - R_min = 4 eps R
    /// (Kepler ellipse, perigee at the start) ~ 8.9 mm for Galileo.
    #[test]
    fn earth_only_swing_matches_linearised_circular_orbit_oracle() {
        let orbit = Constellation::Galileo.orbit(1, false).unwrap();
        let bodies = Arc::new(BodiesSolution::integrate(&[], bodies_t_end_m(&[orbit], 2.0), 1e-22).unwrap());
        let run = integrate_satellite(
            bodies,
            crate::dynamics::Metric::Paper,
            crate::worldline::perturbed::Integrator::Direct,
            Case::parse("earth").unwrap(),
            &orbit,
            2.0,
            1e-22,
        )
        .unwrap();
        let e = radius_extrema(&run.line, DEFAULT_PER_STEP).unwrap();
        let m = crate::dynamics::bodies::Body::Earth.gm_m();
        let r = orbit.radius_m;
        let phi = m * 2.0 / r;
        let one = DD::ONE;
        let v_c2 = m / ((one - phi) * ((one + phi) * r - m) - m * (one + phi));
        let v_02 = (m / r) / (one - m * 3.0 / r);
        let swing = ((v_02 / v_c2).sqrt() - one) * r * 4.0;
        let got = e.r_max_m - e.r_min_m;
        // budget 1e-9 m: integration (1e-10 m) + the oracle's O(eps, M/R) ~ 1e-10 relative
        assert!((got - swing).hi.abs() < 1e-9, "swing {} m vs oracle {} m", got.hi, swing.hi);
        assert!((e.r_min_m - r).hi.abs() < 1e-9);
        // evaluation outside the span is an error, not an extrapolation
        let end = run.line.span().1;
        assert_eq!(run.line.event(end * 1.0001).unwrap_err(), EvalError::OutsideSpan);
        assert_eq!(run.line.event(DD::from_f64(-1.0)).unwrap_err(), EvalError::OutsideSpan);
    }
}
