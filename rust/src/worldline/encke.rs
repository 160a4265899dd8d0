//! Perturbed world lines by the Encke formulation: the nominal circle
//! (double-double, analytic) plus the deviation of `dynamics::encke`,
//! integrated with float64 stages and a double-double state
//! (`rk::mixed`). Geocentric by construction:
//!
//!   X(tau) = X_n(tau) + dX(tau),  U(tau) = U_n(tau) + dU(tau),
//!   t = gamma tau + dt,  u0 = gamma + du0,
//!
//! each sum formed in double-double at evaluation (the deviation's dense
//! output is the step's double-double state plus a float64 polynomial).
//! Limited to the paper's metric. Error budget and measurements:
//! docs/design.md, "Encke integration".

use crate::dd::DD;
use crate::dynamics::bodies::BodiesSolution;
use crate::dynamics::encke::EnckeGeodesic;
use crate::dynamics::geodesic::{Case, Geodesic};
use crate::rk::mixed::{integrate_mixed, MixedOptions, MixedSolution};
use crate::rk::{RkError, RkStats};
use crate::spacetime::Vec4;
use crate::worldline::nominal::NominalWorldLine;

/// First trial step, as a fraction of the nominal period (the controller
/// settles within a step or two; ~100 steps per period are taken).
const H_INIT_PERIODS: f64 = 1e-2;

/// A satellite's world line as nominal circle plus integrated deviation.
pub struct EnckeTrajectory {
    nominal: NominalWorldLine,
    dev: MixedSolution<8>,
}

/// What `integrate` measured.
pub struct EnckeRun {
    pub traj: EnckeTrajectory,
    /// u0 at tau = 0 (from g(u,u) = -1 with the full phi).
    pub u0: DD,
    pub stats: RkStats,
}

/// Integrates the deviation over [0, tau_end] from the nominal state at
/// tau = 0 with u0 from the constraint (the start of the direct
/// integration: dX = dU = dt = 0, du0 = u0 - gamma).
pub fn integrate(
    bodies: &BodiesSolution,
    case: Case,
    nominal: NominalWorldLine,
    tau_end: DD,
    rtol: f64,
) -> Result<EnckeRun, RkError> {
    let (x0, u_nom) = nominal.eval(DD::ZERO);
    let geo = Geodesic::new(bodies, case);
    let u0 = geo.solve_u0(DD::ZERO, &x0[1..4], &u_nom[1..4]).ok_or(RkError::NonFinite { t: 0.0 })?;
    let mut y0 = [DD::ZERO; 8];
    y0[4] = u0 - nominal.gamma;
    let sys = EnckeGeodesic::new(bodies, nominal, case.j2);
    let opts = MixedOptions { rtol, atol: 0.0, h_init: nominal.period_tau_m() * H_INIT_PERIODS, max_steps: 1_000_000 };
    let dev = integrate_mixed(&sys, DD::ZERO, &y0, tau_end, &opts)?;
    let stats = dev.stats;
    Ok(EnckeRun { traj: EnckeTrajectory { nominal, dev }, u0, stats })
}

impl EnckeTrajectory {
    /// The nominal circle and the deviation's solution (`worldline::state`).
    pub(crate) fn parts(&self) -> (&NominalWorldLine, &MixedSolution<8>) {
        (&self.nominal, &self.dev)
    }

    /// The trajectory of `parts` again.
    pub(crate) fn from_parts(nominal: NominalWorldLine, dev: MixedSolution<8>) -> EnckeTrajectory {
        EnckeTrajectory { nominal, dev }
    }

    pub fn span(&self) -> (DD, DD) {
        let t = self.dev.step_times();
        (t[0], t[t.len() - 1])
    }

    /// The accepted step end points (tau = 0 first).
    pub fn step_times(&self) -> &[DD] {
        self.dev.step_times()
    }

    /// Geocentric X(tau), U(tau) (tau inside the span).
    pub fn event(&self, tau: DD) -> Result<(Vec4, Vec4), RkError> {
        let d = self.dev.eval(tau)?;
        let (mut x, mut u) = self.nominal.eval(tau);
        x[0] += d[0];
        u[0] += d[4];
        for k in 0..3 {
            x[1 + k] += d[1 + k];
            u[1 + k] += d[5 + k];
        }
        Ok((x, u))
    }

    /// Geocentric X(tau) alone.
    pub fn position(&self, tau: DD) -> Result<Vec4, RkError> {
        use crate::worldline::WorldLine;
        let d = self.dev.eval(tau)?;
        let mut x = self.nominal.position(tau).map_err(|_| RkError::NonFinite { t: tau.hi })?;
        for k in 0..4 {
            x[k] += d[k];
        }
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::bodies::{state_from_si, Body};
    use crate::dynamics::Metric;
    use crate::worldline::nominal::Constellation;
    use crate::worldline::perturbed::{bodies_t_end_m, integrate_satellite, Integrator};
    use crate::worldline::WorldLine;
    use std::sync::Arc;

    /// Oracle: the direct double-double integration of the full state at
    /// rtol 1e-20 (~2e-13 m from heyoka real128 on the paper's cases).
    /// Galileo 1, case all with a Moon and a Sun (rounded DE421-like states),
    /// two periods, Encke at rtol 1e-17: geocentric positions within 1e-10 m
    /// at the end and at 97 dense-output points (measured ~2e-11 m), the
    /// four-velocity within 1e-22, the time coordinate within 1e-10 m, and
    /// the barycentric raw state within the same budgets.
    #[test]
    fn encke_world_line_matches_the_direct_integration() {
        let orbit = Constellation::Galileo.orbit(1, false).unwrap();
        let moon = state_from_si([3.56e8, -1.66e8, -9.5e7], [436.6, 817.3, 276.7]);
        let sun = state_from_si([-2.2e10, -1.3e11, -5.8e10], [2.9e4, -4.5e3, -1.9e3]);
        let t_end = bodies_t_end_m(&[orbit], 2.0);
        let bodies =
            Arc::new(BodiesSolution::integrate(&[(Body::Moon, moon), (Body::Sun, sun)], t_end, 1e-20).unwrap());
        let case = Case::parse("all").unwrap();
        let run =
            |integ, rtol| integrate_satellite(bodies.clone(), Metric::Paper, integ, case, &orbit, 2.0, rtol).unwrap();
        let (direct, encke) = (run(Integrator::Direct, 1e-20), run(Integrator::Encke, 1e-17));
        assert_eq!(direct.u0_minus_gamma, encke.u0_minus_gamma);
        let end = encke.line.span().1;
        assert_eq!(end, direct.line.span().1);
        let mut worst = [0.0f64; 3];
        for i in 0..=97 {
            let tau = if i == 97 { end } else { end * ((i as f64 + 0.31) / 97.0) };
            let ((xd, ud), (xe, ue)) = (direct.line.event(tau).unwrap(), encke.line.event(tau).unwrap());
            let dx = ((1..4).map(|k| ((xe[k] - xd[k]).hi).powi(2)).sum::<f64>()).sqrt();
            worst[0] = worst[0].max(dx);
            worst[1] = worst[1].max((xe[0] - xd[0]).abs().hi);
            for k in 0..4 {
                worst[2] = worst[2].max((ue[k] - ud[k]).abs().hi);
            }
            let (rd, re) = (direct.line.raw_state(tau).unwrap(), encke.line.raw_state(tau).unwrap());
            for k in 1..4 {
                assert!((rd[k] - re[k]).abs().hi < 1e-10, "raw x[{k}] at {}", tau.hi);
                assert!((rd[4 + k] - re[4 + k]).abs().hi < 1e-22, "raw u[{k}] at {}", tau.hi);
            }
            let p = encke.line.position(tau).unwrap();
            assert_eq!(p[1..], xe[1..], "position is the event's X");
        }
        assert!(worst[0] < 1e-10 && worst[1] < 1e-10 && worst[2] < 1e-22, "worst |dX| t |dU|: {worst:?}");
        // the constraint drift (the Sun's, ~1e-11) is the model's: both see it
        let (cd, ce) = (direct.max_abs_constraint, encke.max_abs_constraint);
        assert!((cd - ce).abs() < 1e-3 * cd, "constraint {ce:e} vs {cd:e}");
        assert!(encke.line.event(end * 1.001).is_err());
    }
}
