//! Dilution of precision (GNSS convention), float64, with nalgebra.
//!
//! With e_A the unit line-of-sight vector from the receiver to satellite A
//! (geocentric frame, spatial part of E_A - x), the geometry matrix G has the
//! N rows ( -e_A^T, 1 ) in the unknowns (x, y, z, c dt) (time in metres).
//! Q = (G^T G)^-1 (4x4, by Cholesky: G^T G is symmetric positive definite
//! exactly when G has rank 4) and
//!     GDOP = sqrt(trace Q),  PDOP = sqrt(Q_xx + Q_yy + Q_zz),  TDOP = sqrt(Q_tt).
//! These depend on the directions only, so they are invariant under a
//! rotation of the whole configuration (G -> G diag(R^T, 1), Q -> diag(R, 1)
//! Q diag(R^T, 1), traces of the blocks kept).
//!
//! The differences E_A - x are taken in double-double (absolute times are
//! ~1e13 m), the rest in float64: DOPs are diagnostics, needed to ~1e-12.

use super::batch::Lines;
use super::status::Status;
use crate::dd::DD;
use crate::spacetime::{differences_hi, is_finite, sub, Vec4};
use nalgebra::{Matrix4, Vector4};

/// trace Q above this (GDOP > 1e6) is RankDeficient: G^T G is formed in
/// float64, so its condition (kappa(G)^2) is resolved only below ~1e16, and
/// an exactly singular G comes back with trace Q ~ 1e15 from rounding.
const Q_MAX: f64 = 1e12;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dop {
    pub gdop: f64,
    pub pdop: f64,
    pub tdop: f64,
}

impl Dop {
    pub const NAN: Dop = Dop { gdop: f64::NAN, pdop: f64::NAN, tdop: f64::NAN };
}

/// DOPs from unit lines of sight e_A (receiver -> satellite). Err when N < 4,
/// a direction is not finite, or G^T G is singular (RankDeficient).
pub fn dop_from_directions(e: &[[f64; 3]]) -> Result<Dop, Status> {
    dop_of(e.iter().copied())
}

/// `dop_from_directions` of the directions as they come: G^T G (4 x 4) is
/// summed row by row, G itself never formed (no allocation per receiver).
fn dop_of(e: impl Iterator<Item = [f64; 3]>) -> Result<Dop, Status> {
    let (mut gtg, mut n, mut finite) = (Matrix4::<f64>::zeros(), 0usize, true);
    for v in e {
        finite &= v.iter().all(|c| c.is_finite());
        let row = Vector4::new(-v[0], -v[1], -v[2], 1.0);
        gtg += row * row.transpose();
        n += 1;
    }
    if !finite {
        return Err(Status::NotFinite);
    }
    if n < 4 {
        return Err(Status::RankDeficient);
    }
    let q = gtg.cholesky().ok_or(Status::RankDeficient)?.inverse();
    let (pos, tt) = (q[(0, 0)] + q[(1, 1)] + q[(2, 2)], q[(3, 3)]);
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN counts as singular
    if !(pos >= 0.0 && tt >= 0.0 && pos + tt <= Q_MAX) {
        return Err(Status::RankDeficient);
    }
    Ok(Dop { gdop: (pos + tt).sqrt(), pdop: pos.sqrt(), tdop: tt.sqrt() })
}

/// DOPs at `event` from the emission events E_A (lines of sight to the
/// emission points): `dop_from_events`, the differences E_A - x in lanes
/// (`spacetime::differences_hi`, the same bits).
pub fn dop(event: &Vec4, emissions: &[Vec4]) -> Result<Dop, Status> {
    if !is_finite(event) || !emissions.iter().all(is_finite) {
        return Err(Status::NotFinite);
    }
    // on the stack for the usual counts (no allocation per receiver or candidate)
    let (mut small, mut large) = ([[0.0; 4]; 32], Vec::new());
    let d = if emissions.len() <= small.len() {
        &mut small[..emissions.len()]
    } else {
        large.resize(emissions.len(), [0.0; 4]);
        &mut large[..]
    };
    differences_hi(emissions, event, d);
    dop_of(d.iter().map(direction))
}

/// The unit vector of the spatial part of d = E_A - x (float64).
#[inline]
fn direction(d: &[f64; 4]) -> [f64; 3] {
    let r = (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
    [d[1] / r, d[2] / r, d[3] / r]
}

/// `dop` of the emission events as they come (e.g. float64 points read in
/// place, each as a double-double event).
pub fn dop_from_events(event: &Vec4, emissions: impl Iterator<Item = Vec4> + Clone) -> Result<Dop, Status> {
    if !is_finite(event) || !emissions.clone().all(|ga| is_finite(&ga)) {
        return Err(Status::NotFinite);
    }
    dop_of(emissions.map(|ga| direction(&sub(&ga, event).map(|c| c.hi))))
}

/// Emission events of `lines` at proper times `tau`, then `dop`.
pub fn dop_from(event: &Vec4, lines: &Lines, tau: &[DD]) -> Result<Dop, Status> {
    let g: Vec<Vec4> =
        lines.iter().zip(tau).map(|(l, &t)| l.position(t).map_err(Status::from)).collect::<Result<_, _>>()?;
    dop(event, &g)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle, by hand: receiver at the centre of a regular tetrahedron of
    /// unit directions e_A, so sum e_A = 0 and sum e_A e_A^T = (4/3) I:
    /// G^T G = diag(4/3, 4/3, 4/3, 4), Q = diag(3/4, 3/4, 3/4, 1/4),
    /// GDOP = sqrt(10)/2, PDOP = 3/2, TDOP = 1/2. Tolerance 1e-14 (float64).
    #[test]
    fn regular_tetrahedron_has_the_hand_computed_dops() {
        let s = 1.0 / 3f64.sqrt();
        let e = [[s, s, s], [s, -s, -s], [-s, s, -s], [-s, -s, s]];
        let d = dop_from_directions(&e).unwrap();
        assert!((d.gdop - 10f64.sqrt() / 2.0).abs() <= 1e-14, "{d:?}");
        assert!((d.pdop - 1.5).abs() <= 1e-14 && (d.tdop - 0.5).abs() <= 1e-14, "{d:?}");
        // the same from DD events: satellites 2e7..3.5e7 m away, t ~ 1e13 m
        let x: Vec4 = [DD::from_f64(1.3e13), DD::from_f64(4e6), DD::from_f64(-2e6), DD::from_f64(5e6)];
        let g: Vec<Vec4> = e
            .iter()
            .zip([2e7, 2.5e7, 3e7, 3.5e7])
            .map(|(v, r)| [x[0] - r, x[1] + v[0] * r, x[2] + v[1] * r, x[3] + v[2] * r])
            .collect();
        let d2 = dop(&x, &g).unwrap();
        assert!((d2.gdop - 10f64.sqrt() / 2.0).abs() <= 1e-12, "{d2:?}");
    }

    /// Oracle: invariance. GDOP, PDOP and TDOP of random 5..8-satellite
    /// configurations are unchanged (to 1e-12 relative) by a rotation of
    /// all directions; and coplanar-on-a-cone directions are RankDeficient.
    #[test]
    fn dops_are_rotation_invariant_and_singular_geometry_is_a_status() {
        let mut st = 7u64;
        let mut u = || (crate::tests::splitmix64(&mut st) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        for n in 5..=8 {
            let e: Vec<[f64; 3]> = (0..n)
                .map(|_| {
                    let v = [u(), u(), u()];
                    let r = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    v.map(|c| c / r)
                })
                .collect();
            let (a, b) = (u() * 3.0, u() * 3.0);
            let rot = nalgebra::Rotation3::from_euler_angles(a, b, 0.7 * a - b);
            let er: Vec<[f64; 3]> = e
                .iter()
                .map(|v| {
                    let w = rot * nalgebra::Vector3::new(v[0], v[1], v[2]);
                    [w[0], w[1], w[2]]
                })
                .collect();
            let (d0, d1) = (dop_from_directions(&e).unwrap(), dop_from_directions(&er).unwrap());
            for (p, q) in [(d0.gdop, d1.gdop), (d0.pdop, d1.pdop), (d0.tdop, d1.tdop)] {
                assert!((p - q).abs() <= 1e-12 * p, "n {n}: {d0:?} vs {d1:?}");
            }
        }
        // four directions on one cone around z (rows (-e, 1) dependent)
        let c: Vec<[f64; 3]> = (0..5)
            .map(|i| {
                let ph = i as f64 * 1.3;
                [0.8 * ph.cos(), 0.8 * ph.sin(), 0.6]
            })
            .collect();
        assert_eq!(dop_from_directions(&c), Err(Status::RankDeficient));
        assert_eq!(dop_from_directions(&c[..3]), Err(Status::RankDeficient));
        assert_eq!(dop_from_directions(&[[f64::NAN, 0.0, 1.0]; 4]), Err(Status::NotFinite));
    }
}
