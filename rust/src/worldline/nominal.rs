//! Nominal world lines: circular Schwarzschild orbits parametrised by proper
//! time (the paper's Appendix B; preset conventions in
//! shared/design/paper-preset.md).
//!
//!   x1 = R [cos a cos psi + sin a sin psi cos Theta]
//!   x2 = -R [cos a sin psi - sin a cos psi cos Theta]
//!   x3 = -R sin a sin Theta,   t = gamma tau,
//!   a(tau) = a0 - Omega gamma tau   (the preset; `prograde` flips the sign)
//!   Omega = sqrt(GM/R^3),  gamma = (1 - 3 GM/R)^(-1/2)   (c = 1).

use crate::constants::{deg, gm_m, GM_EARTH_M3_S2};
use crate::dd::fma_path::{fma_dispatch, mul_dd_g};
use crate::dd::DD;
use crate::spacetime::Vec4;
use crate::worldline::{EvalError, Stored, WorldLine};

/// One circular orbit, fully specified.
#[derive(Clone, Copy, Debug)]
pub struct CircularOrbit {
    pub radius_m: DD,
    /// Plane angles Theta, psi and initial phase a0, radians.
    pub theta: DD,
    pub psi: DD,
    pub a0: DD,
    /// true: a = a0 + Omega gamma tau (real Galileo); false: the preset.
    pub prograde: bool,
}

/// A circular world line with its derived constants precomputed.
#[derive(Clone, Copy, Debug)]
pub struct NominalWorldLine {
    pub orbit: CircularOrbit,
    /// dt/dtau.
    pub gamma: DD,
    /// Angular velocity per unit coordinate time, 1/m.
    pub omega_per_m: DD,
    /// da/dtau = -+ Omega gamma.
    pub(super) rate: DD,
    /// The orbit plane: xvec = cos a P + sin a Q, |P| = |Q| = R, and
    /// rate P, rate Q for the velocity (z component of P is 0).
    pub(super) p: [DD; 3],
    pub(super) q: [DD; 3],
    pub(super) rp: [DD; 3],
    pub(super) rq: [DD; 3],
}

/// Largest |Delta a| (radians) for which `event_near` steps from a known
/// evaluation instead of evaluating afresh: below it the terms of order
/// Delta a^2 are < 5e-21 relative and float64 carries them to < 1e-36.
pub(super) const NEAR_MAX_RAD: f64 = 1e-10;

impl NominalWorldLine {
    /// Builds the world line; `radius_m` must exceed 3 GM/c^2 (checked by the
    /// caller-facing API).
    pub fn new(orbit: CircularOrbit) -> NominalWorldLine {
        let mu = gm_m(GM_EARTH_M3_S2);
        let r = orbit.radius_m;
        let omega = (mu / (r * r * r)).sqrt();
        let gamma = DD::ONE / (DD::ONE - mu * 3.0 / r).sqrt();
        let w = omega * gamma;
        let rate = if orbit.prograde { w } else { -w };
        let (sp, cp) = orbit.psi.sin_cos();
        let (st, ct) = orbit.theta.sin_cos();
        let p = [r * cp, -(r * sp), DD::ZERO];
        let q = [r * (ct * sp), r * (ct * cp), -(r * st)];
        let (rp, rq) = (p.map(|c| rate * c), q.map(|c| rate * c));
        NominalWorldLine { orbit, gamma, omega_per_m: omega, rate, p, q, rp, rq }
    }

    /// Proper-time period 2 pi / (Omega gamma), metres.
    pub fn period_tau_m(&self) -> DD {
        DD::TAU / self.rate.abs()
    }

    /// da/dtau = -+ Omega gamma (1/m).
    pub fn rate(&self) -> DD {
        self.rate
    }

    /// Spatial X(tau) and U(tau) in float64 from the double-double phase
    /// a0 + rate tau, its low part carried to first order: within ~2 ulp of
    /// R (a float64 phase alone, ~13 rad after two periods, would be off by
    /// up to 9e-16 rad, 3e-8 m). For right-hand sides that use the circle as
    /// a reference (`dynamics::encke`), not for positions.
    pub fn spatial_f64(&self, tau: DD) -> ([f64; 3], [f64; 3]) {
        let a = self.orbit.a0 + self.rate * tau;
        let (s0, c0) = a.hi.sin_cos();
        let (sa, ca) = (s0 + c0 * a.lo, c0 - s0 * a.lo);
        // the plane's vectors at full precision: their float64 rounding
        // would be the same relative error at every tau, a systematic one
        let comb = |a: DD, b: DD, sign: f64| (ca * a.hi + sign * sa * b.hi) + (ca * a.lo + sign * sa * b.lo);
        let (p, q, rp, rq) = (&self.p, &self.q, &self.rp, &self.rq);
        let x = [comb(p[0], q[0], 1.0), comb(p[1], q[1], 1.0), sa * q[2].hi + sa * q[2].lo];
        let u = [comb(rq[0], rp[0], -1.0), comb(rq[1], rp[1], -1.0), ca * rq[2].hi + ca * rq[2].lo];
        (x, u)
    }

    /// Phase a(tau).
    pub fn phase(&self, tau: DD) -> DD {
        self.orbit.a0 + self.rate * tau
    }

    /// X(tau), U(tau) without span checks (the span is unbounded). The
    /// same bits on every CPU; TwoProd by FMA where the CPU has one.
    pub fn eval(&self, tau: DD) -> (Vec4, Vec4) {
        fma_dispatch!(NominalWorldLine::eval_impl(me: &NominalWorldLine = self, tau: DD = tau) -> (Vec4, Vec4))
    }

    #[inline(always)]
    fn eval_impl<const FMA: bool>(&self, tau: DD) -> (Vec4, Vec4) {
        let m = mul_dd_g::<FMA>;
        let (x, sa, ca) = self.position_sc::<FMA>(tau);
        let (rp, rq) = (&self.rp, &self.rq);
        // dX/dtau = rate dX/da
        (x, [self.gamma, m(ca, rq[0]) - m(sa, rp[0]), m(ca, rq[1]) - m(sa, rp[1]), m(ca, rq[2])])
    }

    /// X(tau) and (sin a, cos a).
    #[inline(always)]
    fn position_sc<const FMA: bool>(&self, tau: DD) -> (Vec4, DD, DD) {
        let m = mul_dd_g::<FMA>;
        let (sa, ca) = (self.orbit.a0 + m(self.rate, tau)).sin_cos();
        let (p, q) = (&self.p, &self.q);
        ([m(self.gamma, tau), m(ca, p[0]) + m(sa, q[0]), m(ca, p[1]) + m(sa, q[1]), m(sa, q[2])], sa, ca)
    }

    #[inline(always)]
    fn position_impl<const FMA: bool>(&self, tau: DD) -> Vec4 {
        self.position_sc::<FMA>(tau).0
    }

    /// X, U at tau = from + d from (x0, u0) at `from`, for |rate d| <=
    /// `NEAR_MAX_RAD`: the rotation by Delta a = rate d,
    ///     xvec = x0 cos(Da) + u0 sin(Da) / rate,  uvec = u0 cos(Da) - rate x0 sin(Da),
    /// with cos Da = 1 - Da^2/2 and sin Da = Da (1 - Da^2/6) (the omitted
    /// terms are < 1e-41 relative). The first-order terms u0 d and
    /// rate^2 d x0 are double-double products; the higher ones (< 5e-21
    /// relative) fit in float64, whose rounding stays < 1e-36 relative.
    #[inline(always)]
    fn step_impl<const FMA: bool>(&self, tau: DD, d: DD, da: f64, x0: &Vec4, u0: &Vec4) -> (Vec4, Vec4) {
        let m = mul_dd_g::<FMA>;
        let c1 = -0.5 * da * da; // cos Da - 1
        let s3 = -da * da / 6.0; // sin Da / Da - 1
        let r2d = m(self.rate, m(self.rate, d)); // rate Da
        let mut x = [m(self.gamma, tau), DD::ZERO, DD::ZERO, DD::ZERO];
        let mut u = [self.gamma, DD::ZERO, DD::ZERO, DD::ZERO];
        for k in 1..4 {
            x[k] = x0[k] + m(u0[k], d) + (x0[k].hi * c1 + u0[k].hi * d.hi * s3);
            u[k] = u0[k] - m(x0[k], r2d) + (u0[k].hi * c1 - x0[k].hi * r2d.hi * s3);
        }
        (x, u)
    }
}

impl WorldLine for NominalWorldLine {
    fn as_nominal(&self) -> Option<&NominalWorldLine> {
        Some(self)
    }

    fn stored(&self) -> Option<Stored<'_>> {
        Some(Stored::Nominal(&self.orbit))
    }

    fn span(&self) -> (DD, DD) {
        (DD::from_f64(f64::NEG_INFINITY), DD::from_f64(f64::INFINITY))
    }

    fn event(&self, tau: DD) -> Result<(Vec4, Vec4), EvalError> {
        if !tau.is_finite() {
            return Err(EvalError::NotFinite);
        }
        Ok(self.eval(tau))
    }

    /// X alone: the orbit-plane combination without the four-velocity
    /// (the same bits as `event`'s X).
    fn position(&self, tau: DD) -> Result<Vec4, EvalError> {
        if !tau.is_finite() {
            return Err(EvalError::NotFinite);
        }
        Ok(fma_dispatch!(NominalWorldLine::position_impl(me: &NominalWorldLine = self, tau: DD = tau) -> Vec4))
    }

    /// A rotation of (x0, u0) when tau is within `NEAR_MAX_RAD` of phase
    /// from `from`, else `event(tau)`.
    fn event_near(&self, tau: DD, from: DD, x0: &Vec4, u0: &Vec4) -> Result<(Vec4, Vec4), EvalError> {
        if !tau.is_finite() {
            return Err(EvalError::NotFinite);
        }
        let d = tau - from;
        let da = self.rate.hi * d.hi;
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN x0 or d: evaluate afresh
        if !(da.abs() <= NEAR_MAX_RAD) || !x0.iter().chain(u0).all(|c| c.is_finite()) {
            return Ok(self.eval(tau));
        }
        Ok(
            fma_dispatch!(NominalWorldLine::step_impl(me: &NominalWorldLine = self, tau: DD = tau, d: DD = d, da: f64 = da,
            x0: &Vec4 = x0, u0: &Vec4 = u0) -> (Vec4, Vec4)),
        )
    }

    /// The float64 rotation of (x0, u0) by Delta a = rate (tau - from) when
    /// |Delta a| <= 1e-3 rad (XT's opening steps move ~2e-5 rad), else a
    /// fresh `event_f64`. Series to Delta a^7: omitted terms < 3e-29.
    fn event_f64_near(
        &self,
        tau: f64,
        from: f64,
        x0: &[f64; 4],
        u0: &[f64; 4],
    ) -> Result<([f64; 4], [f64; 4]), EvalError> {
        let da = self.rate.hi * (tau - from);
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN: evaluate afresh (which reports it)
        if !(da.abs() <= 1e-3) || !x0.iter().chain(u0).all(|c| c.is_finite()) {
            return self.event_f64(tau);
        }
        let d2 = da * da;
        let c = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 / 720.0));
        let s = da * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 / 5040.0)));
        let (r, ir) = (self.rate.hi, 1.0 / self.rate.hi);
        let mut x = [self.gamma.hi * tau, 0.0, 0.0, 0.0];
        let mut u = [self.gamma.hi, 0.0, 0.0, 0.0];
        for k in 1..4 {
            // xvec = x0 cos + (u0 / rate) sin, uvec = u0 cos - rate x0 sin
            x[k] = x0[k] * c + u0[k] * ir * s;
            u[k] = u0[k] * c - x0[k] * r * s;
        }
        Ok((x, u))
    }

    /// The same formulas in float64 (first guesses for XT).
    fn event_f64(&self, tau: f64) -> Result<([f64; 4], [f64; 4]), EvalError> {
        if !tau.is_finite() {
            return Err(EvalError::NotFinite);
        }
        let (sa, ca) = (self.orbit.a0.hi + self.rate.hi * tau).sin_cos();
        let (p, q, rp, rq) = (self.p.map(|c| c.hi), self.q.map(|c| c.hi), self.rp.map(|c| c.hi), self.rq.map(|c| c.hi));
        let x = [self.gamma.hi * tau, ca * p[0] + sa * q[0], ca * p[1] + sa * q[1], sa * q[2]];
        let u = [self.gamma.hi, ca * rq[0] - sa * rp[0], ca * rq[1] - sa * rp[1], ca * rq[2]];
        Ok((x, u))
    }
}

/// Walker constellations of the preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Constellation {
    /// 27 satellites, 3 planes at 56 deg, R = 29 600 318 m.
    Galileo,
    /// 24 satellites, 6 planes at 55 deg, R = 26 559 700 m (our phasing).
    Gps,
}

impl Constellation {
    /// Number of satellites.
    pub fn n_satellites(self) -> usize {
        match self {
            Constellation::Galileo => 27,
            Constellation::Gps => 24,
        }
    }

    pub fn radius_m(self) -> f64 {
        match self {
            Constellation::Galileo => 29_600_318.0,
            Constellation::Gps => 26_559_700.0,
        }
    }

    /// The orbit of satellite `number` (1-based), or None when out of range.
    ///
    /// Galileo: A = 9p + k + 1, psi = 120 deg p, a0 = 40 deg k + 360/27 deg p
    /// (Walker 56:27/3/1). GPS: A = 4p + k + 1, psi = 60 deg p,
    /// a0 = 90 deg k + 360/24 deg p (Walker 55:24/6/1).
    pub fn orbit(self, number: usize, prograde: bool) -> Option<CircularOrbit> {
        if number == 0 || number > self.n_satellites() {
            return None;
        }
        let i = number - 1;
        let (per_plane, theta, dpsi, dk) = match self {
            Constellation::Galileo => (9, 56.0, 120.0, 40.0),
            Constellation::Gps => (4, 55.0, 60.0, 90.0),
        };
        let (p, k) = ((i / per_plane) as f64, (i % per_plane) as f64);
        // a0 = dk k + (360/n) p degrees, built in DD so that 360/27 is exact to u^2
        let n = self.n_satellites() as f64;
        let a0 = (DD::from_f64(dk * k) + DD::from_f64(360.0 * p) / n) * DD::PI / 180.0;
        Some(CircularOrbit {
            radius_m: DD::from_f64(self.radius_m()),
            theta: deg(theta),
            psi: deg(dpsi * p),
            a0,
            prograde,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn norm3(v: &Vec4) -> DD {
        (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt()
    }

    #[test]
    fn radius_is_constant_and_velocity_tangent() {
        let wl = NominalWorldLine::new(Constellation::Galileo.orbit(1, false).unwrap());
        for i in 0..50 {
            let tau = DD::from_f64(i as f64 * 3.1e11);
            let (x, u) = wl.eval(tau);
            let r = norm3(&x);
            assert!((r - wl.orbit.radius_m).hi.abs() < 1e-22, "r = {:?}", r);
            let dot = x[1] * u[1] + x[2] * u[2] + x[3] * u[3];
            assert!((dot.hi / (r.hi * norm3(&u).hi)).abs() < 1e-30);
        }
    }

    #[test]
    fn speed_is_omega_r_gamma() {
        let wl = NominalWorldLine::new(Constellation::Gps.orbit(7, false).unwrap());
        let (_, u) = wl.eval(DD::from_f64(1e12));
        let v = norm3(&u);
        let expect = wl.omega_per_m * wl.gamma * wl.orbit.radius_m;
        assert!(((v - expect) / expect).hi.abs() < 1e-30);
    }

    /// Oracle: the plain (no FMA) copies; the dispatched evaluation,
    /// positions-only evaluation and step (the FMA copies on an FMA CPU)
    /// must give their bits.
    #[test]
    fn fma_copies_have_the_plain_bits() {
        for n in [2, 5, 20, 23] {
            let wl = NominalWorldLine::new(Constellation::Galileo.orbit(n, false).unwrap());
            for i in 0..300 {
                let tau = DD::from_f64(i as f64 * 7.3e10 - 4e12) + 1e-9 * i as f64;
                assert_eq!(wl.eval(tau), wl.eval_impl::<false>(tau));
                assert_eq!(wl.position(tau).unwrap(), wl.position_impl::<false>(tau));
                let (x0, u0) = wl.eval(tau);
                let t1 = tau + DD::from_f64(0.013 * i as f64 - 2.0);
                let d = t1 - tau; // as event_near forms it
                let da = wl.rate.hi * d.hi;
                assert_eq!(wl.event_near(t1, tau, &x0, &u0).unwrap(), wl.step_impl::<false>(t1, d, da, &x0, &u0));
            }
        }
    }

    /// Oracle: a fresh `event_f64`. The float64 rotation agrees to
    /// 4e-16 (2 + |a|) relative (|x| ~ R, |u| ~ rate R; the fresh
    /// evaluation's phase a carries ulp(a)) for steps up to the cut-off
    /// |Delta a| = 1e-3 rad (XT's opening steps ~1e7 m, 4e-6 rad).
    #[test]
    fn event_f64_near_matches_a_fresh_float64_evaluation() {
        let wl = NominalWorldLine::new(Constellation::Galileo.orbit(23, false).unwrap());
        let (r, v) = (wl.orbit.radius_m.hi, (wl.rate.hi * wl.orbit.radius_m.hi).abs());
        for &from in &[0.0, 2.05e13, -3.3e12] {
            let (x0, u0) = wl.event_f64(from).unwrap();
            for &d in &[-5e7, -1e7, 3.3e4, 1.0, 2e9, -2.2e9] {
                let (xn, un) = wl.event_f64_near(from + d, from, &x0, &u0).unwrap();
                let (xf, uf) = wl.event_f64(from + d).unwrap();
                let rel = 4e-16 * (2.0 + wl.phase(DD::from_f64(from + d)).hi.abs());
                for k in 1..4 {
                    assert!((xn[k] - xf[k]).abs() <= rel * r, "x[{k}] d {d}: {:e}", xn[k] - xf[k]);
                    assert!((un[k] - uf[k]).abs() <= rel * v, "u[{k}] d {d} from {from}: {:e} of {v:e}", un[k] - uf[k]);
                }
                assert_eq!((xn[0], un[0]), (xf[0], uf[0]));
            }
        }
    }

    /// Oracle: `event`. The positions-only evaluation has its bits.
    #[test]
    fn position_has_the_bits_of_event() {
        let wl = NominalWorldLine::new(Constellation::Galileo.orbit(20, false).unwrap());
        for i in 0..200 {
            let tau = DD::from_f64(i as f64 * 1.7e11 - 3e12) + 1e-7 * i as f64;
            let (x, p) = (wl.event(tau).unwrap().0, wl.position(tau).unwrap());
            assert_eq!(x.map(|c| (c.hi.to_bits(), c.lo.to_bits())), p.map(|c| (c.hi.to_bits(), c.lo.to_bits())));
        }
        assert_eq!(wl.position(DD::from_f64(f64::INFINITY)).unwrap_err(), EvalError::NotFinite);
    }

    /// Oracle: a fresh evaluation at the same tau. Stepping from a nearby
    /// evaluation agrees to 4 u^2 R (1 + |a|) in position (the fresh
    /// evaluation's own phase rounding: ~1.5e-23 m at R = 3e7 m, a ~ 9) and
    /// to the same relative budget in the four-velocity, up to the cut-off
    /// |rate d| = 1e-10 rad (d ~ 230 m); beyond it the step is a fresh
    /// evaluation, the same bits. Also after 60 chained steps (as XT may
    /// chain a few): 8 u^2 R (1 + |a|).
    #[test]
    fn event_near_matches_a_fresh_evaluation() {
        for (n, prograde) in [(2, false), (23, false), (5, true)] {
            let wl = NominalWorldLine::new(Constellation::Galileo.orbit(n, prograde).unwrap());
            for &from in &[0.0, 2.05e13, -7.7e12, 1.3e14] {
                let from = DD::from_f64(from) + 0.37;
                let (x0, u0) = wl.eval(from);
                for &d in &[1e-9, -3.1e-3, 0.02, 1.0, -55.0, 220.0, 2.5e2, -1e4] {
                    let tau = from + d;
                    let (xn, un) = wl.event_near(tau, from, &x0, &u0).unwrap();
                    let (xf, uf) = wl.eval(tau);
                    let tol = 4.0 * 2f64.powi(-106) * wl.orbit.radius_m.hi * (1.0 + wl.phase(tau).hi.abs());
                    // U: the same budget relative to |U| = rate R
                    let tol_u = tol * wl.rate.hi.abs();
                    for k in 0..4 {
                        let dx = (xn[k] - xf[k]).abs().hi;
                        assert!(dx <= tol.max(4.0 * 2f64.powi(-106) * xf[k].hi.abs()), "x[{k}] d {d}: {dx:e} m");
                        let du = (un[k] - uf[k]).abs().hi;
                        assert!(du <= tol_u.max(4.0 * 2f64.powi(-106) * uf[k].hi.abs()), "u[{k}] d {d}: {du:e}");
                    }
                    if (wl.rate.hi * d).abs() > NEAR_MAX_RAD {
                        assert_eq!((xn[1].hi, xn[1].lo), (xf[1].hi, xf[1].lo), "fresh beyond the cut-off");
                    }
                }
            }
        }
        let wl = NominalWorldLine::new(Constellation::Galileo.orbit(1, false).unwrap());
        let (x0, u0) = wl.eval(DD::ONE);
        assert!(wl.event_near(DD::from_f64(f64::NAN), DD::ONE, &x0, &u0).is_err());
        let mut tau = DD::from_f64(2.05e13) + 0.37;
        let (mut x, mut u) = wl.eval(tau);
        for i in 0..60 {
            let next = tau + DD::from_f64(0.5 - 0.017 * i as f64);
            (x, u) = wl.event_near(next, tau, &x, &u).unwrap();
            tau = next;
        }
        let (xf, uf) = wl.eval(tau);
        let tol = 8.0 * 2f64.powi(-106) * wl.orbit.radius_m.hi * (1.0 + wl.phase(tau).hi.abs());
        for k in 1..4 {
            assert!((x[k] - xf[k]).abs().hi <= tol, "chained x[{k}]: {:e} m", (x[k] - xf[k]).hi);
            assert!((u[k] - uf[k]).abs().hi <= tol * wl.rate.hi.abs(), "chained u[{k}]");
        }
    }

    #[test]
    fn numbering_is_checked() {
        assert!(Constellation::Galileo.orbit(0, false).is_none());
        assert!(Constellation::Galileo.orbit(28, false).is_none());
        assert!(Constellation::Gps.orbit(24, false).is_some());
        assert!(Constellation::Gps.orbit(25, false).is_none());
    }

    #[test]
    fn angular_momentum_of_preset_is_retrograde() {
        // preset: L along -(sin T sin psi, sin T cos psi, cos T): inclination 124 deg
        let wl = NominalWorldLine::new(Constellation::Galileo.orbit(1, false).unwrap());
        let (x, u) = wl.eval(DD::ZERO);
        let lz = x[1] * u[2] - x[2] * u[1];
        assert!(lz.hi < 0.0);
    }
}
