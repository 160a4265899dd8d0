//! All in view in one pass over a batch of Earth-fixed receivers: the
//! elevation pre-screen, XT on the candidate satellites (SIMD lanes across
//! the batch's receivers, `lanes::emission_times`), visibility, least
//! squares on every visible satellite (`least_squares`) and the DOPs
//! (`dop`), without the (receivers x satellites) arrays of tau, statuses
//! and emission points that the step-by-step pipeline of
//! `rps_rs.positioning.in_view` passes between its kernels.
//!
//! Each step is the pipeline's own, on the same values in the same order:
//! a satellite is a candidate when `may_rise_above` its approximate
//! position (or that position is not finite), XT runs on the candidates
//! only, a satellite is visible when its XT solve is Ok and `visible` holds
//! for the float64 emission point (`Emission::last`, hi + lo), and the
//! least squares and the DOPs take the visible satellites in line order
//! with the root rule Nearest(the receiver's event). So the results are
//! bit for bit the pipeline's (tested from Python), for any batch, chunk
//! and thread count.

use super::batch::delta;
use super::dop::{dop, Dop};
use super::lanes::{emission_times_of, GROUP};
use super::least_squares::locate_lsq_from;
use super::status::Status;
use super::tx::RootRule;
use crate::dd::DD;
use crate::spacetime::Vec4;
use crate::visibility::{may_rise_above, visible, Mask, Receiver};
use crate::worldline::WorldLine;

/// The pre-screen's approximate satellite positions: N points (t, x, y,
/// z) per distinct instant (instant-major), each receiver's instant, and
/// the sine of the lowest elevation kept.
pub struct Screen<'a> {
    pub points: &'a [[f64; 4]],
    pub instant: &'a [usize],
    pub sin_min: f64,
}

/// The receivers, their mask, and the pre-screen (None: XT on every satellite).
pub struct Sky<'a> {
    pub receivers: &'a [Receiver],
    pub mask: Mask,
    pub screen: Option<Screen<'a>>,
}

/// One receiver's result.
#[derive(Clone, Debug)]
pub struct InViewFix {
    /// Per satellite (line order): in view, and its XT solve Ok.
    pub visible: Vec<bool>,
    pub n_visible: usize,
    /// Delta_d = |x' - x| and Delta_t = t' - t of the least-squares event x'
    /// from the receiver's event x, metres (differences, squares and root in
    /// double-double, then rounded; NaN where x' is).
    pub delta_d_m: f64,
    pub delta_t_m: f64,
    /// The least-squares status, or TooFewInView.
    pub status: Status,
    /// GDOP of the visible satellites (NaN with fewer than four).
    pub gdop: f64,
}

/// The emission proper time and float64 point of one (receiver, satellite) XT solve.
#[derive(Clone, Copy)]
struct Solved {
    tau: DD,
    point: [f64; 4],
}

/// Receivers per batch: each satellite's XT solves take the batch's
/// candidate receivers `GROUP` at a time, so its lanes are full more often
/// than with `GROUP` receivers per batch.
pub const BATCH: usize = 4 * GROUP;

/// The receivers `users` (indices into `events` and `sky.receivers`, at
/// most `BATCH`): XT on `xt_lines`, least squares on `tx_lines` (same
/// satellites, same order); pushes one `InViewFix` per receiver in order.
pub fn all_in_view_batch(
    users: std::ops::Range<usize>,
    events: &[Vec4],
    sky: &Sky<'_>,
    (xt_lines, tx_lines): (&[&dyn WorldLine], &[&dyn WorldLine]),
    out: &mut Vec<InViewFix>,
) {
    let n = xt_lines.len();
    let b = users.len();
    assert!(b <= BATCH, "a batch holds at most {BATCH} receivers");
    let candidate = |u: usize, a: usize| match &sky.screen {
        None => true,
        Some(s) => {
            let p = s.points[s.instant[u] * n + a];
            !p.iter().all(|c| c.is_finite()) || may_rise_above(&sky.receivers[u], [p[1], p[2], p[3]], s.sin_min)
        }
    };
    // per (receiver in the batch, satellite): the solve, when Ok
    let mut solved: Vec<Option<Solved>> = vec![None; b * n];
    for (a, line) in xt_lines.iter().enumerate() {
        emission_times_of(
            *line,
            users.clone(),
            events,
            |u| candidate(u, a),
            |u, e| solved[(u - users.start) * n + a] = e.point().map(|point| Solved { tau: e.tau, point }),
        );
    }
    // the visible satellites' lines, proper times and float64 points of one receiver (storage kept
    // across the batch)
    let (mut lines, mut taus, mut points) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    for (j, u) in users.enumerate() {
        let rx = &sky.receivers[u];
        let row = &solved[j * n..(j + 1) * n];
        let vis: Vec<bool> = row
            .iter()
            .map(|s| s.is_some_and(|s| visible(rx, [s.point[1], s.point[2], s.point[3]], &sky.mask)))
            .collect();
        lines.clear();
        taus.clear();
        points.clear();
        // a visible satellite was solved (Some)
        for ((s, &v), l) in row.iter().zip(&vis).zip(tx_lines) {
            if let Some(s) = s.filter(|_| v) {
                lines.push(*l);
                taus.push(s.tau);
                points.push(s.point.map(DD::from_f64));
            }
        }
        let n_visible = lines.len();
        if n_visible < 4 {
            let (status, nan) = (Status::TooFewInView, f64::NAN);
            out.push(InViewFix { visible: vis, n_visible, delta_d_m: nan, delta_t_m: nan, status, gdop: nan });
            continue;
        }
        let fix = locate_lsq_from(&lines, &taus, &RootRule::Nearest(events[u]));
        let gdop = dop(&events[u], &points).map_or(f64::NAN, |d: Dop| d.gdop);
        let (delta_d_m, delta_t_m) = offsets(&fix.event, &events[u]);
        out.push(InViewFix { visible: vis, n_visible, delta_d_m, delta_t_m, status: fix.status, gdop });
    }
}

/// (|x' - x|, t' - t) in metres: `batch::delta` in double-double, each
/// rounded to float64 at the end.
pub fn offsets(located: &Vec4, truth: &Vec4) -> (f64, f64) {
    let (dist, dt) = delta(located, truth);
    (dist.hi + dist.lo, dt.hi + dt.lo)
}
