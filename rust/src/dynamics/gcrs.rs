//! Timelike geodesics of the GCRS metric of IAU 2000 Resolution B1.3
//! (Soffel et al. 2003, AJ 126, 2687), c = 1, metres, in geocentric
//! coordinates (T, X) (shared/design/gcrs-metric.md):
//!
//!   g_00 = -1 + 2 W - 2 W^2,   g_0i = -4 W_i,   g_ij = delta_ij (1 + 2 W),
//!   W = W_E + W_T,
//!   W_E = GM_E / r - J2 GM_E R_E^2 P2(z / r) / r^3   (the paper's Earth terms, halved),
//!   W_T = sum_B GM_B [ 1/|X - d_B| - 1/|d_B| - X.d_B/|d_B|^3 ],  d_B(T) = x_B(T) - x_E(T),
//!   W_i = (G S / 2) (e_z x X)_i / r^3,   S = C omega along the frame's z axis,
//!   + sum_{n=3..N} -J_n GM_E a^n P_n(z / r) / r^(n+1)   (`--zonal N`: EGM2008's J_n and a).
//!
//! The inertial terms of the full resolution (the geocentre's
//! non-gravitational acceleration, the frame's rotation) vanish for a freely
//! falling, kinematically non-rotating geocentric frame and are left out.
//! The bodies' geocentric positions d_B at coordinate time T are taken from
//! the Newtonian bodies' solution at t = T (TDB and the GCRS time are not
//! told apart, nor the BCRS and GCRS spatial scales: ~1e-8 relative in W_T).
//!
//! Geodesics from the Euler–Lagrange form of L = g(u, u)/2, with every
//! partial derivative, d_0 W_T through d_B(T) included:
//!
//!   g_mu nu du^nu/dtau = F_mu = (1/2) d_mu g_ab u^a u^b - (u^a d_a g_mu b) u^b,
//!
//! solved in closed form for the bordered matrix g = [[A, b^T], [b, c I]]:
//! a^0 = (F_0 - b.F/c) / (A - b.b/c), a = (F - b a^0) / c. Then g(u, u) is a
//! first integral. State y = (t, x, y, z, u0, u1, u2, u3) as in `geodesic`,
//! but geocentric: the Earth stays at the origin.
//!
//! The tidal bracket is a difference of nearly equal numbers (it is
//! ~(|X|/|d|)^2 of GM/|d|). It is rearranged exactly, with rho = |X - d|,
//! D = |d|, p = X.d and e = D - rho = (2p - X^2)/(D + rho), into
//!
//!   W_T,B = GM [ p D e + 2 p^2 - X^2 (D^2 + p) ] / (rho D^3 (D + rho)),
//!
//! whose terms are all of the order of the result (the remaining O(1)
//! cancellation 3 p^2 - X^2 D^2 is the quadrupole itself). Likewise the
//! gradient -X/rho^3 + d c3 with c3 = 1/rho^3 - 1/D^3 = e (D^2 + D rho +
//! rho^2)/(rho^3 D^3).

use crate::constants::{earth_spin_m2, egm2008_j, EGM2008_A_M, MAX_ZONAL};
use crate::dd::fma_path::fma_dispatch;
use crate::dd::{div_dd_alg17, DD};
use crate::dynamics::bodies::{BodiesSolution, MAX_BODIES};
use crate::dynamics::geodesic::{Case, Potential};
use crate::rk::lincomb::{dot, mul};
use crate::rk::OdeSystem;
use std::ops::Range;

/// The tidal bracket of one body per unit GM and its derivatives:
/// (f, grad_X f, grad_d f) for f = 1/|X - d| - 1/|d| - X.d/|d|^3 (1/m, 1/m^2).
///
/// grad_d f = X c3 + d (3 p / D^5 - c3) keeps a cancellation of its leading
/// terms (~|X|/D of its size: one digit for the Moon, four for the Sun);
/// it only enters through d_T W_T, ~1e-8 of the other terms of F_0, so it
/// is formed in float64 (~1e-12 relative after the Sun's cancellation, 1e-20
/// of F_0).
pub fn tidal(x: &[DD; 3], d: &[DD; 3]) -> (DD, [DD; 3], [f64; 3]) {
    fma_dispatch!(tidal_impl(x: &[DD; 3] = x, d: &[DD; 3] = d) -> (DD, [DD; 3], [f64; 3]))
}

/// `tidal` with its products in the Dot2 form (one FMA each when `FMA`).
#[inline(always)]
fn tidal_impl<const FMA: bool>(x: &[DD; 3], d: &[DD; 3]) -> (DD, [DD; 3], [f64; 3]) {
    let m = |a: DD, b: DD| mul::<FMA>(a, b);
    let dot3 = |a: &[DD; 3], b: &[DD; 3]| dot::<FMA>(&[(a[0], b[0]), (a[1], b[1]), (a[2], b[2])]);
    let p = dot3(x, d);
    let x2 = dot3(x, x);
    let d2 = dot3(d, d);
    let dd = d2.sqrt();
    let a = [x[0] - d[0], x[1] - d[1], x[2] - d[2]];
    let rho2 = dot3(&a, &a);
    let rho = rho2.sqrt();
    let s = dd + rho;
    // e = D - rho without cancellation
    let inv_s = div_dd_alg17(DD::ONE, s);
    let e = m(p.mul_pow2(2.0) - x2, inv_s);
    let d3 = m(d2, dd);
    let inv_rho_d3 = div_dd_alg17(DD::ONE, m(rho, d3));
    let num = dot::<FMA>(&[(m(p, dd), e), (p.mul_pow2(2.0), p), (-x2, d2 + p)]);
    let f = m(m(num, inv_rho_d3), inv_s);
    let inv_rho2 = div_dd_alg17(DD::ONE, rho2);
    let c3 = m(m(e, dot::<FMA>(&[(d2, DD::ONE), (dd, rho), (rho2, DD::ONE)])), m(inv_rho_d3, inv_rho2));
    let inv_rho3 = m(m(inv_rho2, inv_rho2), rho);
    let k = 3.0 * p.hi / (d3.hi * d2.hi) - c3.hi;
    let mut grad = [DD::ZERO; 3];
    let mut grad_d = [0.0; 3];
    for i in 0..3 {
        grad[i] = dot::<FMA>(&[(d[i], c3), (-x[i], inv_rho3)]);
        grad_d[i] = x[i].hi * c3.hi + d[i].hi * k;
    }
    (f, grad, grad_d)
}

/// W, its derivatives and the gravitomagnetic W_i at one event.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    pub w: DD,
    /// d_j W, j = 1..3 (1/m).
    pub grad_w: [DD; 3],
    /// d_T W (1/m).
    pub dw_dt: DD,
    /// W_i (dimensionless).
    pub wi: [DD; 3],
    /// dwi[i][j] = d_j W_i (1/m).
    pub dwi: [[DD; 3]; 3],
}

/// The satellite's geodesic system in the GCRS metric, in proper time.
pub struct GcrsGeodesic<'a> {
    pub bodies: &'a BodiesSolution,
    /// 2 W_E and its gradient (the paper's Earth potential, Earth at the origin).
    earth: Potential,
    /// G S / (2 c^3), m^2.
    half_spin: DD,
    /// -J_n GM_E a^n (m^(n+1)) of the EGM2008 zonal terms n = 3..=N added to W_E.
    zonal: Vec<(u8, DD)>,
}

/// The zonal terms sum_n k_n P_n(z/r) / r^(n+1) and their gradient at X (k_n in
/// m^(n+1); P_n by the three-term recurrence, P_n' by P'_{k+1} = P'_{k-1} +
/// (2k + 1) P_k, so the poles are regular):
///   d_i [P_n(u) / r^(n+1)] = [P_n'(u) (delta_iz - u x_i / r) - (n + 1) P_n(u) x_i / r] / r^(n+2).
pub fn zonal_field(x: &[DD; 3], terms: &[(u8, DD)]) -> (DD, [DD; 3]) {
    let mut w = DD::ZERO;
    let mut g = [DD::ZERO; 3];
    let Some(top) = terms.iter().map(|t| t.0).max() else { return (w, g) };
    let r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    let r = r2.sqrt();
    let inv_r = DD::ONE / r;
    let u = x[2] * inv_r;
    let unit = [x[0] * inv_r, x[1] * inv_r, u];
    // p[k] = P_k(u), dp[k] = P_k'(u)
    let mut p = vec![DD::ONE, u];
    let mut dp = vec![DD::ZERO, DD::ONE];
    for k in 1..top as usize {
        let kf = k as f64;
        p.push(((u * p[k]) * (2.0 * kf + 1.0) - p[k - 1] * kf) / (kf + 1.0));
        dp.push(dp[k - 1] + p[k] * (2.0 * kf + 1.0));
    }
    for &(n, k_n) in terms {
        let n_us = n as usize;
        let inv_rn1 = inv_r.powi(n as i32 + 1);
        w += k_n * p[n_us] * inv_rn1;
        let c = k_n * inv_rn1 * inv_r;
        for i in 0..3 {
            let dz = if i == 2 { DD::ONE } else { DD::ZERO };
            g[i] += c * (dp[n_us] * (dz - u * unit[i]) - p[n_us] * unit[i] * (n as f64 + 1.0));
        }
    }
    (w, g)
}

impl<'a> GcrsGeodesic<'a> {
    /// The bodies switched on by `case` are those in `bodies` (index 0 the Earth).
    pub fn new(bodies: &'a BodiesSolution, case: Case) -> GcrsGeodesic<'a> {
        GcrsGeodesic::with_zonal(bodies, case, 2)
    }

    /// As `new`, with the EGM2008 zonal terms J3..J`zonal` added to the
    /// Earth (`zonal` is clamped to 2..=6; 2 adds none).
    pub fn with_zonal(bodies: &'a BodiesSolution, case: Case, zonal: u8) -> GcrsGeodesic<'a> {
        let gm = bodies.gm(0);
        let a = DD::from(EGM2008_A_M);
        let terms = (3..=zonal.min(MAX_ZONAL))
            .filter_map(|n| egm2008_j(n).map(|j| (n, -(j * gm * a.powi(n as i32)))))
            .collect();
        GcrsGeodesic {
            bodies,
            earth: Potential::earth_only(gm, case.j2),
            half_spin: earth_spin_m2().mul_pow2(0.5),
            zonal: terms,
        }
    }

    /// The field at (T, X); None when T lies outside the bodies' span.
    pub fn field(&self, t: DD, x: &[DD]) -> Option<Field> {
        fma_dispatch!(GcrsGeodesic::field_impl(me: &GcrsGeodesic<'_> = self, t: DD = t, x: &[DD] = x) -> Option<Field>)
    }

    /// `field` with the tidal brackets and their sums in the Dot2 form.
    #[inline(always)]
    fn field_impl<const FMA: bool>(&self, t: DD, x: &[DD]) -> Option<Field> {
        let xs = [x[0], x[1], x[2]];
        let n = self.bodies.n_bodies();
        let mut w = DD::ZERO;
        let mut grad_w = [DD::ZERO; 3];
        let mut dw_dt = DD::ZERO;
        if n > 1 {
            // positions from the bodies' positions table, velocities (for d_T W only) in float64
            let pos = self.bodies.positions(t)?;
            let vel = self.bodies.velocities_f64(t)?;
            let mut rate = 0.0;
            for b in 1..n {
                let gm = self.bodies.gm(b);
                let d = [pos[3 * b] - pos[0], pos[3 * b + 1] - pos[1], pos[3 * b + 2] - pos[2]];
                let v = [vel[3 * b] - vel[0], vel[3 * b + 1] - vel[1], vel[3 * b + 2] - vel[2]];
                let (f, g, gd) = tidal_impl::<FMA>(&xs, &d);
                w += mul::<FMA>(gm, f);
                for k in 0..3 {
                    grad_w[k] += mul::<FMA>(gm, g[k]);
                }
                rate += gm.hi * (gd[0] * v[0] + gd[1] * v[1] + gd[2] * v[2]);
            }
            dw_dt = DD::from_f64(rate);
        } else if t < DD::ZERO || t > self.bodies.t_span().1 || !t.is_finite() {
            return None;
        }
        let (phi_e, g_e) = self.earth.eval(x, &[DD::ZERO; 3 * MAX_BODIES]);
        // W_E first, then the (smaller) zonal terms, the small tidal sums last
        if self.zonal.is_empty() {
            w = phi_e.mul_pow2(0.5) + w;
            for k in 0..3 {
                grad_w[k] = g_e[k].mul_pow2(0.5) + grad_w[k];
            }
        } else {
            let (w_z, g_z) = zonal_field(&xs, &self.zonal);
            w = (phi_e.mul_pow2(0.5) + w_z) + w;
            for k in 0..3 {
                grad_w[k] = (g_e[k].mul_pow2(0.5) + g_z[k]) + grad_w[k];
            }
        }
        // the gravitomagnetic terms, ~1e-11 of the acceleration, in float64 (1e-27 of it)
        let xf = [xs[0].hi, xs[1].hi, xs[2].hi];
        let r2 = xf[0] * xf[0] + xf[1] * xf[1] + xf[2] * xf[2];
        let k_r3 = self.half_spin.hi / (r2 * r2.sqrt());
        let k_r5 = 3.0 * k_r3 / r2;
        let wi = [DD::from_f64(-k_r3 * xf[1]), DD::from_f64(k_r3 * xf[0]), DD::ZERO];
        let mut dwi = [[DD::ZERO; 3]; 3];
        for j in 0..3 {
            dwi[0][j] = DD::from_f64(k_r5 * xf[1] * xf[j] - if j == 1 { k_r3 } else { 0.0 });
            dwi[1][j] = DD::from_f64(-k_r5 * xf[0] * xf[j] + if j == 0 { k_r3 } else { 0.0 });
        }
        Some(Field { w, grad_w, dw_dt, wi, dwi })
    }

    /// g_ab at (T, X) minus eta_ab (tests difference it).
    pub fn metric_perturbation(&self, t: DD, x: &[DD]) -> Option<[[DD; 4]; 4]> {
        let f = self.field(t, x)?;
        let mut h = [[DD::ZERO; 4]; 4];
        h[0][0] = f.w.mul_pow2(2.0) - (f.w * f.w).mul_pow2(2.0);
        for i in 0..3 {
            h[0][1 + i] = -(f.wi[i].mul_pow2(4.0));
            h[1 + i][0] = h[0][1 + i];
            h[1 + i][1 + i] = f.w.mul_pow2(2.0);
        }
        Some(h)
    }

    /// g(u, u) + 1 at state y.
    pub fn constraint(&self, y: &[DD]) -> Option<DD> {
        let f = self.field(y[0], &y[1..4])?;
        let (a, b, c) = blocks(&f);
        let u = [y[5], y[6], y[7]];
        let bu = b[0] * u[0] + b[1] * u[1] + b[2] * u[2];
        let uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        Some(a * y[4] * y[4] + (bu * y[4]).mul_pow2(2.0) + c * uu + DD::ONE)
    }

    /// u0 > 0 from g(u, u) = -1 at (T, X): A u0^2 + 2 (b.u) u0 + c u.u + 1 = 0.
    pub fn solve_u0(&self, t: DD, x: &[DD], u: &[DD]) -> Option<DD> {
        let f = self.field(t, x)?;
        let (a, b, c) = blocks(&f);
        let bu = b[0] * u[0] + b[1] * u[1] + b[2] * u[2];
        let cc = c * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) + DD::ONE;
        Some((bu + (bu * bu - a * cc).sqrt()) / -a)
    }

    /// The accelerations (du^0, du^1, du^2, du^3)/dtau at state y.
    pub fn acceleration(&self, y: &[DD]) -> Option<[DD; 4]> {
        fma_dispatch!(GcrsGeodesic::acceleration_impl(me: &GcrsGeodesic<'_> = self, y: &[DD] = y) -> Option<[DD; 4]>)
    }

    /// The products of the W terms in the Dot2 form (one FMA each when
    /// `FMA`); the gravitomagnetic terms (g_0i, ~1e-17 of g_00, their share
    /// of F ~1e-11) and the bordered solve's b terms in float64.
    #[inline(always)]
    fn acceleration_impl<const FMA: bool>(&self, y: &[DD]) -> Option<[DD; 4]> {
        let f = self.field_impl::<FMA>(y[0], &y[1..4])?;
        let (u0, u) = (y[4], [y[5], y[6], y[7]]);
        let m = |a: DD, b: DD| mul::<FMA>(a, b);
        let uu = dot::<FMA>(&[(u[0], u[0]), (u[1], u[1]), (u[2], u[2])]);
        let u02 = m(u0, u0);
        let one_m2w = DD::ONE - f.w.mul_pow2(2.0);
        // directional derivative of W along u
        let dw = dot::<FMA>(&[(u0, f.dw_dt), (f.grad_w[0], u[0]), (f.grad_w[1], u[1]), (f.grad_w[2], u[2])]);
        let kin = m(one_m2w, u02) + uu;
        let (u0f, uf) = (u0.hi, [u[0].hi, u[1].hi, u[2].hi]);
        let dwi = |i: usize, j: usize| f.dwi[i][j].hi;
        // (u.d) W_i and sum_i (d_k W_i) u^i, float64
        let dwi_u: [f64; 3] = std::array::from_fn(|i| dwi(i, 0) * uf[0] + dwi(i, 1) * uf[1] + dwi(i, 2) * uf[2]);
        // F_0 = (1/2) d_0 g_ab u^a u^b - u^a d_a g_0b u^b (d_0 W_i = 0)
        let q0 = m(f.dw_dt, kin);
        let lt0 = 4.0 * (dwi_u[0] * uf[0] + dwi_u[1] * uf[1] + dwi_u[2] * uf[2]);
        let f0 = q0 - m(m(one_m2w, dw), u0).mul_pow2(2.0) + lt0;
        let mut fs = [DD::ZERO; 3];
        for k in 0..3 {
            let dk_wi_u = dwi(0, k) * uf[0] + dwi(1, k) * uf[1] + dwi(2, k) * uf[2];
            let lt = 4.0 * u0f * (dwi_u[k] - dk_wi_u);
            fs[k] = m(f.grad_w[k], kin) - m(dw, u[k]).mul_pow2(2.0) + lt;
        }
        let two_w = f.w.mul_pow2(2.0);
        let a = two_w - m(f.w, f.w).mul_pow2(2.0) - DD::ONE;
        let c = DD::ONE + two_w;
        let b = [-4.0 * f.wi[0].hi, -4.0 * f.wi[1].hi, -4.0 * f.wi[2].hi];
        let inv_c = div_dd_alg17(DD::ONE, c);
        let bf = b[0] * fs[0].hi + b[1] * fs[1].hi + b[2] * fs[2].hi;
        let bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
        let a0 = div_dd_alg17(f0 - bf * inv_c.hi, a - bb * inv_c.hi);
        let a0f = a0.hi;
        Some([a0, m(fs[0] - b[0] * a0f, inv_c), m(fs[1] - b[1] * a0f, inv_c), m(fs[2] - b[2] * a0f, inv_c)])
    }
}

/// The metric's blocks: g_00 = A, g_0i = b_i, g_ij = c delta_ij.
fn blocks(f: &Field) -> (DD, [DD; 3], DD) {
    let two_w = f.w.mul_pow2(2.0);
    let a = two_w - (f.w * f.w).mul_pow2(2.0) - DD::ONE;
    let b = [-(f.wi[0].mul_pow2(4.0)), -(f.wi[1].mul_pow2(4.0)), -(f.wi[2].mul_pow2(4.0))];
    (a, b, DD::ONE + two_w)
}

impl OdeSystem for GcrsGeodesic<'_> {
    fn dim(&self) -> usize {
        8
    }

    fn rhs(&self, _tau: DD, y: &[DD], dydt: &mut [DD]) {
        match self.acceleration(y) {
            Some(acc) => {
                dydt[..4].copy_from_slice(&y[4..8]);
                dydt[4..8].copy_from_slice(&acc);
            }
            None => dydt.iter_mut().for_each(|v| *v = DD::NAN),
        }
    }

    /// t, the position 3-vector, u0 and the spatial velocity 3-vector.
    fn norm_groups(&self) -> Vec<Range<usize>> {
        vec![0..1, 1..4, 4..5, 5..8]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::bodies::{state_from_si, Body};

    /// Moon and Sun at rounded DE421-like geocentric states (test inputs only).
    fn moon_sun() -> BodiesSolution {
        let moon = state_from_si([3.56e8, -1.66e8, -9.5e7], [436.6, 817.3, 276.7]);
        let sun = state_from_si([-2.2e10, -1.3e11, -5.8e10], [2.9e4, -4.5e3, -1.9e3]);
        BodiesSolution::integrate(&[(Body::Moon, moon), (Body::Sun, sun)], DD::from_f64(3e13), 1e-18).unwrap()
    }

    fn dd3(v: [f64; 3]) -> [DD; 3] {
        v.map(DD::from_f64)
    }

    /// Oracle: the Legendre series sum_{l>=2} r^l / D^(l+1) P_l(cos g) of the
    /// tidal bracket, summed in double-double to (r/D)^l < 1e-40 (an
    /// expansion independent of the closed rearrangement). Budget 1e-28 of
    /// |f|, at points away from the quadrupole's nodes (measured ~1e-31).
    #[test]
    fn tidal_bracket_matches_its_legendre_series_in_dd() {
        let xs = [[1.2e7, -2.1e7, 1.7e7], [2.9e7, 1.0e6, -3.0e6], [-4.0e6, 6.0e6, 4.1e7]];
        let ds = [[3.56e8, -1.66e8, -9.5e7], [-2.2e10, -1.3e11, -5.8e10], [4.05e8, 1.0e7, 2.0e7]];
        for x in xs {
            for d in ds {
                let (x, d) = (dd3(x), dd3(d));
                let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                let dn = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let c = (x[0] * d[0] + x[1] * d[1] + x[2] * d[2]) / (r * dn);
                let ratio = r / dn;
                let (mut p_prev, mut p) = (DD::ONE, c);
                let mut pow = ratio / dn; // r^l / D^(l+1) at l = 1
                let mut sum = DD::ZERO;
                let mut l = 1.0;
                while pow.hi > 1e-40 * (ratio * ratio / dn).hi {
                    let p_next = (c * p * (2.0 * l + 1.0) - p_prev * l) / (l + 1.0);
                    (p_prev, p) = (p, p_next);
                    l += 1.0;
                    pow *= ratio;
                    sum += pow * p;
                }
                let f = tidal(&x, &d).0;
                let rel = ((f - sum) / sum).hi.abs();
                assert!(rel < 1e-28, "x {:?} d {:?}: rel {rel:e} (f {:e}, l {l})", x[0].hi, d[0].hi, f.hi);
            }
        }
    }

    /// Oracle: central differences in double-double of the bracket itself,
    /// in X (h = 1 m) and in d (h = 1 km); truncation (h/|X|)^2 ~ 1e-15 and
    /// (h/D)^2, rounding ~1e-43 / h: budget 1e-9 relative.
    #[test]
    fn tidal_gradients_match_central_differences() {
        for d in [[3.56e8, -1.66e8, -9.5e7], [-2.2e10, -1.3e11, -5.8e10]] {
            let (x, d) = (dd3([1.2e7, -2.1e7, 1.7e7]), dd3(d));
            let (_, g, gd) = tidal(&x, &d);
            for k in 0..3 {
                let (mut a, mut b) = (x, x);
                a[k] += 1.0;
                b[k] -= 1.0;
                let fd = (tidal(&a, &d).0 - tidal(&b, &d).0).mul_pow2(0.5);
                assert!(((fd - g[k]) / g[k]).hi.abs() < 1e-9, "grad_x {k}");
                let (mut a, mut b) = (d, d);
                a[k] += 1e3;
                b[k] -= 1e3;
                let fd = ((tidal(&x, &a).0 - tidal(&x, &b).0) / 2e3).to_f64();
                assert!(((fd - gd[k]) / gd[k]).abs() < 1e-9, "grad_d {k}");
            }
        }
    }

    /// The analytic d_lambda g_ab from `field` (d_0 through the bodies' motion).
    fn metric_derivatives(f: &Field) -> [[[DD; 4]; 4]; 4] {
        let mut dg = [[[DD::ZERO; 4]; 4]; 4];
        let dw = [f.dw_dt, f.grad_w[0], f.grad_w[1], f.grad_w[2]];
        let one_m2w = DD::ONE - f.w.mul_pow2(2.0);
        for l in 0..4 {
            dg[l][0][0] = (one_m2w * dw[l]).mul_pow2(2.0);
            for i in 0..3 {
                dg[l][1 + i][1 + i] = dw[l].mul_pow2(2.0);
                if l > 0 {
                    dg[l][0][1 + i] = -(f.dwi[i][l - 1].mul_pow2(4.0));
                    dg[l][1 + i][0] = dg[l][0][1 + i];
                }
            }
        }
        dg
    }

    /// g = eta + (g - eta) at the event of state y.
    fn full_metric(geo: &GcrsGeodesic<'_>, y: &[DD]) -> [[DD; 4]; 4] {
        let mut g = geo.metric_perturbation(y[0], &y[1..4]).unwrap();
        for (i, row) in g.iter_mut().enumerate() {
            row[i] += if i == 0 { -1.0 } else { 1.0 };
        }
        g
    }

    fn state() -> [DD; 8] {
        let x = dd3([1.2e7, -2.1e7, 1.7e7]);
        [
            DD::from_f64(7.3e12),
            x[0],
            x[1],
            x[2],
            DD::ONE + 1.1e-9,
            DD::from_f64(9e-6),
            DD::from_f64(6e-6),
            DD::from_f64(3e-6),
        ]
    }

    /// Oracle: central differences of the metric (its perturbation g - eta,
    /// so no 1 swamps the differences) in T (h = 1e7 m) and X (h = 1 m).
    /// The time derivative, ~1e-8 of the spatial ones, is checked on its own
    /// scale: budget 1e-6 of each derivative's largest component.
    #[test]
    fn metric_derivatives_match_central_differences_of_the_metric() {
        let b = moon_sun();
        let geo = GcrsGeodesic::new(&b, Case::parse("all").unwrap());
        let y = state();
        let dg = metric_derivatives(&geo.field(y[0], &y[1..4]).unwrap());
        for l in 0..4 {
            let h = if l == 0 { 1e7 } else { 1.0 };
            let (mut a, mut c) = ([y[0], y[1], y[2], y[3]], [y[0], y[1], y[2], y[3]]);
            a[l] += h;
            c[l] -= h;
            let (ga, gc) =
                (geo.metric_perturbation(a[0], &a[1..]).unwrap(), geo.metric_perturbation(c[0], &c[1..]).unwrap());
            let scale = dg[l].iter().flatten().map(|v| v.hi.abs()).fold(0.0, f64::max);
            assert!(scale > 0.0);
            for i in 0..4 {
                for j in 0..4 {
                    let fd = (ga[i][j] - gc[i][j]) / (2.0 * h);
                    let err = (fd - dg[l][i][j]).hi.abs();
                    assert!(err < 1e-6 * scale, "d_{l} g_{i}{j}: fd {:e} analytic {:e}", fd.hi, dg[l][i][j].hi);
                }
            }
        }
        // the time derivative is the tidal one (the Earth's terms are static)
        assert!(dg[0][0][0].hi.abs() > 1e-32);
    }

    /// Oracle: du^mu/dtau = -g^{mu nu} Gamma_{nu ab} u^a u^b with the
    /// textbook Christoffel symbols Gamma_{nu ab} = (d_a g_nu b + d_b g_nu a -
    /// d_nu g_ab)/2 of the derivatives above and g inverted by Gauss–Jordan:
    /// the closed Euler–Lagrange form must agree to double-double rounding
    /// (budget 1e-26 of |a|; the tidal and time terms are 1e-7 and 1e-14 of
    /// |a|, so this checks their assembly exactly).
    #[test]
    fn acceleration_equals_the_christoffel_contraction() {
        let b = moon_sun();
        for case in ["earth", "all"] {
            let geo = GcrsGeodesic::new(&b, Case::parse(case).unwrap());
            let y = state();
            let f = geo.field(y[0], &y[1..4]).unwrap();
            let dg = metric_derivatives(&f);
            let g = full_metric(&geo, &y);
            let u = [y[4], y[5], y[6], y[7]];
            let mut low = [DD::ZERO; 4];
            for (nu, l) in low.iter_mut().enumerate() {
                for a in 0..4 {
                    for bb in 0..4 {
                        let gamma = (dg[a][nu][bb] + dg[bb][nu][a] - dg[nu][a][bb]).mul_pow2(0.5);
                        *l -= gamma * u[a] * u[bb];
                    }
                }
            }
            // solve g a = low by Gauss–Jordan with partial pivoting
            let mut m = [[DD::ZERO; 5]; 4];
            for i in 0..4 {
                m[i][..4].copy_from_slice(&g[i]);
                m[i][4] = low[i];
            }
            for col in 0..4 {
                let piv = (col..4).max_by(|&r, &s| m[r][col].abs().partial_cmp(&m[s][col].abs()).unwrap()).unwrap();
                m.swap(col, piv);
                let pr = m[col];
                for (r, row) in m.iter_mut().enumerate() {
                    if r != col {
                        let k = row[col] / pr[col];
                        for c in 0..5 {
                            row[c] -= k * pr[c];
                        }
                    }
                }
            }
            let acc = geo.acceleration(&y).unwrap();
            let scale = acc.iter().map(|v| v.hi.abs()).fold(0.0, f64::max);
            for mu in 0..4 {
                let expect = m[mu][4] / m[mu][mu];
                let err = (acc[mu] - expect).hi.abs();
                assert!(err < 1e-26 * scale, "{case}: a^{mu} {:e} vs {:e}", acc[mu].hi, expect.hi);
            }
        }
    }

    /// Oracle: g(u, u) is a first integral, so d/dtau g(u,u) = d_l g_ab u^l
    /// u^a u^b + 2 g_ab a^a u^b = 0 to the rounding of its terms: budget
    /// 1e-26 of the largest, the Earth's d_l g_00 u^l u0^2 (measured 8.6e-28:
    /// the gravitomagnetic terms, ~1e-11 of it, are carried in float64; the
    /// tidal terms, 1e-7 of it, and d_T W, 1e-14, would break the budget by
    /// orders of magnitude if misassembled).
    #[test]
    fn rhs_conserves_the_constraint_with_moving_bodies() {
        let b = moon_sun();
        let geo = GcrsGeodesic::new(&b, Case::parse("all").unwrap());
        let y = state();
        let u0 = geo.solve_u0(y[0], &y[1..4], &y[5..8]).unwrap();
        let mut y = y;
        y[4] = u0;
        assert!(geo.constraint(&y).unwrap().hi.abs() < 1e-30);
        let f = geo.field(y[0], &y[1..4]).unwrap();
        let dg = metric_derivatives(&f);
        let acc = geo.acceleration(&y).unwrap();
        let g = full_metric(&geo, &y);
        let u = [y[4], y[5], y[6], y[7]];
        let (mut s1, mut s2) = (DD::ZERO, DD::ZERO);
        for l in 0..4 {
            for a in 0..4 {
                for bb in 0..4 {
                    s1 += dg[l][a][bb] * u[l] * u[a] * u[bb];
                }
                s2 += (g[l][a] * acc[l] * u[a]).mul_pow2(2.0);
            }
        }
        let scale = (dg[1][0][0] * u[1] * u[0] * u[0]).hi.abs();
        assert!((s1 + s2).hi.abs() < 1e-26 * scale, "{:e} vs {scale:e}", (s1 + s2).hi);
    }

    #[test]
    fn egm2008_normalisation_gives_the_presets_j2_and_the_right_signs() {
        // oracle: the same normalisation J_n = -sqrt(2n+1) C_n0 applied to EGM2008's tide-free
        // C_20 = -4.84165143790815e-4 must give the preset's independent J2 = 1.08263e-3 to the
        // models' difference (< 1e-5 relative); J3, J4, J5 < 0 < J6 with |J_n| ~ 1e-7..1e-6
        let j2 = -(DD::from(5.0).sqrt() * -4.84165143790815e-4).to_f64();
        assert!((j2 / crate::constants::J2_EARTH - 1.0).abs() < 1e-5, "{j2}");
        let js: Vec<f64> = (3..=6).map(|n| super::egm2008_j(n).unwrap().to_f64()).collect();
        assert!(js[0] < 0.0 && js[1] < 0.0 && js[2] < 0.0 && js[3] > 0.0, "{js:?}");
        assert!(js.iter().all(|j| (1e-7..3e-6).contains(&j.abs())), "{js:?}");
        assert!((js[0] / -2.532410518e-6 - 1.0).abs() < 1e-9, "J3 = {}", js[0]);
        assert!(super::egm2008_j(2).is_none() && super::egm2008_j(7).is_none());
    }

    #[test]
    fn zonal_terms_match_explicit_legendre_polynomials_and_central_differences() {
        // oracle 1: P3 = (5u^3 - 3u)/2, P4 = (35u^4 - 30u^2 + 3)/8 written out, float64, 1e-13 relative;
        // oracle 2: the gradient against central differences of W in DD (h = 1 m), 1e-9 relative
        let k3 = DD::from(-1.0e17);
        let k4 = DD::from(2.0e24);
        let terms = [(3u8, k3), (4u8, k4)];
        for x in [[1.2e7, -2.5e7, 1.1e7], [0.0, 0.0, 2.9e7], [2.9e7, 0.0, 0.0], [-3.0e6, 4.0e6, -2.6e7]] {
            let xs = dd3(x);
            let (w, g) = super::zonal_field(&xs, &terms);
            let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            let u = x[2] / r;
            let p3 = (5.0 * u * u * u - 3.0 * u) / 2.0;
            let p4 = (35.0 * u.powi(4) - 30.0 * u * u + 3.0) / 8.0;
            let expect = -1.0e17 * p3 / r.powi(4) + 2.0e24 * p4 / r.powi(5);
            assert!((w.to_f64() - expect).abs() <= 1e-13 * expect.abs().max(1e-30), "{x:?}: {w:?} vs {expect}");
            for i in 0..3 {
                let (mut xp, mut xm) = (xs, xs);
                xp[i] += DD::ONE;
                xm[i] -= DD::ONE;
                let num = ((super::zonal_field(&xp, &terms).0 - super::zonal_field(&xm, &terms).0) * 0.5).to_f64();
                let scale = g.iter().map(|c| c.to_f64().abs()).fold(0.0, f64::max);
                assert!((g[i].to_f64() - num).abs() <= 1e-9 * scale, "{x:?} d{i}: {:?} vs {num}", g[i]);
            }
        }
        assert_eq!(super::zonal_field(&dd3([1e7, 0.0, 0.0]), &[]).0, DD::ZERO);
    }

    #[test]
    fn spin_potential_is_the_dipole_along_z() {
        let b = BodiesSolution::integrate(&[], DD::from_f64(1e13), 1e-20).unwrap();
        let geo = GcrsGeodesic::new(&b, Case::parse("earth").unwrap());
        let f = geo.field(DD::ZERO, &dd3([2.0e7, 0.0, 0.0])).unwrap();
        // W_y = (G S / 2 c^3) x / r^3 at (r, 0, 0); G S / c^3 = 1.4517e-2 m^2
        let expect = 1.4516572e-2 / 2.0 / 4.0e14;
        assert!((f.wi[1].hi / expect - 1.0).abs() < 1e-6, "{:e}", f.wi[1].hi);
        assert_eq!((f.wi[0], f.wi[2]), (DD::ZERO, DD::ZERO));
        assert!(f.dw_dt == DD::ZERO);
        assert!(geo.field(DD::from_f64(2e13), &dd3([2.0e7, 0.0, 0.0])).is_none());
    }
}
