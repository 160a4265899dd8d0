//! All-in-view location: the event from N >= 4 emission events by least
//! squares on the light-cone equations (Gauss–Newton), double-double
//! iterate, float64 factorisation.
//!
//! For emission events E_A = X_A(tau^A), A = 1..N, the residual of an event
//! x = (t, x_vec) is
//!     r_A(x) = (t - t_A) - |x_vec - x_A_vec|     (metres),
//! zero exactly when E_A lies on the past light cone of x. We minimise
//! S(x) = sum_A r_A^2. The Jacobian dr_A/dx has the rows
//!     ( 1, -n_A ),     n_A = (x_vec - x_A_vec) / |x_vec - x_A_vec|,
//! the unit vector from the emission point to the receiver. One
//! Gauss–Newton step solves min_dx |J dx + r|_2 and sets x <- x + dx.
//!
//! Precision split. The differences x - E_A, |x_vec - x_A_vec| and r_A are
//! double-double at a centre c (t ~ 1e13 m, so float64 would leave ~1e-3
//! m); at c + y for a float64 offset y the residuals are float64 work,
//! r_A(c) + y^0 - (2 d_A . y + |y|^2) / (|d_A + y| + rho_A) with d_A = c -
//! x_A, exact to a few eps |y| (`Centre::at`); the centre moves to the
//! iterate when |y| passes `RECENTRE_M`, so that error stays <~ 1e-19 m,
//! but only once a step is below `RECENTRE_STEP_M` (or |y| passes
//! `RECENTRE_FAR_M`): the first steps from TX's root on four satellites are
//! often kilometres, and residuals good to ~eps |y| (~1e-11 m) steer them as
//! well as double-double ones, so each of them does not cost a
//! double-double pass.
//! J and the step are float64. A well-conditioned J steps by the
//! semi-normal equations J^T J z = -J(x)^T r(x) with the gradient at the
//! current iterate: G = J^T J is formed by hand (4 x 4) and factored by
//! faer's Cholesky (`cholesky_in_place`, ~90 ns against ~960 ns for faer's
//! column-pivoted QR of the N x 4 J), accepted when a rigorous bound puts
//! kappa(J) below 1e6 (`SEMI_NORMAL_TOL`), so a factorisation may serve
//! several steps (`REUSE_SEMI_REL`). Any other J is factored by faer's
//! column-pivoted Householder QR (`Mat::col_piv_qr`), which decides the rank
//! (`RANK_TOL`) and steps by faer's `solve_lstsq_in_place` of a J formed at
//! the iterate. The step is a correction: a relative error
//! delta in it (<= kappa^2 eps <= 1e-4 for the normal equations) only turns
//! quadratic (zero-residual) convergence into linear
//! convergence with rate delta, while the fixed point, J^T r(x) = 0, is set
//! by the residuals alone. So the converged event is as accurate as the
//! residual, ~1e-19 m, for any kappa(J) well below 1e16 (`RANK_TOL`
//! refuses kappa > 1e12), plus the float64 rounding of the gradient J^T r,
//! ~kappa eps |r|: the iterate stops within ~1e-12 m of the fixed point
//! when inconsistent emission coordinates leave kilometre residuals (the
//! paper direction with perturbed lines), within ~1e-19 m for exact ones.
//!
//! Stopping. After a step dx (float64, added to the offset y of the iterate):
//! - |dx|_inf <= `STEP_TOL` (|x|_inf + 1) (~1e-17 m at t ~ 1e13 m): converged;
//! - otherwise a step that lowers S by more than its float64 resolution
//!   (`S_REL`) is taken;
//! - a step that leaves S unchanged to `S_FLAT` is below what S can judge
//!   (near the minimum S changes by |J dx|^2 only, so S locates it to
//!   ~sqrt(eps) |r| alone): it is taken, and the solve ends when it did not
//!   contract to half the previous step (Gauss–Newton steps contract
//!   linearly with rate ~ |r| x curvature ~ 1e-10 for |r| ~ 1 m; steps made
//!   of the float64 solve's rounding, ~kappa(J) 1e-16 |r|, do not);
//! - a semi-normal step whose successor, predicted from the rate of the
//!   last two steps, is below kappa(J) eps |r|_2 (the bound of
//!   `normal_factor`) ends the solve (`below_noise`): the steps beyond it
//!   would be the gradient's rounding (with kilometre residuals this saves
//!   the two or three rounding steps the contraction test needs to see);
//!   both steps must come from double-double residuals;
//! - a step that increases S is halved up to `HALVINGS` times; if no
//!   halving lowers S the iterate is at the resolution of S: converged, x
//!   kept;
//! - at most `MAX_ITER` steps, then NoConvergence.
//!
//! Start. With N > 4, Bancroft's closed form on all N equations in float64
//! (`bancroft::bancroft_fast`, <= ~2e-4 m from its own solution, and already
//! closer to the least-squares event than a 4-satellite root), the
//! candidate with the smaller S when a float64 S tells them apart for
//! sure, at a float64 centre (`Centre::coarse`: no double-double pass for
//! the first, long steps; the double-double centre replaces it once a step
//! is below `RECENTRE_STEP_M`, and no solve ends on float64 residuals).
//! Otherwise (N = 4, or no such candidate) TX (`tx::locate`) on the first
//! four emission events. With N > 4 and both TX roots admissible, the
//! root with the smaller S over all N satellites starts (the extra
//! satellites decide; the rule only breaks an exact tie); with N = 4 both
//! roots have S = 0 and `tx::choose` with the caller's `RootRule` decides,
//! with TX's statuses (TwoAdmissible, Ambiguous). When TX gives no event
//! (no real solution, none admissible, chi zero), a float64 Bancroft
//! solution of all N equations by faer's pivoted QR (`bancroft::bancroft`)
//! starts (the candidate with the smaller S); its ~1e-8 m error is removed
//! by the first steps.
//!
//! Statuses: Ok, TwoAdmissible (N = 4 and the rule chose between two exact
//! roots), Ambiguous (N = 4, the rule could not), NotFinite, OutsideSpan
//! (world-line evaluation), RankDeficient (J has rank < 4 to `RANK_TOL`,
//! or N < 4), NoConvergence, or TX's failure code when neither TX nor
//! Bancroft gives a start. A failed element carries NaN.
//!
//! Bits: the same for any thread count and chunk size (each element is
//! computed alone). faer selects SIMD kernels at run time, so the float64
//! step, hence the last bits of the event (~1e-19 m), may differ between
//! CPUs.

use super::bancroft::{bancroft, bancroft_fast, Rows};
use super::batch::Lines;
use super::centre::Centre;
use super::status::Status;
use super::tx::{choose, locate, Location, RootRule};
use crate::dd::DD;
use crate::spacetime::{is_finite, norm3, sub, Vec4};
use crate::worldline::positions_of;
use faer::linalg::solvers::ColPivQr;
use faer::prelude::*;
use faer::Mat;

/// Linearisations (Gauss–Newton steps) at most.
pub const MAX_ITER: usize = 20;
/// Relative step tolerance: about 80 u^2 (u^2 = 2^-106).
pub const STEP_TOL: f64 = 1e-30;
/// J is rank-deficient when |R_44| <= RANK_TOL |R_11| in the column-pivoted
/// QR (a lower bound on kappa(J) above 1e12).
pub const RANK_TOL: f64 = 1e-12;
/// Step halvings tried when a step increases S.
pub const HALVINGS: usize = 30;
/// A step makes progress when it lowers S by more than this relative
/// amount (4 ulp: S is a float64 sum of the rounded r_A^2).
const S_REL: f64 = 4.0 * f64::EPSILON;
/// A full step that changes S by less than this relative amount is at the
/// resolution of S (noise-level step): no halvings, converged.
const S_FLAT: f64 = 1e-12;

/// Offsets from the double-double centre beyond this (m, any component)
/// move the centre: below it the float64 residuals at the offset are exact
/// to a few eps |y| <~ 1e-19 m (`Centre::at`).
const RECENTRE_M: f64 = 1e-3;
/// Steps longer than this (m) do not move the centre (the iterate is still
/// far from the solution; its residuals are good to a few eps |y|) ...
const RECENTRE_STEP_M: f64 = 1.0;
/// ... unless the offset passes this (m): eps |y| stays below ~1e-10 m.
const RECENTRE_FAR_M: f64 = 1e6;
/// faer's solve uses a factorisation only while the iterate has moved by
/// less than this times the shortest emission distance since J was formed:
/// its rows (1, -n_A) are then the current ones to 1e-16 relative, so the
/// fixed point J^T r = 0 is the same to float64 precision.
const REUSE_REL: f64 = 1e-16;
/// The semi-normal step (its gradient always the current one) reuses a
/// factorisation while the iterate has moved by less than this times the
/// shortest emission distance: J^T J then differs by <= ~2e-7 kappa(J)^2
/// relative, which slows the linear convergence (rate ~ |r| / rho from the
/// residuals' curvature anyway) by about as much for kappa(J) ~ 30.
const REUSE_SEMI_REL: f64 = 1e-7;
/// A step longer than this (m) that is more than half the previous one
/// with an older factorisation refactors (steps made of float64 rounding,
/// ~kappa(J) 1e-16 |r|, are far shorter).
const CONTRACT_M: f64 = 1e-6;

const NAN4: Vec4 = [DD::NAN; 4];

/// One all-in-view fix.
#[derive(Clone, Debug)]
pub struct LsqFix {
    /// The event (NaN when the element failed).
    pub event: Vec4,
    /// Post-fit residuals r_A (metres, float64), in input order.
    pub residuals: Vec<f64>,
    /// Gauss–Newton steps used.
    pub iterations: u8,
    pub status: Status,
}

impl LsqFix {
    fn failed(n: usize, iterations: usize, status: Status) -> LsqFix {
        LsqFix { event: NAN4, residuals: vec![f64::NAN; n], iterations: iterations as u8, status }
    }
}

/// r_A(x) = (t - t_A) - |x_vec - x_A_vec| in double-double.
pub fn residuals(x: &Vec4, g: &[Vec4]) -> Vec<DD> {
    g.iter()
        .map(|ga| {
            let d = sub(x, ga);
            d[0] - norm3(&d)
        })
        .collect()
}

/// S = sum r_A^2 in float64 (a merit value; each r_A is already DD-accurate).
fn sum_sq(r: &[DD]) -> f64 {
    r.iter().map(|v| v.hi * v.hi).sum()
}

/// J with rows (1, -n_A), factored.
pub(crate) enum Factored {
    /// L of G = J^T J = L L^T (lower: `l[i][j]`, j <= i) and the bound
    /// kappa(J) <= 1e6 of `normal_factor`: semi-normal steps.
    Normal([[f64; 4]; 4], f64),
    /// faer's column-pivoted QR of J: steps by its least-squares solve.
    Qr(ColPivQr<f64>),
}

impl Factored {
    /// Steps by the semi-normal equations (see `REUSE_SEMI_REL`).
    pub(crate) fn semi_normal(&self) -> bool {
        matches!(self, Factored::Normal(..))
    }
}

/// kappa(J) at most 1/SEMI_NORMAL_TOL = 1e6 (by `normal_factor`'s bound):
/// steps by the semi-normal equations L L^T z = -J(x)^T r(x) with the
/// gradient at the current iterate, so that an older factorisation only
/// preconditions: the fixed point J^T r = 0 is the current J's, and the rate
/// of convergence grows by the relative change of J since it was factored
/// (plus the normal equations' error ~kappa^2 eps <= 1e-4); any other J is
/// solved by faer's Q^T r of a J factored at the iterate itself.
const SEMI_NORMAL_TOL: f64 = 1e-6;

/// J with rows (1, -n_A), column-major.
fn jacobian(n: &[[f64; 3]]) -> Mat<f64> {
    Mat::<f64>::from_fn(n.len(), 4, |a, k| if k == 0 { 1.0 } else { -n[a][k - 1] })
}

/// G = J^T J of the rows (1, -n_A), its lower triangle, column-major.
fn gram(n: &[[f64; 3]]) -> [f64; 16] {
    let mut g = [0.0f64; 16];
    for na in n {
        let row = [1.0, -na[0], -na[1], -na[2]];
        for j in 0..4 {
            for i in j..4 {
                g[j * 4 + i] += row[i] * row[j];
            }
        }
    }
    g
}

/// L of J^T J = L L^T by faer's Cholesky and the bound on kappa(J), or None
/// when it fails or kappa(J) may exceed 1/SEMI_NORMAL_TOL. The bound: kappa_2(J)^2 = kappa_2(G) <=
/// trace(G) ||L^-1||_F^2 (||G||_2 <= trace G for G >= 0, and ||G^-1||_2 =
/// ||L^-1||_2^2 <= ||L^-1||_F^2), with L^-1 by forward substitution; rounding
/// moves it by ~kappa^2 eps relative, far inside the factor-2 margin the cut
/// leaves to the QR path (which decides ranks exactly as before).
fn normal_factor(n: &[[f64; 3]]) -> Option<([[f64; 4]; 4], f64)> {
    use faer::linalg::cholesky::llt::compute::{cholesky_in_place, LltRegularization};
    let mut g = gram(n);
    let trace = g[0] + g[5] + g[10] + g[15];
    // faer's scratch for a 4 x 4 Cholesky: 640 bytes aligned to 128
    let mut mem = [0u8; 1024];
    let stack = faer::dyn_stack::PodStack::new(&mut mem);
    let m = faer::mat::from_column_major_slice_mut::<f64>(&mut g, 4, 4);
    cholesky_in_place(m, LltRegularization::default(), faer::Parallelism::None, stack, Default::default()).ok()?;
    let l: [[f64; 4]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| if j <= i { g[j * 4 + i] } else { 0.0 }));
    // ||L^-1||_F^2, column by column: L y = e_k
    let inv_sq: f64 = (0..4)
        .map(|k| solve_lower(&l, std::array::from_fn(|i| if i == k { 1.0 } else { 0.0 })))
        .map(|y| y.iter().map(|v| v * v).sum::<f64>())
        .sum();
    let kappa_sq = trace * inv_sq;
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN fails the cut
    if !(kappa_sq <= 0.5 / (SEMI_NORMAL_TOL * SEMI_NORMAL_TOL)) {
        return None;
    }
    Some((l, kappa_sq.sqrt()))
}

/// w with L w = b, L lower triangular (`l[i][j]`, j <= i), by forward substitution.
fn solve_lower(l: &[[f64; 4]; 4], b: [f64; 4]) -> [f64; 4] {
    let mut w = [0.0; 4];
    for i in 0..4 {
        w[i] = (b[i] - (0..i).map(|k| l[i][k] * w[k]).sum::<f64>()) / l[i][i];
    }
    w
}

/// x with L^T x = w, by back substitution.
fn solve_lower_transposed(l: &[[f64; 4]; 4], w: [f64; 4]) -> [f64; 4] {
    let mut x = [0.0; 4];
    for i in (0..4).rev() {
        x[i] = (w[i] - (i + 1..4).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    x
}

/// Factors J with rows (1, -n_A) (see `Factored`), or Err(RankDeficient)
/// when it has rank < 4 (to `RANK_TOL`, by the column-pivoted QR).
pub(crate) fn factor(n: &[[f64; 3]]) -> Result<Factored, Status> {
    if let Some((l, kappa)) = normal_factor(n) {
        return Ok(Factored::Normal(l, kappa));
    }
    let qr = jacobian(n).col_piv_qr();
    let r = qr.compute_thin_r();
    let (d0, d3) = (r.read(0, 0).abs(), r.read(3, 3).abs());
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN diagonal counts as rank-deficient
    if !(d3 > RANK_TOL * d0) {
        return Err(Status::RankDeficient);
    }
    Ok(Factored::Qr(qr))
}

/// The Gauss–Newton step for residuals r and unit vectors n at the
/// iterate: min |J dx + r| for the factored J (see `SEMI_NORMAL_TOL`).
pub(crate) fn gn_step(f: &Factored, r: &[f64], n: &[[f64; 3]]) -> Result<[f64; 4], Status> {
    let dx = match f {
        Factored::Normal(l, _) => {
            // b = -J^T r; L w = b; L^T dx = w
            let mut b = [0.0; 4];
            for (na, ra) in n.iter().zip(r) {
                b[0] -= ra;
                for k in 0..3 {
                    b[k + 1] += na[k] * ra;
                }
            }
            solve_lower_transposed(l, solve_lower(l, b))
        }
        Factored::Qr(qr) => faer_solve(qr, r),
    };
    if dx.iter().all(|v| v.is_finite()) {
        Ok(dx)
    } else {
        Err(Status::NotFinite)
    }
}

/// min |J dx + r| by faer's least-squares solve (Q^T r, then R).
fn faer_solve(qr: &ColPivQr<f64>, r: &[f64]) -> [f64; 4] {
    let mut rhs = Mat::<f64>::from_fn(r.len(), 1, |a, _| -r[a]);
    qr.solve_lstsq_in_place(rhs.as_mut());
    [rhs.read(0, 0), rhs.read(1, 0), rhs.read(2, 0), rhs.read(3, 0)]
}

/// The step by faer's least-squares solve alone (the oracle of the
/// semi-normal step in the tests), its J from the unit vectors `n`.
#[cfg(test)]
pub(crate) fn faer_step(n: &[[f64; 3]], r: &[f64]) -> [f64; 4] {
    faer_solve(&jacobian(n).col_piv_qr(), r)
}

fn add_f64(x: &Vec4, dx: &[f64; 4], s: f64) -> Vec4 {
    std::array::from_fn(|k| x[k] + dx[k] * s)
}

/// The starting centre and the status it carries (see the module docs).
fn start(g: &[Vec4], rule: &RootRule) -> Result<(Centre, Status), Status> {
    if g.len() > 4 {
        if let Some(cen) = fast_start(g) {
            return Ok((cen, Status::Ok));
        }
    }
    let loc = locate(&[g[0], g[1], g[2], g[3]]);
    if loc.base == Status::Ok && loc.admissible == [true, true] && !loc.double_root && g.len() > 4 {
        // the root a float64 S tells apart for sure needs no double-double pass
        let ([s0, b0], [s1, b1]) = (sum_sq_bound(&loc.roots[0], g), sum_sq_bound(&loc.roots[1], g));
        if s0 + b0 < s1 - b1 {
            return Ok((Centre::new(loc.roots[0], g), Status::Ok));
        }
        if s1 + b1 < s0 - b0 {
            return Ok((Centre::new(loc.roots[1], g), Status::Ok));
        }
        // the centres' residuals are those of `residuals`: S of each root
        let [c0, c1] = loc.roots.map(|x| Centre::new(x, g));
        let (s0, s1) = (sum_sq(&c0.r), sum_sq(&c1.r));
        if s0 < s1 {
            return Ok((c0, Status::Ok));
        }
        if s1 < s0 {
            return Ok((c1, Status::Ok));
        }
    }
    let (x, st) = start_event(g, &loc, rule)?;
    Ok((Centre::new(x, g), st))
}

/// With N > 4: the coarse centre at the candidate of `bancroft_fast` with
/// the smaller S, when a float64 S tells the two apart for sure (None: the
/// TX start decides).
fn fast_start(g: &[Vec4]) -> Option<Centre> {
    let rows = Rows::new(g);
    let y = match bancroft_fast(&rows).as_slice() {
        [y] => *y,
        [y0, y1] => {
            let ([s0, b0], [s1, b1]) = (sum_sq_rows(y0, &rows.h), sum_sq_rows(y1, &rows.h));
            if s0 + b0 < s1 - b1 {
                *y0
            } else if s1 + b1 < s0 - b0 {
                *y1
            } else {
                return None;
            }
        }
        _ => return None,
    };
    Some(Centre::coarse(&rows, &y))
}

/// S at o + y from the rows h_A = E_A - o, in float64, and a bound on its
/// error from the exact S (`sum_sq_within`, one float64 sum): with d = y -
/// h_A, each r_A = d^0 - |d_vec| is within e_A = 8 eps (|h_A| + |y|) (the
/// rows' rounding, then the float64 work).
fn sum_sq_rows(y: &[f64; 4], h: &[[f64; 4]]) -> [f64; 2] {
    let size = |v: &[f64; 4]| v.iter().fold(0.0f64, |m, c| m + c.abs());
    let terms = h.iter().map(|ha| {
        let d: [f64; 4] = std::array::from_fn(|k| y[k] - ha[k]);
        let r = d[0] - (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
        (r, 8.0 * f64::EPSILON * (size(ha) + size(y)))
    });
    sum_sq_within(terms, h.len(), 1.0)
}

/// S of the event x in float64 and a bound on its difference from
/// `sum_sq` of the double-double residuals. With d = x - E_A rounded from
/// double-double (1 ulp), r_A = d^0 - |d_vec| is within e_A = 4 eps
/// (|d^0| + |d_vec|) of the double-double r_A, and two float64 sums of N
/// squares are compared (`sum_sq_within`).
fn sum_sq_bound(x: &Vec4, g: &[Vec4]) -> [f64; 2] {
    let terms = g.iter().map(|ga| {
        let d = sub(x, ga).map(|c| c.hi);
        let dist = (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
        (d[0] - dist, 4.0 * f64::EPSILON * (d[0].abs() + dist))
    });
    sum_sq_within(terms, g.len(), 2.0)
}

/// S = sum r_A^2 in float64 of residuals r_A each within e_A of its exact
/// value, and a bound on the error: each square within 2 |r_A| e_A + e_A^2,
/// plus `sums` float64 sums of the N squares rounding by at most N eps S
/// each; the bound doubles all of that. `terms`: (r_A, e_A).
fn sum_sq_within(terms: impl Iterator<Item = (f64, f64)>, n: usize, sums: f64) -> [f64; 2] {
    let (mut s, mut b) = (0.0, 0.0);
    for (r, e) in terms {
        s += r * r;
        b += 2.0 * r.abs() * e + e * e;
    }
    [s, 2.0 * (b + sums * n as f64 * f64::EPSILON * s)]
}

/// The start without two admissible roots to tell apart by S: TX's choice, or Bancroft.
fn start_event(g: &[Vec4], loc: &Location, rule: &RootRule) -> Result<(Vec4, Status), Status> {
    let n = g.len();
    let (x, st) = choose(loc, rule);
    if is_finite(&x) {
        let st = if n == 4 && st == Status::TwoAdmissible { st } else { Status::Ok };
        return Ok((x, st));
    }
    if n == 4 && st == Status::Ambiguous {
        return Err(st);
    }
    let best = bancroft(g).into_iter().map(|x| (sum_sq(&residuals(&x, g)), x)).min_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((s, x)) if s.is_finite() => Ok((x, Status::Ok)),
        _ => Err(if st == Status::Degenerate { Status::RankDeficient } else { st }),
    }
}

/// The step just taken (double-double residuals) leaves the iterate at the
/// noise floor of the float64 step: the next step, predicted from the
/// linear rate step / prev_step, is below kappa(J) eps |r|_2 (the rounding
/// of the gradient J^T r, which the steps beyond it are made of). Only for
/// the semi-normal steps, whose kappa bound is known.
fn below_noise(f: &Factored, step: f64, prev_step: f64, s: f64) -> bool {
    match f {
        Factored::Normal(_, kappa) => {
            prev_step.is_finite() && step * step <= prev_step * kappa * f64::EPSILON * s.sqrt()
        }
        Factored::Qr(_) => false,
    }
}

/// S = sum r_A^2 of float64 residuals.
fn sum_sq64(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

/// The iterate c + y: its double-double centre, float64 offset, residuals
/// and unit vectors there, and S.
struct Iterate {
    cen: Centre,
    y: [f64; 4],
    r: Vec<f64>,
    n: Vec<[f64; 3]>,
    s: f64,
}

impl Iterate {
    fn at_centre(cen: Centre) -> Iterate {
        let k = cen.d.len();
        let mut x = Iterate { cen, y: [0.0; 4], r: vec![0.0; k], n: vec![[0.0; 3]; k], s: 0.0 };
        x.at_offset_zero();
        x
    }

    /// The iterate at its centre itself (y = 0): residuals, unit vectors and S there.
    fn at_offset_zero(&mut self) {
        self.y = [0.0; 4];
        self.cen.at(&self.y, &mut self.r, &mut self.n);
        self.s = sum_sq64(&self.r);
    }

    /// Some component of the offset y is beyond `lim` (m).
    fn offset_past(&self, lim: f64) -> bool {
        self.y.iter().any(|v| v.abs() > lim)
    }

    /// The event c + y in double-double.
    fn event(&self) -> Vec4 {
        add_f64(&self.cen.c, &self.y, 1.0)
    }

    /// Move to the offset y (its residuals r, unit vectors n, S already
    /// evaluated) after a step of length `step`; past `RECENTRE_M` the
    /// centre moves there (one double-double pass) once the steps are short
    /// (see the module docs).
    fn take(&mut self, y: [f64; 4], step: f64, r: &mut Vec<f64>, n: &mut Vec<[f64; 3]>, s: f64, g: &[Vec4]) {
        self.y = y;
        std::mem::swap(&mut self.r, r);
        std::mem::swap(&mut self.n, n);
        self.s = s;
        if self.offset_past(RECENTRE_FAR_M)
            || (step <= RECENTRE_STEP_M && (!self.cen.exact || self.offset_past(RECENTRE_M)))
        {
            self.recentre(g);
        }
    }

    /// The centre moved to the iterate (one double-double pass).
    fn recentre(&mut self, g: &[Vec4]) {
        let c = self.event();
        self.cen.move_to(c, g);
        self.at_offset_zero();
    }

    /// The result at this iterate; its residuals in double-double when the offset is still past
    /// `RECENTRE_M` (a solve that ended right after a long step: the float64 ones are good to ~eps |y|).
    fn fix(&self, it: usize, status: Status, g: &[Vec4]) -> LsqFix {
        let event = self.event();
        let residuals = if self.offset_past(RECENTRE_M) {
            residuals(&event, g).iter().map(|r| r.hi).collect()
        } else {
            self.r.clone()
        };
        LsqFix { event, residuals, iterations: it as u8, status }
    }
}

/// The least-squares event of N >= 4 emission events (see the module docs).
pub fn locate_lsq(g: &[Vec4], rule: &RootRule) -> LsqFix {
    let n = g.len();
    if !g.iter().all(is_finite) {
        return LsqFix::failed(n, 0, Status::NotFinite);
    }
    if n < 4 {
        return LsqFix::failed(n, 0, Status::RankDeficient);
    }
    let (cen, st) = match start(g, rule) {
        Ok(v) => v,
        Err(s) => return LsqFix::failed(n, 0, s),
    };
    let mut x = Iterate::at_centre(cen);
    let (mut rn, mut nn) = (vec![0.0; n], vec![[0.0; 3]; n]);
    let mut qr: Option<Factored> = None;
    // distance moved since J was factored (infinite: factor now)
    let mut moved = f64::INFINITY;
    let mut prev_step = f64::INFINITY;
    // the previous step was from double-double residuals too (the rate step /
    // prev_step of `below_noise` is measured on two such steps only)
    let mut prev_exact = false;
    for it in 1..=MAX_ITER {
        // a step from float64 residuals (a coarse centre) never ends the solve
        let exact = x.cen.exact;
        let rho_min = x.cen.rho.iter().fold(f64::INFINITY, |m, &v| m.min(v));
        let fresh = |qr: &mut Option<Factored>, moved: &mut f64| -> Result<(), Status> {
            *qr = Some(factor(&x.n)?);
            *moved = 0.0;
            Ok(())
        };
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN distance refactors
        let stale = match &qr {
            None => true,
            Some(f) => !(moved <= if f.semi_normal() { REUSE_SEMI_REL } else { REUSE_REL } * rho_min),
        };
        if stale {
            if let Err(e) = fresh(&mut qr, &mut moved) {
                return LsqFix::failed(n, it, e);
            }
        }
        let step_of = |qr: &Option<Factored>| match qr {
            Some(f) => gn_step(f, &x.r, &x.n),
            None => unreachable!("factored above"),
        };
        let mut dx = match step_of(&qr) {
            Ok(dx) => dx,
            Err(e) => return LsqFix::failed(n, it, e),
        };
        let norm_inf = |v: &[f64; 4]| v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        if moved > 0.0 && norm_inf(&dx) > CONTRACT_M && norm_inf(&dx) > 0.5 * prev_step {
            // an older factorisation that does not make the steps contract:
            // factor J here
            if let Err(e) = fresh(&mut qr, &mut moved) {
                return LsqFix::failed(n, it, e);
            }
            dx = match step_of(&qr) {
                Ok(dx) => dx,
                Err(e) => return LsqFix::failed(n, it, e),
            };
        }
        let size = (0..4).fold(0.0f64, |m, k| m.max((x.cen.c[k].hi + x.y[k]).abs())) + 1.0;
        let step = dx.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        let offset = |h: f64| -> [f64; 4] { std::array::from_fn(|k| x.y[k] + dx[k] * h) };
        let yn = offset(1.0);
        x.cen.at(&yn, &mut rn, &mut nn);
        let sn = sum_sq64(&rn);
        if step <= STEP_TOL * size {
            x.take(yn, step, &mut rn, &mut nn, sn, g);
            if exact {
                return x.fix(it, st, g);
            }
            (prev_step, moved, prev_exact) = (step, moved + step, exact);
            continue;
        }
        if sn < x.s * (1.0 - S_REL) {
            x.take(yn, step, &mut rn, &mut nn, sn, g);
            if exact && prev_exact && qr.as_ref().is_some_and(|f| below_noise(f, step, prev_step, sn)) {
                return x.fix(it, st, g);
            }
            (prev_step, moved, prev_exact) = (step, moved + step, exact);
            continue;
        }
        if sn <= x.s * (1.0 + S_FLAT) {
            // S cannot judge a step this small: take it; real steps contract
            // (linearly, rate ~ |r| curvature), float64 rounding steps do not
            x.take(yn, step, &mut rn, &mut nn, sn, g);
            let noise = prev_exact && qr.as_ref().is_some_and(|f| below_noise(f, step, prev_step, sn));
            if exact && (step > 0.5 * prev_step || noise) {
                return x.fix(it, st, g);
            }
            (prev_step, moved, prev_exact) = (step, moved + step, exact);
            continue;
        }
        let mut h = 0.5;
        let mut accepted = false;
        for _ in 0..HALVINGS {
            let yh = offset(h);
            x.cen.at(&yh, &mut rn, &mut nn);
            let sn = sum_sq64(&rn);
            if sn < x.s * (1.0 - S_REL) {
                x.take(yh, step * h, &mut rn, &mut nn, sn, g);
                (prev_step, moved, prev_exact) = (step * h, moved + step * h, exact);
                accepted = true;
                break;
            }
            h *= 0.5;
        }
        if !accepted {
            // S is at its resolution: the residuals are rounding noise
            if exact {
                return x.fix(it, st, g);
            }
            x.recentre(g);
        }
    }
    LsqFix::failed(n, MAX_ITER, Status::NoConvergence)
}

/// Emission events of `lines` at proper times `tau` (same length; all N
/// evaluated together, `positions_of`), then `locate_lsq`; a world-line
/// evaluation failure is the element's status.
pub fn locate_lsq_from(lines: &Lines, tau: &[DD], rule: &RootRule) -> LsqFix {
    let mut g = Vec::with_capacity(tau.len());
    if let Err(e) = positions_of(lines, tau, &mut g) {
        return LsqFix::failed(tau.len(), 0, e.into());
    }
    locate_lsq(&g, rule)
}
