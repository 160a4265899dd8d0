//! The per-user elements of the batch kernels (one TX fix, one U-error) and
//! the thread pool they run in; `fill.rs` runs them over users in place.
//! Every element is independent, so results are bit-identical for any
//! thread count and chunk size. Failed elements carry NaN and a status code.

use super::jacobian::geometry;
use super::shapiro::{locate_shapiro, ShapiroLight};
use super::status::Status;
use super::tx::{choose, locate, Location, RootRule};
use super::xt::{emission_time, emission_time_on, Emission};
use crate::dd::DD;
use crate::spacetime::sub;
use crate::spacetime::Vec4;
use crate::worldline::WorldLine;

pub type Lines<'a> = [&'a dyn WorldLine];

/// Runs `f` in a pool of `threads` threads (None: rayon's global pool).
pub fn with_threads<R: Send>(threads: Option<usize>, f: impl FnOnce() -> R + Send) -> Result<R, String> {
    match threads {
        None => Ok(f()),
        Some(t) => {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build().map_err(|e| e.to_string())?;
            Ok(pool.install(f))
        }
    }
}

/// Emission events and four-velocities of four lines at proper times `tau`.
pub fn emission_events(lines: &Lines, tau: &[DD; 4]) -> Result<[(Vec4, Vec4); 4], Status> {
    let mut out = [([DD::ZERO; 4], [DD::ZERO; 4]); 4];
    for a in 0..4 {
        out[a] = lines[a].event(tau[a]).map_err(Status::from)?;
    }
    Ok(out)
}

/// One TX element: both roots plus the chosen event.
#[derive(Clone, Copy, Debug)]
pub struct Fix {
    pub location: Location,
    pub event: Vec4,
    pub status: Status,
}

/// Emission events (no four-velocities) of four lines at proper times `tau`.
pub fn emission_positions(lines: &Lines, tau: &[DD; 4]) -> Result<[Vec4; 4], Status> {
    let mut out = [[DD::ZERO; 4]; 4];
    for a in 0..4 {
        out[a] = lines[a].position(tau[a]).map_err(Status::from)?;
    }
    Ok(out)
}

pub fn fix_from(emissions: Result<[Vec4; 4], Status>, rule: &RootRule) -> Fix {
    fix_on(emissions, rule, None)
}

/// `fix_from` on Minkowski light (None) or Shapiro light.
pub fn fix_on(emissions: Result<[Vec4; 4], Status>, rule: &RootRule, light: Option<&ShapiroLight>) -> Fix {
    let location = match (emissions, light) {
        (Ok(em), None) => locate(&em),
        (Ok(em), Some(l)) => locate_shapiro(&em, l),
        (Err(s), _) => {
            let mut l = locate(&[[DD::NAN; 4]; 4]);
            l.base = s;
            l
        }
    };
    let (event, status) = choose(&location, rule);
    Fix { location, event, status }
}

/// One U-error element.
#[derive(Clone, Copy, Debug)]
pub struct UError {
    pub tau: [DD; 4],
    pub fix: Fix,
    /// |x' - x| and t' - t, metres (NaN when no event was chosen).
    pub delta_d: DD,
    pub delta_t: DD,
    /// J at the true event on the XT lines (NaN when XT failed).
    pub jacobian_xt: f64,
    /// V_T at the true event on the XT lines (NaN when XT failed).
    pub vt_xt: f64,
    pub status: Status,
}

/// tau^A from XT on `xt_lines` at the true event, then TX on `tx_lines`
/// choosing the admissible root nearest the true event.
pub fn u_error(event: &Vec4, xt_lines: &Lines, tx_lines: &Lines) -> UError {
    u_error_on(event, xt_lines, tx_lines, Lights::default())
}

/// The light of XT and of TX (None: Minkowski).
#[derive(Clone, Copy, Debug, Default)]
pub struct Lights<'a> {
    pub xt: Option<&'a ShapiroLight>,
    pub tx: Option<&'a ShapiroLight>,
}

/// `u_error` with XT and TX each on Minkowski or Shapiro light. XT Shapiro
/// and TX Minkowski on the same lines is the S-error (the error of a
/// receiver that ignores the delay).
pub fn u_error_on(event: &Vec4, xt_lines: &Lines, tx_lines: &Lines, light: Lights) -> UError {
    let ems: [Emission; 4] = std::array::from_fn(|a| match light.xt {
        None => emission_time(xt_lines[a], event),
        Some(l) => emission_time_on(xt_lines[a], event, l),
    });
    let rule = RootRule::Nearest(*event);
    u_error_from(event, &ems, |tau| fix_on(emission_positions(tx_lines, tau), &rule, light.tx))
}

/// `u_error` from the four XT solves `ems` at `event`; `fix(tau)` is TX
/// from their proper times (called only when all four succeeded), i.e.
/// `fix_on(emission_positions(tx_lines, tau), &RootRule::Nearest(*event), light)`
/// however the caller computes it (`lanes::u_errors`: in SIMD lanes).
pub fn u_error_from(event: &Vec4, ems: &[Emission; 4], fix: impl FnOnce(&[DD; 4]) -> Fix) -> UError {
    let tau = [ems[0].tau, ems[1].tau, ems[2].tau, ems[3].tau];
    let rule = RootRule::Nearest(*event);
    if let Some(bad) = ems.iter().find(|e| e.status != Status::Ok) {
        let fix = fix_from(Err(bad.status), &rule);
        let nan = f64::NAN;
        return UError {
            tau,
            fix,
            delta_d: DD::NAN,
            delta_t: DD::NAN,
            jacobian_xt: nan,
            vt_xt: nan,
            status: bad.status,
        };
    }
    // J from the last XT iterate carried to tau (see Emission::last)
    let geo = geometry(event, &[ems[0].last(), ems[1].last(), ems[2].last(), ems[3].last()]);
    let fix = fix(&tau);
    let (delta_d, delta_t) = delta(&fix.event, event);
    UError { tau, fix, delta_d, delta_t, jacobian_xt: geo.jacobian, vt_xt: geo.vt, status: fix.status }
}

/// The U-error of a located event x' against the true x: (Delta_d, Delta_t)
/// = (|x'_vec - x_vec|, t' - t) in double-double, metres.
pub fn delta(located: &Vec4, truth: &Vec4) -> (DD, DD) {
    let d = sub(located, truth);
    ((d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt(), d[0])
}
