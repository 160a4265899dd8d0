//! Perturbed satellite world lines: the geodesic of `dynamics::geodesic`
//! (or, in geocentric coordinates where x_E = 0, of `dynamics::gcrs`)
//! started on the nominal world line at tau = 0, integrated in proper time
//! against the shared bodies' dense output, and seen from the moving Earth:
//!
//!   X_A(tau) = (t(tau), x_sat(tau) - x_E(t(tau))),
//!   U_A(tau) = dX_A/dtau = (u0, u^i - v_E^i u0).
//!
//! Two integrators (`Integrator`): the direct double-double integration of
//! the full state (the default), or, in the paper's metric, the Encke
//! deviation from the nominal circle with float64 stages (`encke`), which
//! is geocentric already.

use crate::constants::R_EARTH_M;
use crate::dd::DD;
use crate::dynamics::bodies::{BodiesSolution, Body};
use crate::dynamics::gcrs::GcrsGeodesic;
use crate::dynamics::geodesic::{Case, Geodesic};
use crate::dynamics::Metric;
use crate::rk::{integrate, RkError, RkOptions, RkStats, Solution};
use crate::spacetime::Vec4;
use crate::worldline::encke::{self, EnckeTrajectory};
use crate::worldline::guess_table::GuessTable;
use crate::worldline::nominal::{CircularOrbit, NominalWorldLine};
use crate::worldline::positions_table::{Chain, SatPositions};
use crate::worldline::{check_span, EvalError, Stored, WorldLine};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

/// Valid relative tolerances of the satellite integration (the engine's).
pub use crate::rk::{RTOL_MAX, RTOL_MIN};
/// Valid number of nominal periods.
pub const PERIODS_MAX: f64 = 100.0;
/// The bodies are propagated this far beyond the nominal gamma tau_end
/// (relative): u0 exceeds gamma by at most ~1e-8 here.
pub const BODIES_SPAN_MARGIN: f64 = 1e-3;

/// How a satellite's geodesic is integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// The full state in double-double (Verner 9(8), `rk`): the default.
    Direct,
    /// The deviation from the nominal circle, float64 stages and a
    /// double-double state (`encke`); the paper's metric only.
    Encke,
}

/// The integrators, by name.
pub const INTEGRATOR_NAMES: [&str; 2] = ["direct", "encke"];

impl Integrator {
    pub fn parse(name: &str) -> Option<Integrator> {
        match name {
            "direct" => Some(Integrator::Direct),
            "encke" => Some(Integrator::Encke),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Integrator::Direct => "direct",
            Integrator::Encke => "encke",
        }
    }
}

/// Why a satellite could not be integrated (whole-call problems).
#[derive(Clone, Debug, PartialEq)]
pub enum OrbitError {
    /// The Encke integrator with a metric other than the paper's.
    EnckeNeedsPaperMetric(&'static str),
    BadRadius(f64),
    BadPeriods(f64),
    BadRtol(f64),
    /// The bodies do not cover the needed coordinate time (metres).
    BodiesTooShort {
        need_t_m: f64,
        have_t_m: f64,
    },
    Integration(RkError),
    /// A body beyond the Moon and the Sun with the paper's metric.
    PaperBody(String),
}

impl std::fmt::Display for OrbitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OrbitError::EnckeNeedsPaperMetric(m) => write!(
                f,
                "integrator 'encke' with metric '{m}' invalid: the Encke integrator is available with metric 'paper' only"
            ),
            OrbitError::BadRadius(r) => {
                write!(f, "orbit radius {r} m invalid: valid finite radius > R_earth = {R_EARTH_M} m")
            }
            OrbitError::BadPeriods(p) => write!(f, "periods {p} invalid: valid 0 < periods <= {PERIODS_MAX}"),
            OrbitError::BadRtol(r) => write!(f, "rtol {r:e} invalid: valid {RTOL_MIN:e} <= rtol <= {RTOL_MAX:e}"),
            OrbitError::BodiesTooShort { need_t_m, have_t_m } => {
                write!(f, "bodies integrated to t = {have_t_m:e} m but the satellite needs t = {need_t_m:e} m")
            }
            OrbitError::Integration(e) => write!(f, "integration failed: {e}"),
            OrbitError::PaperBody(b) => {
                write!(f, "body '{b}' enters the GCRS metric only: valid with metric 'paper' the case's Moon and Sun")
            }
        }
    }
}

pub fn check_rtol(rtol: f64) -> Result<(), OrbitError> {
    if !(RTOL_MIN..=RTOL_MAX).contains(&rtol) {
        return Err(OrbitError::BadRtol(rtol));
    }
    Ok(())
}

pub fn check_orbit(orbit: &CircularOrbit, periods: f64) -> Result<(), OrbitError> {
    let r = orbit.radius_m.to_f64();
    if !r.is_finite() || r <= R_EARTH_M {
        return Err(OrbitError::BadRadius(r));
    }
    if !periods.is_finite() || periods <= 0.0 || periods > PERIODS_MAX {
        return Err(OrbitError::BadPeriods(periods));
    }
    Ok(())
}

/// Proper-time span end tau_end = periods 2 pi / (Omega gamma), metres.
pub fn tau_end_m(orbit: &CircularOrbit, periods: f64) -> DD {
    NominalWorldLine::new(*orbit).period_tau_m() * periods
}

/// Coordinate time (m) the bodies must cover for these orbits.
pub fn bodies_t_end_m(orbits: &[CircularOrbit], periods: f64) -> DD {
    let mut t = DD::ZERO;
    for o in orbits {
        let wl = NominalWorldLine::new(*o);
        t = t.max(wl.gamma * tau_end_m(o, periods));
    }
    t * (1.0 + BODIES_SPAN_MARGIN)
}

/// A satellite's integrated trajectory.
pub(crate) enum Trajectory {
    /// The full state (t, x, y, z, u0, u1, u2, u3) with its dense output,
    /// in the frame where the Earth started at rest at the origin (paper)
    /// or geocentric (GCRS).
    Direct(Solution),
    /// Geocentric: the nominal circle plus the integrated deviation.
    Encke(Box<EnckeTrajectory>),
}

/// An integrated satellite: its own dense output plus the shared bodies.
pub struct PerturbedWorldLine {
    traj: Trajectory,
    bodies: Arc<BodiesSolution>,
    /// float64 first guesses for XT (None only if sampling failed); this
    /// and `positions` are built on first use, so an orbit run that never
    /// positions does not pay for them.
    guess: OnceLock<Option<GuessTable>>,
    /// The satellite's (t, x, y, z) alone, for `position`.
    positions: OnceLock<Option<SatPositions>>,
}

impl PerturbedWorldLine {
    /// The world line of an integrated satellite (its tables are built on first use).
    pub(crate) fn new(traj: Trajectory, bodies: Arc<BodiesSolution>) -> PerturbedWorldLine {
        PerturbedWorldLine { traj, bodies, guess: OnceLock::new(), positions: OnceLock::new() }
    }

    /// Gives a line read back (no table built yet) the tables its state
    /// holds (None: built on first use), checked by the reader.
    pub(crate) fn set_tables(&self, guess: Option<Option<GuessTable>>, positions: Option<Option<SatPositions>>) {
        if let Some(g) = guess {
            let _ = self.guess.set(g);
        }
        if let Some(p) = positions {
            let _ = self.positions.set(p);
        }
    }

    /// The proper-time span as the guess table samples it (float64).
    pub(crate) fn guess_span(&self) -> (f64, f64) {
        let (a, b) = self.span();
        (a.to_f64(), b.to_f64())
    }

    /// The tables built so far (None: not yet), for `state`.
    pub(crate) fn tables(&self) -> (Option<&Option<GuessTable>>, Option<&Option<SatPositions>>) {
        (self.guess.get(), self.positions.get())
    }

    /// The float64 guess table (XT's opening), built on first use.
    fn guess(&self) -> Option<&GuessTable> {
        self.guess
            .get_or_init(|| {
                let (a, b) = self.span();
                GuessTable::build(self.guess_span(), |tau| {
                    // the nodes' f64 times, clamped into the exact span
                    self.event(DD::from_f64(tau).max(a).min(b))
                })
            })
            .as_ref()
    }

    /// The positions-only table (TX) of a direct integration, built on
    /// first use (None for an Encke trajectory, whose positions are the
    /// circle's plus the deviation's).
    pub(crate) fn positions(&self) -> Option<&SatPositions> {
        let Trajectory::Direct(sat) = &self.traj else { return None };
        self.positions
            .get_or_init(|| {
                let bodies = &self.bodies;
                let earth = |t: DD| Some((bodies.earth_position(t)?, bodies.earth_piece(t)?));
                SatPositions::build(sat, &earth)
            })
            .as_ref()
    }

    /// The accepted step end points (tau = 0 first).
    pub fn step_times(&self) -> Vec<DD> {
        match &self.traj {
            Trajectory::Direct(sat) => (0..=sat.steps()).map(|i| sat.step_time(i)).collect(),
            Trajectory::Encke(e) => e.step_times().to_vec(),
        }
    }

    /// The integrated trajectory (direct or Encke), for `state`.
    pub(crate) fn trajectory(&self) -> &Trajectory {
        &self.traj
    }

    /// The bodies this satellite was integrated against (shared by a set).
    pub fn bodies(&self) -> &Arc<BodiesSolution> {
        &self.bodies
    }

    /// Raw satellite state (t, x, y, z, u0, u1, u2, u3) at tau (not geocentric
    /// in the paper metric; geocentric in the GCRS metric). An Encke
    /// trajectory adds the Earth's state to its geocentric one.
    pub fn raw_state(&self, tau: DD) -> Result<[DD; 8], EvalError> {
        check_span(tau, self.span())?;
        let mut y = [DD::ZERO; 8];
        match &self.traj {
            Trajectory::Direct(sat) => sat.eval_into(tau, &mut y).map_err(|_| EvalError::OutsideSpan)?,
            Trajectory::Encke(e) => {
                let (x, u) = e.event(tau).map_err(|_| EvalError::OutsideSpan)?;
                let earth = self.bodies.earth_state(x[0]).map_err(|_| EvalError::OutsideSpan)?;
                y[0] = x[0];
                y[4] = u[0];
                for k in 0..3 {
                    y[1 + k] = x[1 + k] + earth[k];
                    y[5 + k] = u[1 + k] + earth[3 + k] * u[0];
                }
            }
        }
        Ok(y)
    }

    /// Geocentric event and four-velocity from a raw state.
    fn geocentric(&self, y: &[DD; 8]) -> Result<(Vec4, Vec4), EvalError> {
        let e = self.bodies.earth_state(y[0]).map_err(|_| EvalError::OutsideSpan)?;
        let mut x = [y[0]; 4];
        let mut u = [y[4]; 4];
        for k in 0..3 {
            x[1 + k] = y[1 + k] - e[k];
            u[1 + k] = y[5 + k] - e[3 + k] * y[4];
        }
        Ok((x, u))
    }

    /// Geocentric radius R(tau) = |x_sat - x_E| and dR^2/dtau / 2 = X.U (spatial).
    pub fn radius_and_rate(&self, tau: DD) -> Result<(DD, DD), EvalError> {
        let (x, u) = self.event(tau)?;
        let r2 = x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
        let xu = x[1] * u[1] + x[2] * u[2] + x[3] * u[3];
        Ok((r2.sqrt(), xu))
    }
}

impl WorldLine for PerturbedWorldLine {
    fn span(&self) -> (DD, DD) {
        match &self.traj {
            Trajectory::Direct(sat) => sat.t_span(),
            Trajectory::Encke(e) => e.span(),
        }
    }

    fn stored(&self) -> Option<Stored<'_>> {
        Some(Stored::Perturbed(self))
    }

    /// Both tables (each at most once; the same values as on first use).
    fn build_tables(&self) {
        self.guess();
        self.positions();
    }

    fn event(&self, tau: DD) -> Result<(Vec4, Vec4), EvalError> {
        if let Trajectory::Encke(e) = &self.traj {
            check_span(tau, self.span())?;
            return e.event(tau).map_err(|_| EvalError::OutsideSpan);
        }
        let y = self.raw_state(tau)?;
        self.geocentric(&y)
    }

    /// X as in `event`, from positions-only re-expressions of the same
    /// interpolants (`positions_table.rs`: the geocentric satellite itself,
    /// or on a step that straddles a bodies' step the barycentric one minus
    /// the Earth from the bodies' positions table): equal to `event`'s X up
    /// to double-double rounding of the refits, no four-velocity.
    fn position(&self, tau: DD) -> Result<Vec4, EvalError> {
        check_span(tau, self.span())?;
        if let Trajectory::Encke(e) = &self.traj {
            return e.position(tau).map_err(|_| EvalError::OutsideSpan);
        }
        let y = match self.positions() {
            Some(p) => match p.eval(tau).ok_or(EvalError::OutsideSpan)? {
                (y, true) => return Ok(y),
                (y, false) => y,
            },
            None => {
                let y = self.raw_state(tau)?;
                [y[0], y[1], y[2], y[3]]
            }
        };
        let e = self.bodies.earth_position(y[0]).ok_or(EvalError::OutsideSpan)?;
        Ok([y[0], y[1] - e[0], y[2] - e[1], y[3] - e[2]])
    }

    /// The positions table's chain where `position` would run it and return
    /// its result as it is (a direct trajectory, tau inside the span, a
    /// geocentric step).
    fn position_chain(&self, tau: DD) -> Option<Chain<'_>> {
        check_span(tau, self.span()).ok()?;
        self.positions()?.chain_at(tau)
    }

    fn event_f64(&self, tau: f64) -> Result<([f64; 4], [f64; 4]), EvalError> {
        match self.guess() {
            Some(g) => g.eval(tau),
            None => {
                let (x, u) = self.event(DD::from_f64(tau))?;
                Ok((x.map(|c| c.hi), u.map(|c| c.hi)))
            }
        }
    }
}

/// One satellite's integration and what was measured on it.
pub struct OrbitRun {
    pub line: Arc<PerturbedWorldLine>,
    /// u0(0) - gamma.
    pub u0_minus_gamma: DD,
    pub gamma: DD,
    /// max |g(u,u) + 1| over accepted steps.
    pub max_abs_constraint: f64,
    pub stats: RkStats,
    /// Wall time of this satellite's integration, seconds.
    pub wall_s: f64,
}

/// Integrates one satellite over `periods` nominal periods in `metric`.
///
/// Paper: the state is in the frame where the Earth started at rest at the
/// origin and the world line subtracts x_E(t). GCRS: the state is already
/// geocentric, so the world line sees an Earth that stays at the origin
/// (the bodies' solution still gives the tidal field).
/// `integrator`: Encke only with the paper's metric.
pub fn integrate_satellite(
    bodies: Arc<BodiesSolution>,
    metric: Metric,
    integrator: Integrator,
    case: Case,
    orbit: &CircularOrbit,
    periods: f64,
    rtol: f64,
) -> Result<OrbitRun, OrbitError> {
    check_integrator(integrator, metric)?;
    check_rtol(rtol)?;
    check_orbit(orbit, periods)?;
    let nominal = NominalWorldLine::new(*orbit);
    let tau_end = tau_end_m(orbit, periods);
    let need = nominal.gamma * tau_end * (1.0 + 0.5 * BODIES_SPAN_MARGIN);
    if need > bodies.t_span().1 {
        return Err(OrbitError::BodiesTooShort { need_t_m: need.to_f64(), have_t_m: bodies.t_span().1.to_f64() });
    }
    if metric == Metric::Paper {
        if let Some(b) = bodies.bodies().iter().find(|b| !matches!(b, Body::Earth | Body::Moon | Body::Sun)) {
            return Err(OrbitError::PaperBody(format!("{b:?}").to_lowercase()));
        }
    }
    let start = Instant::now();
    if integrator == Integrator::Encke {
        return integrate_encke(bodies, case, nominal, tau_end, rtol, start);
    }
    let (x0, u_nom) = nominal.eval(DD::ZERO);
    let xs = [x0[1], x0[2], x0[3]];
    let us = [u_nom[1], u_nom[2], u_nom[3]];
    let opts = RkOptions { rtol, dense: true, ..RkOptions::default() };
    let (u0, sat, max_c, frame) = match metric {
        Metric::Paper => {
            let geo = Geodesic::new(&bodies, case);
            let u0 = geo.solve_u0(DD::ZERO, &xs, &us).ok_or(OrbitError::Integration(RkError::NonFinite { t: 0.0 }))?;
            let y0 = [DD::ZERO, xs[0], xs[1], xs[2], u0, us[0], us[1], us[2]];
            let sat = integrate(&geo, DD::ZERO, &y0, tau_end, &opts).map_err(OrbitError::Integration)?;
            let max_c = max_abs_constraint(&sat, |y| geo.constraint(y));
            (u0, sat, max_c, bodies.clone())
        }
        Metric::Gcrs { zonal } => {
            let geo = GcrsGeodesic::with_zonal(&bodies, case, zonal);
            let u0 = geo.solve_u0(DD::ZERO, &xs, &us).ok_or(OrbitError::Integration(RkError::NonFinite { t: 0.0 }))?;
            let y0 = [DD::ZERO, xs[0], xs[1], xs[2], u0, us[0], us[1], us[2]];
            let sat = integrate(&geo, DD::ZERO, &y0, tau_end, &opts).map_err(OrbitError::Integration)?;
            let max_c = max_abs_constraint(&sat, |y| geo.constraint(y));
            // geocentric coordinates: the Earth at the origin over the same span
            let frame = BodiesSolution::integrate(&[], bodies.t_span().1, rtol).map_err(OrbitError::Integration)?;
            (u0, sat, max_c, Arc::new(frame))
        }
    };
    let stats = sat.stats;
    let wall_s = start.elapsed().as_secs_f64();
    Ok(OrbitRun {
        line: Arc::new(PerturbedWorldLine::new(Trajectory::Direct(sat), frame)),
        u0_minus_gamma: u0 - nominal.gamma,
        gamma: nominal.gamma,
        max_abs_constraint: max_c,
        stats,
        wall_s,
    })
}

/// The integrator and the metric fit together.
pub fn check_integrator(integrator: Integrator, metric: Metric) -> Result<(), OrbitError> {
    if integrator == Integrator::Encke && metric != Metric::Paper {
        return Err(OrbitError::EnckeNeedsPaperMetric(metric.name()));
    }
    Ok(())
}

/// The Encke route of `integrate_satellite` (paper metric): the constraint
/// is evaluated in double-double on the reconstructed full states at the
/// accepted steps, as the direct route does on its own.
fn integrate_encke(
    bodies: Arc<BodiesSolution>,
    case: Case,
    nominal: NominalWorldLine,
    tau_end: DD,
    rtol: f64,
    start: Instant,
) -> Result<OrbitRun, OrbitError> {
    let run = encke::integrate(&bodies, case, nominal, tau_end, rtol).map_err(OrbitError::Integration)?;
    let line = PerturbedWorldLine::new(Trajectory::Encke(Box::new(run.traj)), bodies.clone());
    let geo = Geodesic::new(&bodies, case);
    let max_c =
        max_abs(line.step_times().into_iter().map(|tau| line.raw_state(tau).ok().and_then(|y| geo.constraint(&y))));
    Ok(OrbitRun {
        line: Arc::new(line),
        u0_minus_gamma: run.u0 - nominal.gamma,
        gamma: nominal.gamma,
        max_abs_constraint: max_c,
        stats: run.stats,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// max |g(u,u) + 1| over the accepted steps (NaN if any is not finite).
fn max_abs_constraint(sat: &Solution, constraint: impl Fn(&[DD]) -> Option<DD>) -> f64 {
    max_abs((0..=sat.steps()).map(|i| constraint(sat.step_state(i))))
}

/// max |c| (NaN if any is None or not finite).
fn max_abs(values: impl Iterator<Item = Option<DD>>) -> f64 {
    let mut max_c = 0.0f64;
    for v in values {
        let c = v.map(|c| c.hi.abs()).unwrap_or(f64::NAN);
        max_c = if c.is_nan() { f64::NAN } else { max_c.max(c) };
    }
    max_c
}

/// Integrates several satellites in parallel (rayon), sharing one bodies
/// solution. Each satellite is independent, so results do not depend on the
/// thread count; the output order is the input order.
pub fn integrate_satellites(
    bodies: &Arc<BodiesSolution>,
    metric: Metric,
    integrator: Integrator,
    case: Case,
    orbits: &[CircularOrbit],
    periods: f64,
    rtol: f64,
) -> Vec<Result<OrbitRun, OrbitError>> {
    use rayon::prelude::*;
    orbits.par_iter().map(|o| integrate_satellite(bodies.clone(), metric, integrator, case, o, periods, rtol)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::bodies::{state_from_si, Body};
    use crate::worldline::nominal::Constellation;
    use crate::worldline::positions_of;

    /// Oracle: `event`, from the full dense outputs. `position` uses the
    /// positions-only refits of the same polynomials: equal up to their
    /// double-double rounding. That rounding scales with the step, not with
    /// |X|: the order-9 interpolant's weights cancel (sum of |weights| ~1e3),
    /// so it is ~u^2 * 1e3 * |h U| ~ 1e-32 * 1e3 * 1e11 m ~ 1e-18 m (3e-18 m
    /// seen in t once the two evaluation orders differ; ~3e-21 m elsewhere).
    /// Budget 1e-17 m + 4e-30 |X|: 1e7 below the integration's own error
    /// (1e-10 m), and the same span errors. The float64 guesses follow `event` within the
    /// Hermite bound (~3e-4 m) plus the float64 rounding of t.
    /// Galileo slot `slot` over half a period with a Moon-like body (rounded
    /// geocentric DE421 state; a test input only), by `integrator`.
    fn moon_run(slot: usize, integrator: Integrator) -> OrbitRun {
        let orbit = Constellation::Galileo.orbit(slot, false).unwrap();
        let moon =
            state_from_si([3.56109526e8, -1.66239168e8, -9.50690595e7], [436.58446182, 817.33308137, 276.70739487]);
        let t_end = bodies_t_end_m(&[orbit], 0.5);
        let bodies = Arc::new(BodiesSolution::integrate(&[(Body::Moon, moon)], t_end, 1e-20).unwrap());
        integrate_satellite(bodies, Metric::Paper, integrator, Case::parse("moon").unwrap(), &orbit, 0.5, 1e-20)
            .unwrap()
    }

    #[test]
    fn positions_only_evaluation_matches_the_full_event() {
        let run = moon_run(2, Integrator::Direct);
        let line = &run.line;
        // inside every step of the positions table, of both kinds (here 166
        // geocentric steps and 18 that straddle a step of the Moon's
        // integration, where the Earth is subtracted at evaluation)
        let mut kinds = [0, 0];
        for (t0, t1, geo) in line.positions().unwrap().steps() {
            kinds[geo as usize] += 1;
            for th in [0.0, 0.131, 0.5, 0.777, 0.999] {
                let tau = t0 + (t1 - t0) * th;
                let (x, p) = (line.event(tau).unwrap().0, line.position(tau).unwrap());
                // the FMA copy of the table's evaluation has the plain bits
                let table = line.positions().unwrap();
                assert_eq!(table.eval(tau), table.eval_plain(tau));
                for k in 0..4 {
                    // t: measured 3.1e-27 h (1.3e-16 m on steps of h =
                    // 2.4e10 m), consistent with the rounding of the dense output in
                    // t (sum b_j(theta) k_j with k ~ 1, ~250 u^2 of the step),
                    // budget 1e-26 h; x, y, z: measured <= 1.5e-21 m, budget 1e-17 m
                    let tol = if k == 0 { 1e-17 + 1e-26 * (t1 - t0).hi } else { 1e-17 };
                    let err = (p[k] - x[k]).abs().hi;
                    assert!(err < tol, "x[{k}] at tau {} (geocentric step {geo}): {err:e} m", tau.hi);
                }
            }
        }
        assert!(kinds[0] > 0 && kinds[1] > kinds[0], "steps by kind {kinds:?}");
        let (a, b) = line.span();
        for i in 0..=40 {
            let tau = a + (b - a) * (i as f64 / 40.0);
            let (x, u) = line.event(tau).unwrap();
            let p = line.position(tau).unwrap();
            for k in 0..4 {
                let tol = 1e-17 + 4e-30 * x[k].hi.abs();
                assert!((p[k] - x[k]).abs().hi < tol, "x[{k}] at tau {}: {:e} m", tau.hi, (p[k] - x[k]).hi);
            }
            let (xg, ug) = line.event_f64(tau.hi).unwrap();
            for k in 0..4 {
                assert!((xg[k] - x[k].hi).abs() < 1e-3 + 4.0 * f64::EPSILON * x[k].hi.abs(), "guess x[{k}]");
                assert!((ug[k] - u[k].hi).abs() < 1e-11, "guess u[{k}]");
            }
        }
        assert_eq!(line.position(b * 1.0001).unwrap_err(), EvalError::OutsideSpan);
        assert_eq!(line.position(DD::from_f64(f64::NAN)).unwrap_err(), EvalError::NotFinite);
    }

    /// Oracle: `position` one call at a time. `positions_of` runs the
    /// positions tables' chains four at a time; every event must have the
    /// bits of its own `position` call, for lines of every kind (direct with
    /// geocentric and straddling steps, Encke, nominal) and proper times at
    /// step starts, inside steps and at the span's end, in groups of any
    /// length, and the first failure in order must be the error.
    #[test]
    fn positions_of_gives_the_bits_of_position_one_at_a_time() {
        let (direct, other, encke) =
            (moon_run(2, Integrator::Direct), moon_run(5, Integrator::Direct), moon_run(3, Integrator::Encke));
        let nominal = NominalWorldLine::new(Constellation::Galileo.orbit(7, false).unwrap());
        let (mut lines, mut taus): (Vec<&dyn WorldLine>, Vec<DD>) = (vec![], vec![]);
        for (i, (t0, t1, _)) in direct.line.positions().unwrap().steps().enumerate() {
            let th = [0.0, 0.37, 0.999][i % 3];
            let tau = t0 + (t1 - t0) * th;
            let l: &dyn WorldLine = match i % 5 {
                0 | 2 => &*direct.line,
                1 => &*other.line,
                3 => &*encke.line,
                _ => &nominal,
            };
            lines.push(l);
            taus.push(tau);
        }
        lines.push(&*direct.line);
        taus.push(direct.line.span().1);
        let one = |n: usize| -> Vec<Vec4> { (0..n).map(|k| lines[k].position(taus[k]).unwrap()).collect() };
        let mut out = vec![];
        for n in [0, 1, 3, 4, 5, 9, lines.len()] {
            positions_of(&lines[..n], &taus[..n], &mut out).unwrap();
            let bits = |v: &[Vec4]| -> Vec<u64> {
                v.iter().flatten().flat_map(|d| [d.hi.to_bits(), d.lo.to_bits()]).collect()
            };
            assert_eq!(bits(&out), bits(&one(n)), "{n} lines");
        }
        // the first failure in order: outside the span, then not finite
        let mut bad = taus[..8].to_vec();
        bad[6] = DD::from_f64(f64::NAN);
        bad[3] = direct.line.span().1 * 1.0001;
        assert_eq!(positions_of(&lines[..8], &bad, &mut out), Err(EvalError::OutsideSpan));
        bad[3] = taus[3];
        assert_eq!(positions_of(&lines[..8], &bad, &mut out), Err(EvalError::NotFinite));
    }
}

#[cfg(test)]
mod gcrs_tests {
    use super::*;
    use crate::constants::earth_spin_m2;
    use crate::worldline::nominal::Constellation;
    use crate::worldline::radius::{radius_extrema, DEFAULT_PER_STEP};

    /// Oracle: the Earth-only closed form in the GCRS metric. The 1PN
    /// acceleration of a circle is -(M/R^2)(1 - 3M/R) (beta = gamma = 1) plus
    /// the Lense–Thirring radial force a_r = 2 s v cos(i) / R^3 (s = G S/c^3,
    /// i the inclination to the spin axis z), so the circular speed is
    /// v_c^2 = (M/R)(1 - 3M/R - a_r R^2/M); the nominal start speed v^2 = M/R
    /// exceeds it by eps = 3M/(2R) + s v cos(i)/(M R): a Kepler ellipse with
    /// R_max - R_min = 4 eps R = 6M + 4 s v cos(i)/M (26.610 mm - 0.090 mm for
    /// the preset's retrograde Galileo orbit). The paper metric's
    /// counterpart is 2M (its beta = 0, no spin). Measured within 4.0e-11 m;
    /// budget 1e-8 m (the O(eps) corrections are ~1e-12 m).
    #[test]
    fn gcrs_earth_only_swing_is_6m_plus_lense_thirring() {
        let orbit = Constellation::Galileo.orbit(1, false).unwrap();
        let t_end = bodies_t_end_m(&[orbit], 2.0);
        let bodies = Arc::new(BodiesSolution::integrate(&[], t_end, 1e-22).unwrap());
        let m = bodies.gm(0);
        let run = integrate_satellite(
            bodies,
            Metric::Gcrs { zonal: 2 },
            Integrator::Direct,
            Case::parse("earth").unwrap(),
            &orbit,
            2.0,
            1e-22,
        )
        .unwrap();
        assert!(run.max_abs_constraint < 1e-28, "constraint {:e}", run.max_abs_constraint);
        let e = radius_extrema(&run.line, DEFAULT_PER_STEP).unwrap();
        let (x, u) = NominalWorldLine::new(orbit).eval(DD::ZERO);
        let lz = x[1] * u[2] - x[2] * u[1];
        let l2 = {
            let l = [x[2] * u[3] - x[3] * u[2], x[3] * u[1] - x[1] * u[3], lz];
            l[0] * l[0] + l[1] * l[1] + l[2] * l[2]
        };
        let cos_i = lz / l2.sqrt();
        let v = (m / orbit.radius_m).sqrt();
        let lt = earth_spin_m2() * v * cos_i * 4.0 / m;
        let expect = m * 6.0 + lt;
        let swing = e.r_max_m - e.r_min_m;
        assert!(
            (swing - expect).hi.abs() < 1e-8,
            "swing {:e} m vs 6M + LT = {:e} m (LT {:e} m)",
            swing.hi,
            expect.hi,
            lt.hi
        );
        assert!(lt.hi < -8e-5 && lt.hi > -1e-4, "LT term {:e} m", lt.hi);
    }
}
