//! Shapiro light: signals on the light cones of the GCRS metric to first
//! order in GM (c = 1, metres). On g_00 = -1 + 2W, g_ij = delta_ij (1 + 2W)
//! a null ray obeys dt = (1 + 2W) dl, so the coordinate time of flight from
//! the emission event (t_A, x_A) to x is |x - x_A| + Delta with
//! Delta = 2 * integral of W along the straight segment (the bending changes
//! it at second order). For the Earth's monopole W = GM_E / r:
//!     Delta_E = 2 GM_E ln((r_A + r + rho) / (r_A + r - rho)),
//!     r_A = |x_A|, r = |x|, rho = |x - x_A|.
//! The Sun enters the GCRS metric only through its tidal potential: with
//! the geocentric Sun s and U_S(x) = GM_S / |x - s|,
//! W_T(x) = U_S(x) - U_S(0) - x . grad U_S(0), whose segment integral is exact:
//!     Delta_S = 2 GM_S [ ln((r'_A + r' + rho) / (r'_A + r' - rho)) - rho / R - rho (m . s) / R^3 ],
//!     r'_A = |x_A - s|, r' = |x - s|, R = |s|, m = (x_A + x) / 2
//! (the integral of the linear term along a segment is rho times its value at
//! the midpoint). Delta_S is ~1e-8 m at GNSS distances: the large solar delay
//! of the barycentric frame (~0.4 m, nearly rho / R) is the part the
//! geocentric coordinates absorb. The Lense-Thirring term g_0i and the
//! Earth's zonal harmonics change Delta by < 1e-5 m and are left out.
//!
//! XT on these cones is `xt::emission_time_on` with `ShapiroLight` as its
//! `Cone`. TX: the Minkowski closed root (tx::locate, CFM10) is the start;
//! each finite root is then corrected by Newton steps on the four cone
//! conditions F_A(x) = sigma_A (x^0 - g_A^0) - |x - g_A| - Delta(g_A, x) = 0
//! (sigma_A = +1 on the future cone of g_A, -1 on its past cone, read from
//! the start), F in double-double and the 4x4 Jacobian (rows
//! (sigma_A, -n_A - grad Delta)) in
//! float64, until a step is below `STEP_TOL` (|x| + 1). A float64 Jacobian
//! makes each step contract the error by ~kappa 1e-16, so 2-3 steps take the
//! centimetre correction to the double-double resolution.

use super::status::Status;
use super::tx::{locate, Location};
use super::xt::{residual, Cone, STEP_TOL};
use crate::constants::{gm_m, GM_EARTH_M3_S2, GM_SUN_M3_S2};
use crate::dd::DD;
use crate::spacetime::{is_finite, norm3, sub, Vec4};
use nalgebra::{Matrix4, Vector4};

/// Newton corrections of one TX root at most.
pub const MAX_NEWTON: usize = 8;
/// A correction that no longer halves and is below this (metres) is the
/// rounding floor of F amplified by the geometry: converged.
pub const FLOOR_M: f64 = 1e-9;
/// Bodies of the Shapiro delay, in the order of the CLI's `--shapiro-bodies`.
pub const BODIES: [&str; 2] = ["earth", "sun"];

/// The Sun's tidal term: GM (metres) and its geocentric position (metres).
#[derive(Clone, Copy, Debug)]
struct Sun {
    gm: DD,
    pos: Vec4,
    dist: DD,
}

/// Shapiro light of the Earth (monopole) and optionally the Sun (tidal).
#[derive(Clone, Copy, Debug)]
pub struct ShapiroLight {
    gm_earth: DD,
    sun: Option<Sun>,
}

/// ln((a + rho) / (a - rho)) with a = |p| + |q|: the monopole's log term.
#[inline]
fn log_term(p: &Vec4, q: &Vec4, rho: DD) -> DD {
    let a = norm3(p) + norm3(q);
    ((a + rho) / (a - rho)).ln()
}

fn dot3(a: &Vec4, b: &Vec4) -> DD {
    a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

impl ShapiroLight {
    /// `bodies` from `BODIES` (earth, sun; at least one, no repeats); the
    /// preset's GM unless `gm_earth` / `gm_sun` (m^3/s^2, finite, >= 0) are
    /// given; `sun_position_m` (geocentric, metres) is required with the Sun.
    pub fn new(
        bodies: &[&str],
        sun_position_m: Option<[f64; 3]>,
        gm_earth: Option<f64>,
        gm_sun: Option<f64>,
    ) -> Result<ShapiroLight, String> {
        if bodies.is_empty() {
            return Err(format!("shapiro bodies: expected at least one of {}, got none", BODIES.join(", ")));
        }
        for (i, b) in bodies.iter().enumerate() {
            if !BODIES.contains(b) {
                return Err(format!("unknown shapiro body {b:?}; valid: {}", BODIES.join(", ")));
            }
            if bodies[..i].contains(b) {
                return Err(format!("shapiro body {b:?} given twice"));
            }
        }
        let gm = |name: &str, v: Option<f64>, preset: f64| match v {
            Some(g) if !(g.is_finite() && g >= 0.0) => {
                Err(format!("{name}: expected a finite GM >= 0 in m^3/s^2, got {g}"))
            }
            Some(g) => Ok(gm_m(g)),
            None => Ok(gm_m(preset)),
        };
        let gm_earth = if bodies.contains(&"earth") { gm("gm_earth", gm_earth, GM_EARTH_M3_S2)? } else { DD::ZERO };
        let sun = if bodies.contains(&"sun") {
            let s = sun_position_m.ok_or("shapiro body \"sun\" needs the Sun's geocentric position")?;
            let r = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
            if !(r.is_finite() && r >= 1e9) {
                return Err(format!("sun_position_m: expected a finite geocentric position >= 1e9 m, got {s:?}"));
            }
            let pos = [DD::ZERO, DD::from_f64(s[0]), DD::from_f64(s[1]), DD::from_f64(s[2])];
            Some(Sun { gm: gm("gm_sun", gm_sun, GM_SUN_M3_S2)?, pos, dist: norm3(&pos) })
        } else {
            None
        };
        Ok(ShapiroLight { gm_earth, sun })
    }

    /// The Earth's term alone with the preset's GM.
    pub fn earth() -> ShapiroLight {
        ShapiroLight { gm_earth: gm_m(GM_EARTH_M3_S2), sun: None }
    }

    /// Delta(x_A, x), metres: coordinate time of flight minus |x - x_A|
    /// (the time components of the events are not used).
    pub fn delay(&self, xa: &Vec4, x: &Vec4) -> DD {
        let rho = norm3(&sub(x, xa));
        let mut d = (self.gm_earth * log_term(xa, x, rho)).mul_pow2(2.0);
        if let Some(s) = &self.sun {
            let (pa, p) = (sub(xa, &s.pos), sub(x, &s.pos));
            let mid = dot3(xa, &s.pos) + dot3(x, &s.pos);
            let r3 = s.dist * s.dist * s.dist;
            let linear = rho / s.dist + rho * mid.mul_pow2(0.5) / r3;
            d += (s.gm * (log_term(&pa, &p, rho) - linear)).mul_pow2(2.0);
        }
        d
    }

    /// Gradients of the Earth's term with respect to x_A and x (float64;
    /// the Sun's tidal gradient, < 1e-11, is left out: it only scales Newton steps).
    fn grad(&self, xa: &Vec4, x: &Vec4) -> ([f64; 3], [f64; 3]) {
        let (p, q) = (xa.map(|c| c.hi), x.map(|c| c.hi));
        let l = [q[1] - p[1], q[2] - p[2], q[3] - p[3]];
        let n3 = |v: &[f64]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let (ra, r, rho) = (n3(&p[1..]), n3(&q[1..]), n3(&l));
        let a = ra + r;
        let den = (a - rho) * (a + rho);
        let gm4 = 4.0 * self.gm_earth.hi;
        let (d_a, d_rho) = (-gm4 * rho / den, gm4 * a / den);
        let g_xa = std::array::from_fn(|k| d_a * p[k + 1] / ra - d_rho * l[k] / rho);
        let g_x = std::array::from_fn(|k| d_a * q[k + 1] / r + d_rho * l[k] / rho);
        (g_xa, g_x)
    }
}

impl Cone for ShapiroLight {
    /// f = t - t_A - |x - x_A| - Delta(x_A, x); the world line is the emitter.
    #[inline]
    fn residual(&self, event: &Vec4, x: &Vec4, u: &Vec4) -> (DD, f64) {
        let (f, df) = residual(event, x, u);
        let (g_xa, _) = self.grad(x, event);
        let du = g_xa[0] * u[1].hi + g_xa[1] * u[2].hi + g_xa[2] * u[3].hi;
        (f - self.delay(x, event), df - du)
    }
}

/// The Shapiro root near `start`: Newton on the four cone conditions, each
/// on the sheet `start` lies on (sigma_A = sign(x^0 - g_A^0): the future
/// cone of g_A, or its past cone for an inadmissible root).
fn refine(g: &[Vec4; 4], start: &Vec4, light: &ShapiroLight) -> Result<Vec4, Status> {
    let mut x = *start;
    let sigma = g.map(|ga| if (x[0] - ga[0]).hi >= 0.0 { 1.0 } else { -1.0 });
    let scale = x.iter().fold(1.0f64, |m, c| m + c.hi.abs());
    let tol = scale * STEP_TOL;
    let mut prev = f64::INFINITY;
    for _ in 0..MAX_NEWTON {
        let mut jac = Matrix4::<f64>::zeros();
        let mut rhs = Vector4::<f64>::zeros();
        for (a, ga) in g.iter().enumerate() {
            let l = sub(&x, ga);
            let rho = norm3(&l);
            let f = l[0] * sigma[a] - rho - light.delay(ga, &x);
            let (_, g_x) = light.grad(ga, &x);
            jac[(a, 0)] = sigma[a];
            for k in 0..3 {
                jac[(a, k + 1)] = -(l[k + 1].hi / rho.hi) - g_x[k];
            }
            rhs[a] = -f.to_f64();
        }
        if !(jac.iter().all(|v| v.is_finite()) && rhs.iter().all(|v| v.is_finite())) {
            return Err(Status::NotFinite);
        }
        let dx = jac.lu().solve(&rhs).ok_or(Status::RankDeficient)?;
        if !dx.iter().all(|v| v.is_finite()) {
            return Err(Status::RankDeficient);
        }
        x = std::array::from_fn(|k| x[k] + dx[k]);
        let step = dx.amax();
        if step <= tol || (step > 0.5 * prev && step <= FLOOR_M) {
            return Ok(x);
        }
        prev = step;
    }
    Err(Status::NoConvergence)
}

/// TX on Shapiro light: both CFM10 roots corrected to the Shapiro cones,
/// admissibility re-read on the corrected roots. A finite root whose
/// correction fails makes the whole element fail with that status
/// (RankDeficient: singular 4x4 Jacobian; NoConvergence: no convergence in
/// `MAX_NEWTON` steps; NotFinite), NaN roots.
pub fn locate_shapiro(g: &[Vec4; 4], light: &ShapiroLight) -> Location {
    let mut loc = locate(g);
    for i in 0..2 {
        if !is_finite(&loc.roots[i]) {
            continue;
        }
        match refine(g, &loc.roots[i], light) {
            Ok(x) => {
                loc.roots[i] = x;
                loc.admissible[i] = g.iter().all(|ga| (x[0] - ga[0]).hi >= 0.0);
            }
            Err(s) => {
                loc.roots = [[DD::NAN; 4]; 2];
                loc.admissible = [false; 2];
                loc.base = s;
                return loc;
            }
        }
    }
    loc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::position::batch::{u_error, u_error_on, Lights};
    use crate::position::tx::{choose, RootRule};
    use crate::position::xt::emission_time_on;
    use crate::worldline::nominal::{Constellation, NominalWorldLine};
    use crate::worldline::WorldLine;

    fn galileo(numbers: &[usize]) -> Vec<NominalWorldLine> {
        numbers.iter().map(|&n| NominalWorldLine::new(Constellation::Galileo.orbit(n, false).unwrap())).collect()
    }

    /// Users on spheres of 6378 .. 50000 km at 11 .. 25 h (deterministic).
    fn users(n: usize) -> Vec<Vec4> {
        let mut s = 0.1234_f64;
        let mut next = || {
            s = (s * 7.31 + 0.377).fract();
            s
        };
        (0..n)
            .map(|i| {
                let (z, phi) = (2.0 * next() - 1.0, 2.0 * std::f64::consts::PI * next());
                let rad = [6.378137e6, 1.5e7, 3e7, 5e7][i % 4];
                let w = (1.0 - z * z).sqrt();
                let t = (11.0 + 14.0 * next()) * 3600.0 * 299_792_458.0;
                let v = [w * phi.cos(), w * phi.sin(), z].map(|c| DD::from_prod(rad, c));
                [DD::from_f64(t), v[0], v[1], v[2]]
            })
            .collect()
    }

    fn with_sun() -> ShapiroLight {
        ShapiroLight::new(&["earth", "sun"], Some([1.2e11, -8.1e10, -3.5e10]), None, None).unwrap()
    }

    fn dist(a: &Vec4, b: &Vec4) -> (f64, f64) {
        let d = sub(a, b);
        ((d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt().hi, d[0].abs().hi)
    }

    /// Oracle: the cone condition itself, t - t_A - rho - Delta at the
    /// returned tau, evaluated afresh: within 1e-17 m (u^2 |t| ~ 3e-19 m plus
    /// the world line's rounding), Earth and Earth + Sun.
    #[test]
    fn xt_on_shapiro_cones_has_a_residual_below_dd_resolution() {
        let lines = galileo(&[2, 5, 20, 23, 1, 14]);
        for light in [ShapiroLight::earth(), with_sun()] {
            for ev in users(600) {
                for l in &lines {
                    let e = emission_time_on(l, &ev, &light);
                    assert_eq!(e.status, Status::Ok);
                    assert!(e.evals <= 8, "{} evaluations", e.evals);
                    let (x, _) = l.eval(e.tau);
                    let d = sub(&ev, &x);
                    let f = d[0] - norm3(&d) - light.delay(&x, &ev);
                    assert!(f.abs().hi <= 1e-17, "residual {} m", f.hi);
                }
            }
        }
    }

    /// Oracle: the true event. XT on Shapiro cones, then TX on Shapiro cones
    /// (the CFM10 root corrected by Newton) on the same lines returns it to
    /// 1e-15 m in space and time for |J| > 1e-3; the corrected root lies on
    /// the four Shapiro cones to 1e-17 m.
    #[test]
    fn shapiro_round_trip_returns_the_event_and_lies_on_the_cones() {
        let lines = galileo(&[2, 5, 20, 23]);
        let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
        for light in [ShapiroLight::earth(), with_sun()] {
            let lights = Lights { xt: Some(&light), tx: Some(&light) };
            let mut n = 0;
            for ev in users(2000) {
                let ue = u_error_on(&ev, &refs, &refs, lights);
                if ue.jacobian_xt.abs() <= 1e-3 {
                    continue;
                }
                n += 1;
                assert!(matches!(ue.status, Status::Ok | Status::TwoAdmissible), "{:?}", ue.status);
                assert!(ue.delta_d.hi <= 1e-15 && ue.delta_t.abs().hi <= 1e-15, "{} {}", ue.delta_d.hi, ue.delta_t.hi);
                for (line, tau) in refs.iter().zip(ue.tau) {
                    let g = line.position(tau).unwrap();
                    let l = sub(&ue.fix.event, &g);
                    let f = l[0] - norm3(&l) - light.delay(&g, &ue.fix.event);
                    assert!(f.abs().hi <= 1e-17, "cone residual {} m", f.hi);
                }
            }
            assert!(n > 1000);
        }
    }

    /// Oracle: Minkowski light. With GM = 0, XT has the Minkowski bits and
    /// TX (one Newton correction of a root already on the cones) moves the
    /// event by at most 1e-18 m.
    #[test]
    fn zero_gm_is_minkowski() {
        let light = ShapiroLight::new(&["earth"], None, Some(0.0), None).unwrap();
        let lines = galileo(&[2, 5, 20, 23]);
        let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
        for ev in users(500) {
            let (a, b) =
                (u_error(&ev, &refs, &refs), u_error_on(&ev, &refs, &refs, Lights { xt: Some(&light), tx: None }));
            assert_eq!(
                a.tau.map(|t| (t.hi.to_bits(), t.lo.to_bits())),
                b.tau.map(|t| (t.hi.to_bits(), t.lo.to_bits()))
            );
            let c = u_error_on(&ev, &refs, &refs, Lights { xt: None, tx: Some(&light) });
            assert_eq!(a.status, c.status);
            if a.status == Status::Ok {
                let (ds, dt) = dist(&a.fix.event, &c.fix.event);
                assert!(ds <= 1e-18 && dt <= 1e-18, "{ds} {dt}");
            }
        }
    }

    /// Oracle: a common delay. Shapiro XT read with Minkowski TX on the same
    /// lines (the S-error) is nonzero, below 1 m for users near the Earth,
    /// and the time error is of the order of the delay (mm .. dm).
    #[test]
    fn s_error_is_the_size_of_the_delay_amplified_by_geometry() {
        let lines = galileo(&[2, 5, 20, 23]);
        let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
        let light = ShapiroLight::earth();
        for ev in users(400).into_iter().step_by(4) {
            let ue = u_error_on(&ev, &refs, &refs, Lights { xt: Some(&light), tx: None });
            if ue.jacobian_xt.abs() <= 1e-2 {
                continue;
            }
            assert!(ue.delta_d.hi > 1e-6 && ue.delta_d.hi < 10.0, "S-error {} m", ue.delta_d.hi);
        }
    }

    #[test]
    fn bad_light_is_an_error_and_singular_geometry_a_status() {
        assert!(ShapiroLight::new(&["moon"], None, None, None).unwrap_err().contains("unknown shapiro body \"moon\""));
        assert!(ShapiroLight::new(&[], None, None, None).is_err());
        assert!(ShapiroLight::new(&["earth", "earth"], None, None, None).is_err());
        assert!(ShapiroLight::new(&["sun"], None, None, None).unwrap_err().contains("position"));
        assert!(ShapiroLight::new(&["earth"], None, Some(f64::NAN), None).is_err());
        // four coincident emission events: no root, never a panic
        let g = [[DD::from_f64(1e7), DD::from_f64(2e7), DD::ZERO, DD::ZERO]; 4];
        let loc = locate_shapiro(&g, &ShapiroLight::earth());
        let (x, st) = choose(&loc, &RootRule::Orientation(1));
        assert!(x[0].is_nan() && st != Status::Ok);
    }
}
