//! Newtonian Earth–Moon–Sun motion in coordinate time (the paper's eqs. 6x
//! divided by u0), integrated once and shared by every satellite.
//!
//!   dx_P/dt = v_P,   dv_P/dt = - sum_{Q != P} GM_Q (x_P - x_Q) / |x_P - x_Q|^3
//!
//! Units c = 1: t and positions in metres, velocities v/c, GM in metres
//! (GM/c^2). The Earth starts at the origin at rest; the Moon and the Sun
//! (only those switched on; with the GCRS metric also Venus and the Mars and
//! Jupiter systems) start from their geocentric ephemeris states.
//! With no body besides the Earth there is nothing to integrate: the Earth
//! stays at the origin for every t.

use crate::constants::{
    gm_m, C_M_S, GM_EARTH_M3_S2, GM_JUPITER_SYSTEM_M3_S2, GM_MARS_SYSTEM_M3_S2, GM_MOON_M3_S2, GM_SUN_M3_S2,
    GM_VENUS_M3_S2,
};
use crate::dd::DD;
use crate::dynamics::body_positions::PositionTable;
use crate::dynamics::relative_table::RelativeTable;
use crate::rk::{integrate, OdeSystem, RkError, RkOptions, RkStats, Solution};
use std::ops::Range;
use std::sync::OnceLock;

/// At most Earth, Moon, Sun, Venus, Mars, Jupiter.
pub const MAX_BODIES: usize = 6;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    Earth,
    Moon,
    Sun,
    /// Venus (the planet).
    Venus,
    /// The Mars system (barycentre, GM of the system).
    Mars,
    /// The Jupiter system (barycentre, GM of the system).
    Jupiter,
}

/// The bodies `--bodies` may name beyond the Earth, in state order.
pub const BODY_NAMES: [&str; 5] = ["moon", "sun", "venus", "mars", "jupiter"];

impl Body {
    /// GM / c^2 in metres (preset values for the Earth, Moon and Sun; DE440's for the planets).
    pub fn gm_m(self) -> DD {
        gm_m(match self {
            Body::Earth => GM_EARTH_M3_S2,
            Body::Moon => GM_MOON_M3_S2,
            Body::Sun => GM_SUN_M3_S2,
            Body::Venus => GM_VENUS_M3_S2,
            Body::Mars => GM_MARS_SYSTEM_M3_S2,
            Body::Jupiter => GM_JUPITER_SYSTEM_M3_S2,
        })
    }

    /// The body of a `BODY_NAMES` entry.
    pub fn parse(name: &str) -> Option<Body> {
        match name {
            "moon" => Some(Body::Moon),
            "sun" => Some(Body::Sun),
            "venus" => Some(Body::Venus),
            "mars" => Some(Body::Mars),
            "jupiter" => Some(Body::Jupiter),
            _ => None,
        }
    }
}

/// Geocentric initial state in SI units (m, m/s) converted to c = 1 units in
/// double-double: position in metres, velocity divided by c.
pub fn state_from_si(pos_m: [f64; 3], vel_m_s: [f64; 3]) -> [DD; 6] {
    let c = DD::from_f64(C_M_S);
    let mut s = [DD::ZERO; 6];
    for k in 0..3 {
        s[k] = DD::from_f64(pos_m[k]);
        s[3 + k] = DD::from_f64(vel_m_s[k]) / c;
    }
    s
}

/// Geocentric state in c = 1 units from signed SPK segment outputs (each
/// x, y, z in km and vx, vy, vz in km/day), summed and converted in
/// double-double so that no float64 rounding of the combination enters.
pub fn state_from_spk_terms(terms: &[[f64; 6]]) -> [DD; 6] {
    let mut s = [DD::ZERO; 6];
    for t in terms {
        for k in 0..6 {
            s[k] += DD::from_f64(t[k]);
        }
    }
    let c = DD::from_f64(C_M_S);
    for k in 0..3 {
        s[k] *= 1000.0;
        s[3 + k] = s[3 + k] * 1000.0 / 86400.0 / c;
    }
    s
}

/// The n-body right-hand side: state = for each body (x, y, z, vx, vy, vz).
struct NBody {
    gm: Vec<DD>,
}

impl OdeSystem for NBody {
    fn dim(&self) -> usize {
        6 * self.gm.len()
    }

    fn rhs(&self, _t: DD, y: &[DD], dydt: &mut [DD]) {
        let n = self.gm.len();
        for p in 0..n {
            for k in 0..3 {
                dydt[6 * p + k] = y[6 * p + 3 + k];
                dydt[6 * p + 3 + k] = DD::ZERO;
            }
        }
        for p in 0..n {
            for q in (p + 1)..n {
                let d = [y[6 * p] - y[6 * q], y[6 * p + 1] - y[6 * q + 1], y[6 * p + 2] - y[6 * q + 2]];
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let inv_r3 = DD::ONE / (r2 * r2.sqrt());
                for k in 0..3 {
                    let dk = d[k] * inv_r3;
                    dydt[6 * p + 3 + k] -= self.gm[q] * dk;
                    dydt[6 * q + 3 + k] += self.gm[p] * dk;
                }
            }
        }
    }

    /// Each body's position and velocity are scaled as 3-vectors.
    fn norm_groups(&self) -> Vec<Range<usize>> {
        (0..2 * self.gm.len()).map(|g| 3 * g..3 * g + 3).collect()
    }
}

/// The propagated bodies: dense output over [0, t_end] (coordinate time, m).
pub struct BodiesSolution {
    bodies: Vec<Body>,
    gm: Vec<DD>,
    sol: Option<Solution>,
    /// Positions-only copy of the dense output, for the satellites' stages.
    table: Option<PositionTable>,
    /// The other bodies seen from the Earth and the Earth's velocity in
    /// float64 (the Encke right-hand side), built on first use.
    relative: OnceLock<Option<RelativeTable>>,
    t_end: DD,
}

/// Bodies are integrated this much tighter than the satellites: one shared
/// integration, cheap next to 27 satellites, and its error enters each.
pub const BODIES_RTOL_FACTOR: f64 = 1e-2;

impl BodiesSolution {
    /// Integrates Earth plus `others` (geocentric c = 1 states) over
    /// [0, t_end] with relative tolerance `rtol` (clamped below at 1e-28).
    pub fn integrate(others: &[(Body, [DD; 6])], t_end: DD, rtol: f64) -> Result<BodiesSolution, RkError> {
        let mut bodies = vec![Body::Earth];
        let mut y0 = vec![DD::ZERO; 6];
        for (b, s) in others {
            bodies.push(*b);
            y0.extend_from_slice(s);
        }
        let gm: Vec<DD> = bodies.iter().map(|b| b.gm_m()).collect();
        if bodies.len() == 1 {
            return Ok(BodiesSolution { bodies, gm, sol: None, table: None, relative: OnceLock::new(), t_end });
        }
        let sys = NBody { gm: gm.clone() };
        let opts = RkOptions { rtol: (rtol * BODIES_RTOL_FACTOR).max(1e-28), dense: true, ..RkOptions::default() };
        let sol = integrate(&sys, DD::ZERO, &y0, t_end, &opts)?;
        let table = Some(PositionTable::build(&sol, bodies.len()));
        Ok(BodiesSolution { bodies, gm, sol: Some(sol), table, relative: OnceLock::new(), t_end })
    }

    /// The bodies, their dense output (None for the Earth alone) and t_end:
    /// what `from_parts` needs to rebuild the same solution.
    pub(crate) fn parts(&self) -> (&[Body], Option<&Solution>, DD) {
        (&self.bodies, self.sol.as_ref(), self.t_end)
    }

    /// The solution `integrate` returned, from its `parts` (GM and the
    /// positions table are derived again, as `integrate` derives them); None
    /// unless the Earth comes first, no body repeats and the dense output
    /// has 6 components per body (or is absent for the Earth alone).
    pub(crate) fn from_parts(bodies: Vec<Body>, sol: Option<Solution>, t_end: DD) -> Option<BodiesSolution> {
        let distinct = (1..bodies.len()).all(|i| !bodies[..i].contains(&bodies[i]));
        if bodies.first() != Some(&Body::Earth) || !distinct || bodies.len() > MAX_BODIES {
            return None;
        }
        let gm: Vec<DD> = bodies.iter().map(|b| b.gm_m()).collect();
        match sol {
            None if bodies.len() == 1 => {
                Some(BodiesSolution { bodies, gm, sol: None, table: None, relative: OnceLock::new(), t_end })
            }
            Some(s) if bodies.len() > 1 && s.dim() == 6 * bodies.len() && s.has_dense_output() => {
                let table = Some(PositionTable::build(&s, bodies.len()));
                Some(BodiesSolution { bodies, gm, sol: Some(s), table, relative: OnceLock::new(), t_end })
            }
            _ => None,
        }
    }

    /// rho_B = x_B - x_E of the Moon and/or Sun and v_E in float64
    /// (`relative_table`), built on first use; None with the Earth alone
    /// (it stays at rest at the origin).
    pub fn relative_f64(&self) -> Option<&RelativeTable> {
        self.relative.get_or_init(|| self.sol.as_ref().and_then(|s| RelativeTable::build(s, self.n_bodies()))).as_ref()
    }

    /// Number of propagated bodies, the Earth included (1..=MAX_BODIES).
    pub fn n_bodies(&self) -> usize {
        self.bodies.len()
    }

    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// GM/c^2 (m) of body `i` (0 = Earth).
    pub fn gm(&self, i: usize) -> DD {
        self.gm[i]
    }

    /// Coordinate-time span (m) on which the bodies can be evaluated.
    pub fn t_span(&self) -> (DD, DD) {
        (DD::ZERO, self.t_end)
    }

    pub fn stats(&self) -> Option<RkStats> {
        self.sol.as_ref().map(|s| s.stats)
    }

    /// Full state (6 per body, body order of `bodies()`) at coordinate time t.
    pub fn state_into(&self, t: DD, out: &mut [DD]) -> Result<(), RkError> {
        if out.len() != 6 * self.n_bodies() {
            return Err(RkError::DimensionMismatch { expected: 6 * self.n_bodies(), got: out.len() });
        }
        self.leading_state_into(t, out)
    }

    /// The Earth's state (x, y, z, vx, vy, vz) at coordinate time t; only
    /// those 6 components of the dense output are evaluated.
    pub fn earth_state(&self, t: DD) -> Result<[DD; 6], RkError> {
        let mut e = [DD::ZERO; 6];
        self.leading_state_into(t, &mut e)?;
        Ok(e)
    }

    /// The first out.len() components of the state at t.
    fn leading_state_into(&self, t: DD, out: &mut [DD]) -> Result<(), RkError> {
        match &self.sol {
            Some(s) => s.eval_prefix_into(t, out),
            None => {
                if !t.is_finite() {
                    return Err(RkError::NonFinite { t: t.hi });
                }
                if t < DD::ZERO || t > self.t_end {
                    return Err(RkError::OutsideSpan { t: t.hi });
                }
                out.iter_mut().for_each(|v| *v = DD::ZERO);
                Ok(())
            }
        }
    }

    /// Positions only (x, y, z per body, body order of `bodies()`) at
    /// coordinate time t, from the positions table; None outside the span.
    pub fn positions(&self, t: DD) -> Option<[DD; 3 * MAX_BODIES]> {
        let mut out = [DD::ZERO; 3 * MAX_BODIES];
        match &self.table {
            Some(tab) => tab.eval_into(t, &mut out[..3 * self.n_bodies()]).then_some(out),
            None => (t >= DD::ZERO && t <= self.t_end).then_some(out),
        }
    }

    /// Velocities dx/dt (v/c) of every body in float64 at coordinate time t,
    /// from the positions table's derivative (zero without bodies); None
    /// outside the span.
    pub fn velocities_f64(&self, t: DD) -> Option<[f64; 3 * MAX_BODIES]> {
        let mut out = [0.0; 3 * MAX_BODIES];
        match &self.table {
            Some(tab) => tab.velocities_f64(t, &mut out[..3 * self.n_bodies()]).then_some(out),
            None => (t >= DD::ZERO && t <= self.t_end).then_some(out),
        }
    }

    /// The Earth's position alone (x, y, z) at coordinate time t, from the
    /// positions table: the same bits as the first 3 of `positions`, a third
    /// of the work with Moon and Sun; None outside the span.
    pub fn earth_position(&self, t: DD) -> Option<[DD; 3]> {
        let mut out = [DD::ZERO; 3];
        match &self.table {
            Some(tab) => tab.eval_into(t, &mut out).then_some(out),
            None => (t >= DD::ZERO && t <= self.t_end).then_some(out),
        }
    }

    /// Which piece of the Earth's interpolant covers coordinate time t:
    /// Some(0) throughout without bodies (the Earth stays at the origin),
    /// None outside the span. Two times with the same piece see one
    /// polynomial (no step boundary between them).
    pub fn earth_piece(&self, t: DD) -> Option<usize> {
        match &self.table {
            Some(tab) => tab.step_of(t),
            None => (t >= DD::ZERO && t <= self.t_end).then_some(0),
        }
    }

    /// State as a fixed array (unused tail zero).
    pub fn state(&self, t: DD) -> Result<[DD; 6 * MAX_BODIES], RkError> {
        let mut buf = [DD::ZERO; 6 * MAX_BODIES];
        self.state_into(t, &mut buf[..6 * self.n_bodies()])?;
        Ok(buf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moon_state() -> [DD; 6] {
        // DE421 geocentric Moon at the preset epoch (rounded; a test input only)
        state_from_si([3.56109526e8, -1.66239168e8, -9.50690595e7], [436.58446182, 817.33308137, 276.70739487])
    }

    #[test]
    fn spk_terms_are_summed_and_converted_without_float64_rounding() {
        // Sun-like terms: (0,10) - (0,3) - (3,399) in km; their float64 sum would round
        let a = [1.1e6 + 0.123456789, 1.0, 2.0, 86400.0, 0.0, 0.0];
        let b = [-1.4959e8 - 0.987654321, 0.0, 0.0, 0.0, 0.0, 0.0];
        let c = [-4567.0123456789, 0.0, 0.0, 0.0, 0.0, 0.0];
        let s = state_from_spk_terms(&[a, b, c]);
        let exact_km = DD::from_f64(a[0]) + DD::from_f64(b[0]) + DD::from_f64(c[0]);
        assert_eq!(s[0], exact_km * 1000.0);
        assert!((s[0] - DD::from_f64(a[0] + b[0] + c[0]) * 1000.0).hi != 0.0, "f64 sum would differ");
        // 86400 km/day = 1000 m/s, over c
        let v = s[3] * C_M_S - 1000.0;
        assert!(v.hi.abs() < 1e-27, "{}", v.hi);
    }

    #[test]
    fn rhs_matches_direct_newtonian_sum() {
        let sys = NBody { gm: vec![Body::Earth.gm_m(), Body::Moon.gm_m()] };
        let mut y = vec![DD::ZERO; 6];
        y.extend_from_slice(&moon_state());
        let mut f = vec![DD::ZERO; 12];
        sys.rhs(DD::ZERO, &y, &mut f);
        // the Earth is pulled toward the Moon with GM_moon / r^2, in f64 (rel. 1e-15)
        let r = (3.56109526e8f64.powi(2) + 1.66239168e8f64.powi(2) + 9.50690595e7f64.powi(2)).sqrt();
        let a_e = Body::Moon.gm_m().hi / (r * r);
        let a = (f[3].hi.powi(2) + f[4].hi.powi(2) + f[5].hi.powi(2)).sqrt();
        assert!((a / a_e - 1.0).abs() < 1e-14, "{a} vs {a_e}");
        // momentum: sum GM_P dv_P/dt = 0 to DD rounding
        for k in 0..3 {
            let p = sys.gm[0] * f[3 + k] + sys.gm[1] * f[9 + k];
            assert!(p.hi.abs() <= 1e-28 * (sys.gm[0] * f[3 + k]).hi.abs());
        }
        assert_eq!(f[6], y[9]);
    }

    #[test]
    fn earth_moon_circular_relative_orbit_matches_closed_form() {
        // Two bodies: the relative orbit is a Kepler circle with
        // mu = GM_E + GM_M; start the Moon on it (Earth at rest at the origin)
        let mu = Body::Earth.gm_m() + Body::Moon.gm_m();
        let r = DD::from_f64(3.84e8);
        let v = (mu / r).sqrt();
        let moon = [r, DD::ZERO, DD::ZERO, DD::ZERO, v, DD::ZERO];
        let t_end = DD::from_f64(3.0e13); // ~28 h, two Galileo periods
        let b = BodiesSolution::integrate(&[(Body::Moon, moon)], t_end, 1e-20).unwrap();
        let w = (mu / (r * r * r)).sqrt();
        for i in 1..=6 {
            let t = t_end * (i as f64 / 6.0);
            let s = b.state(t).unwrap();
            let (sn, cs) = (w * t).sin_cos();
            let d = [s[6] - s[0] - r * cs, s[7] - s[1] - r * sn, s[8] - s[2]];
            let err = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().hi;
            // measured <= 5e-19 m (bodies rtol 1e-22); budget 1e-15 m, dense output included
            assert!(err < 1e-15, "t = {} m: |Moon - Earth - circle| = {err} m", t.hi);
            // the barycentre keeps its initial velocity: x_E GM_E + x_M GM_M = GM_M v t
            let bary = (s[1] * Body::Earth.gm_m() + s[7] * Body::Moon.gm_m()) / mu - v * Body::Moon.gm_m() / mu * t;
            assert!(bary.hi.abs() < 1e-9, "barycentre drift {} m", bary.hi);
        }
    }

    #[test]
    fn positions_table_reproduces_the_engine_dense_output() {
        let sun = state_from_si([-2.2081e10, -1.3359e11, -5.7912e10], [29943.06, -3986.04, -1728.98]);
        let b = BodiesSolution::integrate(&[(Body::Moon, moon_state()), (Body::Sun, sun)], DD::from_f64(3e13), 1e-18)
            .unwrap();
        for i in 0..=97 {
            let t = DD::from_f64(3e13 * i as f64 / 97.0) - DD::from_f64(1e-3 * (i % 7) as f64);
            let t = t.max(DD::ZERO);
            let full = b.state(t).unwrap();
            // the Earth alone: the same components of the same dense output, same bits
            assert_eq!(b.earth_state(t).unwrap()[..], full[..6]);
            let p = b.positions(t).unwrap();
            // the Earth alone: a prefix of the same Horner chains, same bits
            assert_eq!(b.earth_position(t).unwrap()[..], p[..3]);
            for body in 0..3 {
                for k in 0..3 {
                    // budget 1e-15 m: rounding of the refit (~1e-19 m measured scale)
                    let d = (p[3 * body + k] - full[6 * body + k]).hi.abs();
                    assert!(d < 1e-15, "t {} body {body} comp {k}: {d} m", t.hi);
                }
            }
        }
        // oracle: the engine's dense-output velocities; the table's derivative in float64, budget
        // 1e-12 of |v| (float64 Horner on the refit ~1e-15; the refit's derivative ~1e-19 m / h)
        for i in 0..=41 {
            let t = DD::from_f64(3e13 * i as f64 / 41.0);
            let (full, v) = (b.state(t).unwrap(), b.velocities_f64(t).unwrap());
            for body in 0..3 {
                let scale = (0..3).map(|k| full[6 * body + 3 + k].hi.abs()).fold(1e-12, f64::max);
                for k in 0..3 {
                    let d = (v[3 * body + k] - full[6 * body + 3 + k].hi).abs();
                    assert!(d < 1e-12 * scale, "t {} body {body} v{k}: {d:e} of {scale:e}", t.hi);
                }
            }
        }
        assert!(b.velocities_f64(DD::from_f64(3.1e13)).is_none());
        assert!(b.positions(DD::from_f64(3.1e13)).is_none());
        assert!(b.earth_position(DD::from_f64(3.1e13)).is_none());
    }

    #[test]
    fn earth_alone_stays_at_origin_and_span_is_checked() {
        let b = BodiesSolution::integrate(&[], DD::from_f64(1e13), 1e-20).unwrap();
        let s = b.state(DD::from_f64(5e12)).unwrap();
        assert!(s.iter().all(|v| *v == DD::ZERO));
        assert!(matches!(b.state(DD::from_f64(2e13)), Err(RkError::OutsideSpan { .. })));
    }
}
