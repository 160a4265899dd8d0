//! Timelike geodesics of g = eta + phi delta (the paper's eqs. 41–44, preset
//! Appendix C), with a static potential evaluated at the bodies' positions
//! at coordinate time t = x^0(tau):
//!
//!   phi = 2 GM_E / r_E + sum_{B on} 2 GM_B / r_B + [J2 on] phi_J2,
//!   phi_J2 = -2 J2 GM_E R_E^2 P2(cos theta) / r_E^3,  cos theta = (z - z_E)/r_E,
//!   du0/dtau  = phi_,i u0 u^i / (1 - phi)
//!   du^k/dtau = [ phi_,k (u0^2 + u.u)/2 - u^k (phi_,i u^i) ] / (1 + phi)
//!   dx^0/dtau = u0,  dx^k/dtau = u^k.
//!
//! State y = (t, x, y, z, u0, u1, u2, u3), c = 1 (metres).

use crate::constants::{J2_EARTH, R_EARTH_M};
use crate::dd::fma_path::fma_dispatch;
use crate::dd::{div_dd_alg17, DD};
use crate::dynamics::bodies::BodiesSolution;

/// The paper's metric has at most the Earth, the Moon and the Sun (the
/// planets of `--bodies` enter the GCRS metric only).
pub const PAPER_BODIES: usize = 3;
use crate::rk::lincomb::{dot, mul};
use crate::rk::OdeSystem;
use std::ops::Range;

/// Which perturbations are on (the Earth monopole always is).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Case {
    pub moon: bool,
    pub sun: bool,
    pub j2: bool,
}

/// The six cases of the paper, by name.
pub const CASE_NAMES: [&str; 6] = ["earth", "moon", "sun", "moon+sun", "j2", "all"];

impl Case {
    pub fn parse(name: &str) -> Option<Case> {
        let (moon, sun, j2) = match name {
            "earth" => (false, false, false),
            "moon" => (true, false, false),
            "sun" => (false, true, false),
            "moon+sun" => (true, true, false),
            "j2" => (false, false, true),
            "all" => (true, true, true),
            _ => return None,
        };
        Some(Case { moon, sun, j2 })
    }
}

/// phi and its spatial gradient at a point, given the bodies' positions
/// (index 0 = Earth) and their GM/c^2.
pub struct Potential {
    gm: [DD; PAPER_BODIES],
    n: usize,
    /// J2 GM_E R_E^2 (m^3), when J2 is on.
    k_j2: Option<DD>,
}

impl Potential {
    pub fn new(bodies: &BodiesSolution, j2: bool) -> Potential {
        let mut gm = [DD::ZERO; PAPER_BODIES];
        for (i, g) in gm.iter_mut().enumerate().take(bodies.n_bodies()) {
            *g = bodies.gm(i);
        }
        let r_e = DD::from_f64(R_EARTH_M);
        let k_j2 = j2.then(|| gm[0] * r_e * r_e * J2_EARTH);
        Potential { gm, n: bodies.n_bodies().min(PAPER_BODIES), k_j2 }
    }

    /// The Earth's terms alone (monopole GM/c^2 = `gm_earth`, J2 when `j2`),
    /// the same operations as `new` for body 0.
    pub fn earth_only(gm_earth: DD, j2: bool) -> Potential {
        let mut gm = [DD::ZERO; PAPER_BODIES];
        gm[0] = gm_earth;
        let r_e = DD::from_f64(R_EARTH_M);
        let k_j2 = j2.then(|| gm[0] * r_e * r_e * J2_EARTH);
        Potential { gm, n: 1, k_j2 }
    }

    /// (phi, grad phi) at x; `body_pos` holds (x, y, z) of each body.
    pub fn eval(&self, x: &[DD], body_pos: &[DD]) -> (DD, [DD; 3]) {
        fma_dispatch!(Potential::eval_impl(me: &Potential = self, x: &[DD] = x, body_pos: &[DD] = body_pos) -> (DD, [DD; 3]))
    }

    /// The dot products (r^2, the gradient's sums over bodies) in the Dot2
    /// form of `rk::lincomb`, whose exact products use one FMA when `FMA`.
    #[inline(always)]
    fn eval_impl<const FMA: bool>(&self, x: &[DD], body_pos: &[DD]) -> (DD, [DD; 3]) {
        let mut phi = DD::ZERO;
        // the gradient's terms (weight, coordinate difference) per component
        let mut terms = [[(DD::ZERO, DD::ZERO); PAPER_BODIES + 2]; 3];
        let mut n_terms = [0usize; 3];
        for b in 0..self.n {
            let d = [x[0] - body_pos[3 * b], x[1] - body_pos[3 * b + 1], x[2] - body_pos[3 * b + 2]];
            let r2 = dot::<FMA>(&[(d[0], d[0]), (d[1], d[1]), (d[2], d[2])]);
            // one division per body: 1/r = sqrt(r^2) / r^2 (Alg. 17: one f64
            // division deep, <= 15u^2, ample here; the `/` operator's long
            // division is three dependent divisions deep)
            let inv_r2 = div_dd_alg17(DD::ONE, r2);
            let inv_r = mul::<FMA>(r2.sqrt(), inv_r2);
            let two_gm_r = mul::<FMA>(self.gm[b].mul_pow2(2.0), inv_r);
            phi += two_gm_r;
            // grad (2 GM / r) = -2 GM d / r^3
            let s = -mul::<FMA>(two_gm_r, inv_r2);
            for k in 0..3 {
                terms[k][n_terms[k]] = (s, d[k]);
                n_terms[k] += 1;
            }
            if b == 0 {
                if let Some(k) = self.k_j2 {
                    // phi_J2 = -K (3 z^2 / r^5 - 1 / r^3), K = J2 GM_E R_E^2
                    let inv_r3 = mul::<FMA>(inv_r, inv_r2);
                    let z2_r2 = mul::<FMA>(mul::<FMA>(d[2], d[2]), inv_r2);
                    let k_r3 = mul::<FMA>(k, inv_r3);
                    phi -= mul::<FMA>(k_r3, z2_r2 * 3.0 - DD::ONE);
                    // d_i phi_J2 = -K [ d_i (3 - 15 z^2/r^2) / r^5 + 6 z delta_iz / r^5 ]
                    let k_r5 = mul::<FMA>(k_r3, inv_r2);
                    let radial = -mul::<FMA>(k_r5, DD::from_f64(3.0) - z2_r2 * 15.0);
                    for kk in 0..3 {
                        terms[kk][n_terms[kk]] = (radial, d[kk]);
                        n_terms[kk] += 1;
                    }
                    terms[2][n_terms[2]] = (-(k_r5 * 6.0), d[2]);
                    n_terms[2] += 1;
                }
            }
        }
        let grad = [
            dot::<FMA>(&terms[0][..n_terms[0]]),
            dot::<FMA>(&terms[1][..n_terms[1]]),
            dot::<FMA>(&terms[2][..n_terms[2]]),
        ];
        (phi, grad)
    }
}

/// The satellite's geodesic system in proper time.
pub struct Geodesic<'a> {
    pub bodies: &'a BodiesSolution,
    pub potential: Potential,
}

impl<'a> Geodesic<'a> {
    pub fn new(bodies: &'a BodiesSolution, case: Case) -> Geodesic<'a> {
        Geodesic { bodies, potential: Potential::new(bodies, case.j2) }
    }

    /// phi and grad phi at event (t, x) with the bodies at coordinate time t;
    /// None when t lies outside the bodies' span.
    pub fn field(&self, t: DD, x: &[DD]) -> Option<(DD, [DD; 3])> {
        let p = self.bodies.positions(t)?;
        Some(self.potential.eval(x, &p))
    }

    /// g(u, u) + 1 = -(1 - phi) u0^2 + (1 + phi) u.u + 1 at state y.
    pub fn constraint(&self, y: &[DD]) -> Option<DD> {
        let (phi, _) = self.field(y[0], &y[1..4])?;
        let uu = y[5] * y[5] + y[6] * y[6] + y[7] * y[7];
        Some((DD::ONE + phi) * uu - (DD::ONE - phi) * y[4] * y[4] + DD::ONE)
    }

    /// The right-hand side, its dot products in the Dot2 form (`FMA` as in
    /// `Potential::eval_impl`).
    #[inline(always)]
    fn rhs_impl<const FMA: bool>(&self, y: &[DD], dydt: &mut [DD]) {
        let Some(p) = self.bodies.positions(y[0]) else {
            dydt.iter_mut().for_each(|v| *v = DD::NAN);
            return;
        };
        let (phi, g) = self.potential.eval_impl::<FMA>(&y[1..4], &p);
        let (u0, u) = (y[4], [y[5], y[6], y[7]]);
        let gu = dot::<FMA>(&[(g[0], u[0]), (g[1], u[1]), (g[2], u[2])]);
        let half_norm = dot::<FMA>(&[(u0, u0), (u[0], u[0]), (u[1], u[1]), (u[2], u[2])]).mul_pow2(0.5);
        let inv_1p = div_dd_alg17(DD::ONE, DD::ONE + phi);
        dydt[0] = u0;
        dydt[1] = u[0];
        dydt[2] = u[1];
        dydt[3] = u[2];
        dydt[4] = div_dd_alg17(mul::<FMA>(gu, u0), DD::ONE - phi);
        for k in 0..3 {
            dydt[5 + k] = mul::<FMA>(dot::<FMA>(&[(g[k], half_norm), (-u[k], gu)]), inv_1p);
        }
    }

    /// u0 from g(u, u) = -1 with the full phi at (t, x):
    /// u0 = sqrt((1 + (1 + phi) u.u) / (1 - phi)).
    pub fn solve_u0(&self, t: DD, x: &[DD], u: &[DD]) -> Option<DD> {
        let (phi, _) = self.field(t, x)?;
        let uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        Some(((DD::ONE + (DD::ONE + phi) * uu) / (DD::ONE - phi)).sqrt())
    }
}

impl OdeSystem for Geodesic<'_> {
    fn dim(&self) -> usize {
        8
    }

    fn rhs(&self, _tau: DD, y: &[DD], dydt: &mut [DD]) {
        fma_dispatch!(Geodesic::rhs_impl(me: &Geodesic<'_> = self, y: &[DD] = y, dydt: &mut [DD] = dydt) -> ())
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

    fn earth_only() -> BodiesSolution {
        BodiesSolution::integrate(&[], DD::from_f64(1e14), 1e-20).unwrap()
    }

    /// Central finite difference of phi in DD, step h metres.
    fn fd_grad(p: &Potential, x: [DD; 3], s: &[DD], h: f64) -> [DD; 3] {
        let mut g = [DD::ZERO; 3];
        for k in 0..3 {
            let (mut a, mut b) = (x, x);
            a[k] += h;
            b[k] -= h;
            g[k] = (p.eval(&a, s).0 - p.eval(&b, s).0) / (2.0 * h);
        }
        g
    }

    #[test]
    fn gradient_matches_central_differences_with_j2_and_bodies() {
        let moon = state_from_si([3.56e8, -1.66e8, -9.5e7], [0.0; 3]);
        let sun = state_from_si([-2.2e10, -1.3e11, -5.8e10], [0.0; 3]);
        let b = BodiesSolution::integrate(&[(Body::Moon, moon), (Body::Sun, sun)], DD::ONE, 1e-12).unwrap();
        let p = Potential::new(&b, true);
        let s = b.positions(DD::ZERO).unwrap();
        let x = [DD::from_f64(1.2e7), DD::from_f64(-2.1e7), DD::from_f64(1.7e7)];
        let (_, g) = p.eval(&x, &s);
        // h = 1 m: truncation ~ phi''' h^2 / 6 ~ 1e-29 /m, well below |grad| ~ 1e-17 /m
        let fd = fd_grad(&p, x, &s, 1.0);
        for k in 0..3 {
            let rel = ((g[k] - fd[k]) / g[k]).hi.abs();
            assert!(rel < 1e-10, "component {k}: rel {rel}");
        }
    }

    /// Oracle: the plain (no FMA) copies; the dispatched potential and
    /// right-hand side (the FMA copies on an FMA CPU) must give their bits.
    #[test]
    fn fma_copies_of_potential_and_rhs_have_the_plain_bits() {
        let moon = state_from_si([3.56e8, -1.66e8, -9.5e7], [436.6, 817.3, 276.7]);
        let sun = state_from_si([-2.2e10, -1.3e11, -5.8e10], [2.9e4, -4.5e3, -1.9e3]);
        let b = BodiesSolution::integrate(&[(Body::Moon, moon), (Body::Sun, sun)], DD::from_f64(1e13), 1e-16).unwrap();
        let g = Geodesic::new(&b, Case::parse("all").unwrap());
        for i in 0..200 {
            let f = i as f64;
            let x = [
                DD::from_f64(2.9e7 * (0.3 * f).cos()),
                DD::from_f64(2.9e7 * (0.3 * f).sin()),
                DD::from_f64(1e6 * f - 1e8) / 3.0,
            ];
            let s = b.positions(DD::from_f64(4.9e10 * f)).unwrap();
            assert_eq!(g.potential.eval(&x, &s), g.potential.eval_impl::<false>(&x, &s), "potential {i}");
            let y = [
                DD::from_f64(4.9e10 * f),
                x[0],
                x[1],
                x[2],
                DD::ONE + 1e-9,
                DD::from_f64(1e-5),
                DD::from_f64(-7e-6) / 3.0,
                DD::from_f64(2e-6),
            ];
            let (mut a, mut c) = ([DD::ZERO; 8], [DD::ZERO; 8]);
            g.rhs(DD::ZERO, &y, &mut a);
            g.rhs_impl::<false>(&y, &mut c);
            assert_eq!(a, c, "rhs {i}");
        }
    }

    #[test]
    fn j2_potential_matches_legendre_form() {
        let b = earth_only();
        let p0 = Potential::new(&b, false);
        let p2 = Potential::new(&b, true);
        let s = [DD::ZERO; 9];
        let x = [DD::from_f64(1.0e7), DD::from_f64(2.0e7), DD::from_f64(-1.5e7)];
        let dphi = (p2.eval(&x, &s).0 - p0.eval(&x, &s).0).hi;
        let r = (1.0e14f64 + 4.0e14 + 2.25e14).sqrt();
        let c = -1.5e7 / r;
        let expect = -2.0 * J2_EARTH * b.gm(0).hi * R_EARTH_M * R_EARTH_M * 0.5 * (3.0 * c * c - 1.0) / r.powi(3);
        assert!((dphi / expect - 1.0).abs() < 1e-12, "{dphi} vs {expect}");
    }

    #[test]
    fn initial_u0_satisfies_the_constraint_to_dd_rounding() {
        let b = earth_only();
        let geo = Geodesic::new(&b, Case::parse("j2").unwrap());
        let x = [DD::from_f64(2.96e7), DD::ZERO, DD::from_f64(1e6)];
        let u = [DD::ZERO, DD::from_f64(1.2e-5), DD::from_f64(3e-6)];
        let u0 = geo.solve_u0(DD::ZERO, &x, &u).unwrap();
        let y = [DD::ZERO, x[0], x[1], x[2], u0, u[0], u[1], u[2]];
        assert!(geo.constraint(&y).unwrap().hi.abs() < 1e-30);
    }

    #[test]
    fn rhs_preserves_constraint_for_static_earth() {
        // d/dtau [g(u,u)] = 0 for a static phi: check the RHS's consistency
        let b = earth_only();
        let geo = Geodesic::new(&b, Case::parse("j2").unwrap());
        let x = [DD::from_f64(2.96e7), DD::from_f64(3e5), DD::from_f64(1e6)];
        let u = [DD::from_f64(1e-7), DD::from_f64(1.2e-5), DD::from_f64(3e-6)];
        let u0 = geo.solve_u0(DD::ZERO, &x, &u).unwrap();
        let y = [DD::ZERO, x[0], x[1], x[2], u0, u[0], u[1], u[2]];
        let mut f = [DD::ZERO; 8];
        geo.rhs(DD::ZERO, &y, &mut f);
        let (phi, g) = geo.field(y[0], &y[1..4]).unwrap();
        let uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        let gu = g[0] * u[0] + g[1] * u[1] + g[2] * u[2];
        // d/dtau [ (1+phi) u.u - (1-phi) u0^2 ] with dphi/dtau = grad phi . u
        let du = f[5] * u[0] + f[6] * u[1] + f[7] * u[2];
        let d = gu * (uu + u0 * u0) + (DD::ONE + phi) * du.mul_pow2(2.0) - (DD::ONE - phi) * u0 * f[4] * 2.0;
        let scale = (gu * u0 * u0).hi.abs();
        assert!(d.hi.abs() < 1e-28 * scale, "{} vs scale {}", d.hi, scale);
    }

    #[test]
    fn case_names_parse() {
        for n in CASE_NAMES {
            assert!(Case::parse(n).is_some());
        }
        assert!(Case::parse("jupiter").is_none());
        assert_eq!(Case::parse("all"), Some(Case { moon: true, sun: true, j2: true }));
    }
}
