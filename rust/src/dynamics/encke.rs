//! The geodesic of `geodesic` (the paper's metric) as a deviation from the
//! nominal circular world line (`worldline::nominal`), geocentric, with a
//! float64 right-hand side: the Encke formulation.
//!
//! State (all differences from the circle at the same proper time tau):
//!
//!   dt = t - gamma tau,  dX = X - X_n(tau),  du0 = u0 - gamma,  dU = U - U_n(tau),
//!
//! with X = x - x_E(t) and U = dX/dtau = u - v_E u0 geocentric. From the
//! geodesic equations and the Earth's Newtonian motion a_E = sum_B GM_B
//! rho_B / D_B^3 (rho_B = x_B - x_E, D_B = |rho_B|):
//!
//!   dt' = du0,  dX' = dU,  du0' = gu u0 / (1 - phi),
//!   dU' = (S/2) grad phi - u gu / (1 + phi) - a_E u0^2 - v_E du0' + rate^2 X_n,
//!
//! S = (u0^2 + u.u)/(1 + phi), gu = grad phi . u, u = U + v_E u0. Every term
//! is arranged to be of the deviation's order before it is rounded to
//! float64 (the circle's own acceleration -rate^2 X_n cancels analytically):
//!
//! - monopole: (S/2)(-2M X/r^3) + rate^2 X_n
//!   = -rate^2 [dX - X F + (S/gamma^2 - 1) X (R/r)^3]  (rate^2 = gamma^2 M/R^3),
//!   F = 1 - (1+q)^(-3/2) = q (3 + 3q + q^2) / (s3 (1 + s3)), s3 = (1+q)^(3/2),
//!   q = (r^2 - R^2)/R^2 = (2 X_n.dX + dX.dX)/R^2 (|X_n| = R exactly, so
//!   no difference of r^2 and R^2 is ever formed);
//! - S - gamma^2 = (du0 (2 gamma + du0) + u.u - gamma^2 phi)/(1 + phi);
//! - each body: (S/2) grad phi_B - GM_B rho/D^3 u0^2
//!   = GM_B [S T_B + rho/D^3 (S - u0^2)], S - u0^2 = (u.u - phi u0^2)/(1 + phi),
//!   with the tidal T_B = (rho - X)/rho'^3 - rho/D^3 = rho c3 - X/rho'^3,
//!   c3 = e (D^2 + D rho' + rho'^2)/(rho'^3 D^3), e = D - rho' =
//!   (2 X.rho - X^2)/(D + rho'), rho' = |X - rho| (the form of `gcrs`);
//! - X.U = X_n.dU + dX.U_n + dX.dU (X_n.U_n = 0).
//!
//! J2, the velocity terms and du0' are small already and are float64 as they
//! come. The constants of the linear terms (rate^2, 1/R^2, the circle's
//! plane) keep their double-double low parts: a rounding that is the same at
//! every step would be systematic. The circle enters only through q and products with small factors,
//! so its float64 evaluation (`NominalWorldLine::spatial_f64`, ~2 ulp of R)
//! costs ~1e-16 of the deviation, like every other rounding here.

use crate::constants::{J2_EARTH, R_EARTH_M};
use crate::dd::fma_path::{fma_dispatch, two_prod_g};
use crate::dd::{fast_two_sum, two_sum, DD};
use crate::dynamics::bodies::BodiesSolution;
use crate::dynamics::relative_table::{RelativeTable, MAX_OTHERS};
use crate::rk::mixed::MixedSystem;
use crate::worldline::nominal::NominalWorldLine;
use std::ops::Range;

/// Terms of the binomial series F(q) - 3q/2 = sum_{k>=2} (-1)^(k+1) c_k q^k,
/// c_k = (2k+1)!! / (2^k k!), kept (c_2..c_15): below |q| = Q_SERIES_MAX the
/// omitted terms are < 1e-22 of F.
const SERIES_TERMS: usize = 14;
/// Largest |q| summed by the series; beyond it (deviations of more than
/// ~1.5% of the radius) F is the float64 closed form.
const Q_SERIES_MAX: f64 = 0.03;

/// The deviation's right-hand side for one satellite.
pub struct EnckeGeodesic<'a> {
    nominal: NominalWorldLine,
    bodies: Option<&'a RelativeTable>,
    /// GM/c^2 of the bodies besides the Earth (m).
    gm_others: [f64; MAX_OTHERS],
    /// GM_E/c^2 (m), R (m).
    m: f64,
    r: f64,
    /// rate^2 = gamma^2 M/R^3 and 1/R^2 (1/m^2), double-double: they scale
    /// the deviation's linear terms at every step alike, so their float64
    /// rounding (~1e-16) would be a systematic error of the restoring force,
    /// growing with the phase (~1e-16 x 3 x 12 rad x 3e4 m = 1e-10 m).
    rate2: DD,
    inv_r2: DD,
    rate: f64,
    gamma: f64,
    gamma2: f64,
    /// |U_n| = |rate| R.
    speed: f64,
    /// J2 GM_E R_E^2 (m^3) when J2 is on.
    k_j2: Option<f64>,
    /// (-1)^(k+1) c_k for k = 2..=15.
    series: [f64; SERIES_TERMS],
}

/// The circle at a step's start: X_n0 in double-double, W = U_n0 / rate and
/// U_n0 in float64; a stage at tau rotates them by rate (tau - tau_0).
pub struct Frame {
    tau: DD,
    x: [DD; 3],
    w: [f64; 3],
    u: [f64; 3],
}

/// Terms of one body B at rho from the Earth, the satellite at X:
/// (1/rho', T_B, 1/D^3) as in the module docs.
#[inline(always)]
fn body_terms(x: &[f64; 3], rho: &[f64; 3]) -> (f64, [f64; 3], f64) {
    let a = [x[0] - rho[0], x[1] - rho[1], x[2] - rho[2]];
    let rp2 = dot(&a, &a);
    let rp = rp2.sqrt();
    let d2 = dot(rho, rho);
    let d = d2.sqrt();
    let e = (2.0 * dot(x, rho) - dot(x, x)) / (d + rp);
    let inv_rp3 = 1.0 / (rp2 * rp);
    let inv_d3 = 1.0 / (d2 * d);
    let c3 = e * (d2 + d * rp + rp2) * inv_rp3 * inv_d3;
    (1.0 / rp, std::array::from_fn(|k| rho[k] * c3 - x[k] * inv_rp3), inv_d3)
}

#[inline(always)]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// (a.hi + a.lo) b as an unevaluated pair, the leading product exact.
#[inline(always)]
fn mul_pair<const FMA: bool>(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let (p, e) = two_prod_g::<FMA>(a.0, b.0);
    fast_two_sum(p, e + (a.0 * b.1 + a.1 * b.0))
}

impl<'a> EnckeGeodesic<'a> {
    /// The deviation system about `nominal`, with the bodies of `bodies`
    /// (all of them, as `Geodesic::new`) and J2 when `j2`.
    pub fn new(bodies: &'a BodiesSolution, nominal: NominalWorldLine, j2: bool) -> EnckeGeodesic<'a> {
        let table = bodies.relative_f64();
        let mut gm_others = [0.0; MAX_OTHERS];
        for (i, g) in gm_others.iter_mut().enumerate().take(bodies.n_bodies() - 1) {
            *g = bodies.gm(i + 1).hi;
        }
        let m = bodies.gm(0);
        let r = nominal.orbit.radius_m;
        let k_j2 = j2.then(|| (m * DD::from_f64(R_EARTH_M) * DD::from_f64(R_EARTH_M) * J2_EARTH).hi);
        let mut series = [0.0; SERIES_TERMS];
        let mut c = 1.5f64; // c_1
        for (i, s) in series.iter_mut().enumerate() {
            let k = (i + 2) as f64;
            c *= (2.0 * k + 1.0) / (2.0 * k); // c_k from c_(k-1)
            *s = if i % 2 == 0 { -c } else { c };
        }
        EnckeGeodesic {
            nominal,
            bodies: table,
            gm_others,
            m: m.hi,
            r: r.hi,
            rate2: nominal.rate() * nominal.rate(),
            inv_r2: DD::ONE / (r * r),
            rate: nominal.rate().hi,
            gamma: nominal.gamma.hi,
            gamma2: (nominal.gamma * nominal.gamma).hi,
            speed: (nominal.rate().abs() * r).hi,
            k_j2,
            series,
        }
    }

    /// The nominal world line the deviation is taken from.
    pub fn nominal(&self) -> &NominalWorldLine {
        &self.nominal
    }

    /// F(q) = 1 - (1+q)^(-3/2) as a pair: 3q/2 from the pair q, the rest by
    /// the series (or, for |q| > Q_SERIES_MAX, by the float64 closed form
    /// q (3 + 3q + q^2) / (s3 (1 + s3))).
    #[inline(always)]
    fn f_of_q(&self, q: (f64, f64), s3: f64) -> (f64, f64) {
        let x = q.0;
        if x.abs() > Q_SERIES_MAX {
            return (x * (3.0 + x * (3.0 + x)) / (s3 * (1.0 + s3)), 0.0);
        }
        let mut p = 0.0;
        for c in self.series.iter().rev() {
            p = p * x + c;
        }
        fast_two_sum(1.5 * x, 1.5 * q.1 + x * x * p)
    }

    /// The right-hand side (module docs), TwoProd by FMA when `FMA`.
    #[inline(always)]
    fn rhs_impl<const FMA: bool>(&self, fr: &Frame, tau: DD, y: &[f64; 8], f: &mut [f64; 8]) {
        // the circle at tau, rotated from the step's start: X_n as pairs
        let da = self.rate * (tau - fr.tau).hi;
        let (sh, ch) = (0.5 * da).sin_cos();
        let (c1, sn) = (-2.0 * sh * sh, 2.0 * sh * ch); // cos da - 1, sin da
        let dx = [y[1], y[2], y[3]];
        let du = [y[5], y[6], y[7]];
        let du0 = y[4];
        let mut xn = [(0.0, 0.0); 3];
        let mut un = [0.0; 3];
        let mut x = [(0.0, 0.0); 3];
        for k in 0..3 {
            let (h, e) = two_sum(fr.x[k].hi, fr.x[k].hi * c1 + fr.w[k] * sn);
            xn[k] = (h, e + fr.x[k].lo);
            un[k] = fr.u[k] + (fr.u[k] * c1 - self.rate * fr.x[k].hi * sn);
            let (h, e) = two_sum(xn[k].0, dx[k]);
            x[k] = (h, e + xn[k].1);
        }
        let xh = x.map(|v| v.0);
        // q = (2 X_n.dX + dX.dX) / R^2, the leading products exact
        let (mut qs, mut qe) = (0.0, 0.0);
        for k in 0..3 {
            let (p, pe) = two_prod_g::<FMA>(xn[k].0, dx[k]);
            let (s, se) = two_sum(qs, p);
            qs = s;
            qe += pe + se + xn[k].1 * dx[k];
        }
        let qn = fast_two_sum(2.0 * qs, 2.0 * qe + dot(&dx, &dx));
        let q = mul_pair::<FMA>(qn, (self.inv_r2.hi, self.inv_r2.lo));
        let s = (1.0 + q.0).sqrt();
        let s3 = (1.0 + q.0) * s;
        let fq = self.f_of_q(q, s3);
        let inv_r = 1.0 / (self.r * s);
        let inv_r2 = inv_r * inv_r;
        let u0 = self.gamma + du0;
        let (mut rho, mut ve) = ([[0.0; 3]; MAX_OTHERS], [0.0; 3]);
        let n_others = match self.bodies {
            Some(tab) => {
                let t = (self.nominal.gamma * tau).hi + y[0];
                if !tab.eval(t, &mut rho, &mut ve) {
                    *f = [f64::NAN; 8];
                    return;
                }
                tab.n_others()
            }
            None => 0,
        };
        let big_u: [f64; 3] = std::array::from_fn(|k| un[k] + du[k]);
        let u: [f64; 3] = std::array::from_fn(|k| big_u[k] + ve[k] * u0);
        let uu = dot(&u, &u);
        // X.u = X.U + u0 X.v_E, X.U without the circle's X_n.U_n = 0
        let xnh = xn.map(|v| v.0);
        let xu = dot(&xnh, &du) + dot(&dx, &un) + dot(&dx, &du) + u0 * dot(&xh, &ve);
        let mut phi = 2.0 * self.m * inv_r;
        let mut gu = -2.0 * self.m * xu * inv_r2 * inv_r;
        let mut g_j2 = [0.0; 3];
        if let Some(k) = self.k_j2 {
            // phi_J2 = -K (3 z^2/r^5 - 1/r^3), as `geodesic::Potential`
            let z2_r2 = xh[2] * xh[2] * inv_r2;
            let k_r3 = k * inv_r * inv_r2;
            phi -= k_r3 * (3.0 * z2_r2 - 1.0);
            let k_r5 = k_r3 * inv_r2;
            let radial = -k_r5 * (3.0 - 15.0 * z2_r2);
            g_j2 = [radial * xh[0], radial * xh[1], radial * xh[2] - 6.0 * k_r5 * xh[2]];
            gu += dot(&g_j2, &u);
        }
        let mut tidal = [[0.0; 3]; MAX_OTHERS];
        let mut pull = [[0.0; 3]; MAX_OTHERS];
        for b in 0..n_others {
            let (inv_rp, t_b, inv_d3) = body_terms(&xh, &rho[b]);
            let gm = self.gm_others[b];
            phi += 2.0 * gm * inv_rp;
            pull[b] = rho[b].map(|v| v * inv_d3);
            let grad: [f64; 3] = std::array::from_fn(|k| 2.0 * gm * (t_b[k] + pull[b][k]));
            gu += dot(&grad, &u);
            tidal[b] = t_b;
        }
        let inv_1p = 1.0 / (1.0 + phi);
        let s_full = (u0 * u0 + uu) * inv_1p;
        let s_g2 = (du0 * (2.0 * self.gamma + du0) + uu - self.gamma2 * phi) * inv_1p;
        let s_u02 = (uu - phi * u0 * u0) * inv_1p;
        let du0_dtau = gu * u0 / (1.0 - phi);
        let small = s_g2 / self.gamma2 / s3;
        f[0] = du0;
        f[1] = du[0];
        f[2] = du[1];
        f[3] = du[2];
        f[4] = du0_dtau;
        for k in 0..3 {
            // -rate^2 [dX - X F + (S/gamma^2 - 1) X / s3], X F and the
            // subtraction in pairs, rounded once with rate^2
            let xf = mul_pair::<FMA>(x[k], fq);
            let (bh, be) = two_sum(dx[k], -xf.0);
            let bl = be - xf.1 + small * xh[k];
            let (p, pe) = two_prod_g::<FMA>(self.rate2.hi, bh);
            let mut a = -(p + (pe + self.rate2.hi * bl + self.rate2.lo * bh));
            a += 0.5 * s_full * g_j2[k];
            for b in 0..n_others {
                a += self.gm_others[b] * (s_full * tidal[b][k] + pull[b][k] * s_u02);
            }
            f[5 + k] = a - u[k] * gu * inv_1p - ve[k] * du0_dtau;
        }
    }
}

impl MixedSystem<8> for EnckeGeodesic<'_> {
    type Frame = Frame;

    /// X_n0 and U_n0 in double-double at the step's start.
    fn frame(&self, tau: DD) -> Frame {
        let (x, u) = self.nominal.eval(tau);
        Frame {
            tau,
            x: [x[1], x[2], x[3]],
            w: [u[1].hi / self.rate, u[2].hi / self.rate, u[3].hi / self.rate],
            u: [u[1].hi, u[2].hi, u[3].hi],
        }
    }

    fn rhs(&self, frame: &Frame, tau: DD, y: &[f64; 8], f: &mut [f64; 8]) {
        fma_dispatch!(EnckeGeodesic::rhs_impl(me: &EnckeGeodesic<'_> = self, fr: &Frame = frame, tau: DD = tau,
            y: &[f64; 8] = y, f: &mut [f64; 8] = f) -> ())
    }

    /// dt, dX, du0, dU.
    fn groups(&self) -> Vec<Range<usize>> {
        vec![0..1, 1..4, 4..5, 5..8]
    }

    /// The full quantities: |t| = gamma tau + dt, |X| ~ R, u0 ~ gamma, |U| ~ |rate| R.
    fn sizes(&self, tau: DD, y: &[DD; 8], out: &mut [f64]) {
        out[0] = ((self.nominal.gamma * tau).hi + y[0].hi).abs();
        out[1] = self.r;
        out[2] = self.gamma;
        out[3] = self.speed;
    }
}

#[cfg(test)]
mod tests;
