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
//! - `bancroft_fast`: an unpivoted Householder QR of M written out for its
//!   four columns, ~3.1k instructions for N = 15 against ~4.9k for
//!   nalgebra's generic `Dyn x 4` QR and more for faer's, whose set-up
//!   dominates at this size; the start for N > 4. Without pivoting it
//!   gives no candidate when a diagonal entry of R falls below
//!   `FAST_RANK_TOL` of the largest (the caller then takes the other start).
//!
//! Either is backward stable: a candidate's error is ~kappa(M) eps |h|
//! (at most 2.6e-3 m for `bancroft` and 2e-4 m for `bancroft_fast` over
//! the random configurations of their test), which the least squares'
//! first steps remove.

use super::least_squares::RANK_TOL;
use crate::dd::DD;
use crate::spacetime::{differences_hi, is_finite, Vec4};
use faer::prelude::*;
use faer::Mat;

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
pub(super) fn row(h: &[f64; 4]) -> ([f64; 4], [f64; 2]) {
    ([-h[0], h[1], h[2], h[3]], [eta64(h, h) / 2.0, 1.0])
}

/// The finite offsets y = p + L q for the roots L of the quadratic.
pub(super) fn candidates(p: [f64; 4], q: [f64; 4]) -> Vec<[f64; 4]> {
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

/// The candidates' offsets y from `rows.o` (x = o + y) by Householder QR of
/// [M | alpha 1] (none when a diagonal entry of R is below `FAST_RANK_TOL`
/// of the largest, or N < 4).
///
/// Unpivoted Householder reflections applied to the two right-hand sides
/// as they are made (Q is never formed), then back substitution on the 4 x
/// 4 R: backward stable as any Householder QR. Written out because the
/// generic route (nalgebra's `QR` of a `Dyn x 4` matrix, then `q_tr_mul`
/// and the triangular solve) cost ~4.9k instructions for N = 15, ~7 % of
/// an all-in-view user, this ~3.1k (docs/design.md).
pub fn bancroft_fast(rows: &Rows) -> Vec<[f64; 4]> {
    if rows.h.len() < 4 {
        return vec![];
    }
    // row A: M's row, then the right-hand sides (alpha_A, 1)
    let mut a: Vec<[f64; 6]> = rows
        .h
        .iter()
        .map(|h| {
            let (m, b) = row(h);
            [m[0], m[1], m[2], m[3], b[0], b[1]]
        })
        .collect();
    let mut diag = [0.0f64; 4];
    for k in 0..4 {
        // the reflection that maps column k below row k - 1 to (alpha, 0, ..): v = x - alpha e_1 with
        // alpha = -sign(x_0) |x| (no cancellation in v_0), v^T v = -2 alpha v_0
        let norm = a[k..].iter().fold(0.0f64, |s, r| s + r[k] * r[k]).sqrt();
        let alpha = if a[k][k] >= 0.0 { -norm } else { norm };
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN column gives no candidate
        if !(norm > 0.0) {
            return vec![];
        }
        a[k][k] -= alpha; // column k below row k - 1 is v now
        diag[k] = alpha;
        let scale = -1.0 / (alpha * a[k][k]); // 2 / v^T v
                                              // v . column j for every j at once (six lanes), applied to the columns right of k only
        let mut dots = [0.0f64; 6];
        for r in &a[k..] {
            (0..6).for_each(|j| dots[j] += r[k] * r[j]);
        }
        let f: [f64; 6] = std::array::from_fn(|j| if j > k { dots[j] * scale } else { 0.0 });
        for r in a[k..].iter_mut() {
            let v = r[k];
            (0..6).for_each(|j| r[j] -= f[j] * v);
        }
    }
    let (lo, hi) = diag.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &d| (lo.min(d.abs()), hi.max(d.abs())));
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN diagonal gives no candidate
    if !(lo > FAST_RANK_TOL * hi) {
        return vec![];
    }
    // R x = (Q^T b)[..4] for both right-hand sides, R's diagonal the alphas
    let mut x = [[0.0f64; 2]; 4];
    for i in (0..4).rev() {
        for c in 0..2 {
            let s = (i + 1..4).fold(a[i][4 + c], |s, k| s - a[i][k] * x[k][c]);
            x[i][c] = s / diag[i];
        }
    }
    candidates(x.map(|r| r[0]), x.map(|r| r[1]))
}
