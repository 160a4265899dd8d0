//! Bancroft's closed form: in float64, the events x on the past light cones
//! of N >= 4 emission events E_A, in the least-squares sense; the starts of
//! the all-in-view least squares (`least_squares`).
//!
//! Relative to an origin o near the E_A, with y = x - o and h_A = E_A - o,
//! the equations eta(y - h_A, y - h_A) = 0 read
//! eta(h_A, y) = alpha_A + L, alpha_A = eta(h_A, h_A) / 2, L = eta(y, y) / 2.
//! Least squares y = p + L q (p = M^+ alpha, q = M^+ 1, rows of M the
//! lowered h_A), then eta(q, q) L^2 + 2 (eta(p, q) - 1) L + eta(p, p) = 0
//! (its real part -b/a when the discriminant is negative, the least-squares
//! sense of noisy data). The candidates are the finite roots.
//!
//! Two factorisations of the N x 4 matrix M:
//! - `bancroft`: faer's column-pivoted QR, which decides the rank
//!   (`RANK_TOL`); the least squares' start when TX gives none;
//! - `bancroft_fast`: nalgebra's Householder QR of M with its four columns
//!   fixed at compile time, ~0.2 us for N = 15 against ~1 us for faer's,
//!   whose set-up dominates at this size; the start for N > 4. Without
//!   pivoting it gives no candidate when a diagonal entry of R falls below
//!   `FAST_RANK_TOL` of the largest (the caller then takes the other start).
//!
//! Either is backward stable: a candidate's error is ~kappa(M) eps |h|
//! (~1e-8 m for GNSS geometries), which the least squares' first steps
//! remove.

use super::least_squares::RANK_TOL;
use crate::dd::DD;
use crate::spacetime::{differences_hi, is_finite, Vec4};
use faer::prelude::*;
use faer::Mat;
use nalgebra::{Dyn, OMatrix, U2, U4};

/// `bancroft_fast` gives no candidate when min |R_kk| <= this times max |R_kk|.
pub const FAST_RANK_TOL: f64 = 1e-10;

/// Minkowski product in float64.
fn eta64(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    -a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// An origin o near the emission events E_A and h_A = E_A - o in float64
/// (one double-double pass: E_A - E_1 rounded, the rest float64; each h_A
/// is within ~eps |h_A| of the exact difference). o is off the affine hull
/// of the E_A (with o = E_A a row of M vanishes, with o at the centroid the
/// rows sum to zero): the centroid moved back in time by the
/// configuration's size.
pub struct Rows {
    pub o: Vec4,
    pub h: Vec<[f64; 4]>,
}

impl Rows {
    pub fn new(g: &[Vec4]) -> Rows {
        let Some(g0) = g.first() else { return Rows { o: [DD::NAN; 4], h: vec![] } };
        let mut e = vec![[0.0; 4]; g.len()];
        differences_hi(g, g0, &mut e);
        let n = e.len() as f64;
        let c: [f64; 4] = std::array::from_fn(|k| e.iter().map(|ea| ea[k]).sum::<f64>() / n);
        let size = e.iter().fold(0.0f64, |m, ea| (0..4).fold(m, |m, k| m.max((ea[k] - c[k]).abs())));
        let off = [c[0] - (size + 1.0), c[1], c[2], c[3]];
        let h = e.iter().map(|ea| std::array::from_fn(|k| ea[k] - off[k])).collect();
        Rows { o: std::array::from_fn(|k| g0[k] + off[k]), h }
    }

    /// The event o + y.
    pub fn event(&self, y: &[f64; 4]) -> Vec4 {
        std::array::from_fn(|k| self.o[k] + y[k])
    }
}

/// Row a of M (h_A lowered) and of the right-hand sides (alpha_A, 1).
fn row(h: &[f64; 4]) -> ([f64; 4], [f64; 2]) {
    ([-h[0], h[1], h[2], h[3]], [eta64(h, h) / 2.0, 1.0])
}

/// The finite offsets y = p + L q for the roots L of the quadratic.
fn candidates(p: [f64; 4], q: [f64; 4]) -> Vec<[f64; 4]> {
    let (a, b, c) = (eta64(&q, &q), eta64(&p, &q) - 1.0, eta64(&p, &p));
    let disc = b * b - a * c;
    let lams: Vec<f64> = if a == 0.0 {
        vec![-c / (2.0 * b)]
    } else if disc < 0.0 {
        vec![-b / a]
    } else {
        // no cancellation: qq = -(b + sign(b) sqrt(disc)); roots qq / a and c / qq
        let qq = -(b + b.signum() * disc.sqrt());
        vec![qq / a, c / qq]
    };
    lams.into_iter()
        .map(|l| std::array::from_fn(|k| p[k] + l * q[k]))
        .filter(|y: &[f64; 4]| y.iter().all(|v| v.is_finite()))
        .collect()
}

/// The candidates by faer's column-pivoted QR (none when M has rank < 4
/// to `RANK_TOL`).
pub fn bancroft(g: &[Vec4]) -> Vec<Vec4> {
    let rows = Rows::new(g);
    let (h, n) = (&rows.h, rows.h.len());
    let mut m = Mat::<f64>::zeros(n, 4);
    let mut rhs = Mat::<f64>::zeros(n, 2);
    for (a, ha) in h.iter().enumerate() {
        let (ma, ba) = row(ha);
        (0..4).for_each(|k| m.write(a, k, ma[k]));
        (0..2).for_each(|k| rhs.write(a, k, ba[k]));
    }
    let qr = m.col_piv_qr();
    let r = qr.compute_thin_r();
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN diagonal counts as rank-deficient
    if !(r.read(3, 3).abs() > RANK_TOL * r.read(0, 0).abs()) {
        return vec![];
    }
    qr.solve_lstsq_in_place(rhs.as_mut());
    let y = candidates([0, 1, 2, 3].map(|k| rhs.read(k, 0)), [0, 1, 2, 3].map(|k| rhs.read(k, 1)));
    y.iter().map(|y| rows.event(y)).filter(is_finite).collect()
}

/// The candidates' offsets y from `rows.o` (x = o + y) by nalgebra's
/// Householder QR (none when a diagonal entry of R is below
/// `FAST_RANK_TOL` of the largest, or N < 4).
pub fn bancroft_fast(rows: &Rows) -> Vec<[f64; 4]> {
    if rows.h.len() < 4 {
        return vec![];
    }
    let mb: Vec<([f64; 4], [f64; 2])> = rows.h.iter().map(row).collect();
    let m = OMatrix::<f64, Dyn, U4>::from_fn(mb.len(), |a, k| mb[a].0[k]);
    let mut rhs = OMatrix::<f64, Dyn, U2>::from_fn(mb.len(), |a, k| mb[a].1[k]);
    let qr = m.qr();
    let r = qr.r();
    let diag = [0, 1, 2, 3].map(|k| r[(k, k)].abs());
    let (lo, hi) = diag.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &d| (lo.min(d), hi.max(d)));
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN diagonal gives no candidate
    if !(lo > FAST_RANK_TOL * hi) {
        return vec![];
    }
    qr.q_tr_mul(&mut rhs);
    let Some(x) = r.fixed_view::<4, 4>(0, 0).solve_upper_triangular(&rhs.fixed_rows::<4>(0)) else {
        return vec![];
    };
    candidates([0, 1, 2, 3].map(|k| x[(k, 0)]), [0, 1, 2, 3].map(|k| x[(k, 1)]))
}
