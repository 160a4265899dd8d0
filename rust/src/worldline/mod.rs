//! The world-line abstraction shared by the positioning solvers.
//!
//! A world line maps proper time tau (metres, c = 1) to the event
//! X(tau) = (t, x, y, z) and the four-velocity U(tau) = dX/dtau, all in
//! double-double, in the geocentric frame of the paper preset.
//!
//! This file holds the `WorldLine` trait, `EvalError` and `check_span`; the
//! submodules hold the world lines themselves and what they are built from:
//! `nominal` (analytic circular Schwarzschild orbits; `nominal_lanes`, their
//! evaluation in SIMD lanes), `perturbed` (satellites integrated on the
//! dynamics of `crate::dynamics`), `encke` (a perturbed trajectory as the
//! nominal circle plus an integrated deviation),
//! `positions_table` (their positions per step in Newton form, for TX),
//! `guess_table` (a float64 Hermite table for XT's first guesses) and
//! `radius` (extrema of the geocentric radius on the dense output).

pub mod encke;
pub mod guess_table;
pub mod nominal;
pub mod nominal_lanes;
pub mod perturbed;
pub mod positions_table;
pub mod radius;
pub mod state;

use crate::dd::DD;
use crate::spacetime::Vec4;

/// What a world line is made of, for `state` (which writes it out and reads
/// it back): the orbit of an analytic line, or an integrated line.
pub enum Stored<'a> {
    Nominal(&'a nominal::CircularOrbit),
    Perturbed(&'a perturbed::PerturbedWorldLine),
}

/// Why a world line could not be evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EvalError {
    /// tau lies outside the span the world line is defined on.
    OutsideSpan,
    /// tau is NaN or infinite.
    NotFinite,
}

pub trait WorldLine: Send + Sync {
    /// The line as a nominal circle, for the kernels that evaluate such
    /// lines in SIMD lanes (`nominal_lanes`); None for every other line.
    fn as_nominal(&self) -> Option<&nominal::NominalWorldLine> {
        None
    }

    /// Proper-time span [tau_start, tau_end] (metres); unbounded for
    /// analytic world lines.
    fn span(&self) -> (DD, DD);

    /// What the line is made of, if `state` can write it out (None: a line
    /// of the tests, which cannot be pickled).
    fn stored(&self) -> Option<Stored<'_>> {
        None
    }

    /// Builds now the lookup tables a line otherwise builds on first use
    /// (so that `state` writes them out); none for analytic lines.
    fn build_tables(&self) {}

    /// Event X(tau) and four-velocity U(tau) = dX/dtau.
    fn event(&self, tau: DD) -> Result<(Vec4, Vec4), EvalError>;

    /// The event X(tau) alone (TX needs no four-velocity). The default
    /// drops U from `event`; a line with a cheaper positions-only
    /// evaluation overrides it, with the same X. Inside `span` it gives a
    /// finite event (the selection's lazy TX evaluation relies on it).
    fn position(&self, tau: DD) -> Result<Vec4, EvalError> {
        self.event(tau).map(|(x, _)| x)
    }

    /// `position(tau)` located in this line's positions table and not yet
    /// run, where it is that table's geocentric Horner chain (None: no such
    /// table or another case; `positions_of` then calls `position`).
    fn position_chain(&self, tau: DD) -> Option<positions_table::Chain<'_>> {
        let _ = tau;
        None
    }

    /// X and U at `tau` given (x0, u0) at `from` from this line's `event`
    /// or an earlier `event_near`, for solvers whose iterates move by tiny
    /// steps (XT's double-double Newton steps are ~1e-2 m). The default
    /// evaluates `event(tau)`; an analytic line may step from (x0, u0)
    /// instead, equal to `event(tau)` up to double-double rounding (a few
    /// u^2 per step).
    fn event_near(&self, tau: DD, from: DD, x0: &Vec4, u0: &Vec4) -> Result<(Vec4, Vec4), EvalError> {
        let _ = (from, x0, u0);
        self.event(tau)
    }

    /// `event_f64` at `tau` given (x0, u0) = `event_f64(from)` (or an
    /// earlier `event_f64_near`): a line may step from them instead of
    /// evaluating afresh. The default evaluates `event_f64(tau)`.
    fn event_f64_near(
        &self,
        tau: f64,
        from: f64,
        x0: &[f64; 4],
        u0: &[f64; 4],
    ) -> Result<([f64; 4], [f64; 4]), EvalError> {
        let _ = (from, x0, u0);
        self.event_f64(tau)
    }

    /// X and U in float64, for first guesses only (the XT solver's opening
    /// Newton steps). The default rounds `event`; a line with a cheaper
    /// float64 formula may override it. Accuracy ~1e-15 relative is enough.
    fn event_f64(&self, tau: f64) -> Result<([f64; 4], [f64; 4]), EvalError> {
        let (x, u) = self.event(DD::from_f64(tau))?;
        Ok((x.map(|c| c.hi), u.map(|c| c.hi)))
    }
}

/// Checks `tau` against a span.
pub fn check_span(tau: DD, span: (DD, DD)) -> Result<(), EvalError> {
    if !tau.is_finite() {
        return Err(EvalError::NotFinite);
    }
    if tau < span.0 || tau > span.1 {
        return Err(EvalError::OutsideSpan);
    }
    Ok(())
}

/// `lines[k].position(taus[k])` for every k (the shorter list's length),
/// in order, into `out`: the positions-table chains among them four at a
/// time (`positions_table::eval_four`, the same bits), the rest one by one.
/// The first failure in order is returned, as a loop of `position` would (a
/// chain cannot fail: its line is inside its span).
pub fn positions_of(lines: &[&dyn WorldLine], taus: &[DD], out: &mut Vec<Vec4>) -> Result<(), EvalError> {
    debug_assert_eq!(lines.len(), taus.len(), "one proper time per line");
    out.clear();
    out.resize(lines.len().min(taus.len()), [DD::ZERO; 4]);
    // up to four chains (index, chain); a group's first fills the spare lanes
    let mut group: Option<[(usize, positions_table::Chain<'_>); 4]> = None;
    let mut held = 0;
    let flush = |group: &[(usize, positions_table::Chain<'_>); 4], held: usize, out: &mut [Vec4]| {
        for (&(k, _), row) in group[..held].iter().zip(positions_table::eval_four(&group.map(|(_, c)| c))) {
            out[k] = row;
        }
    };
    for (k, (l, &t)) in lines.iter().zip(taus).enumerate() {
        let Some(c) = l.position_chain(t) else {
            out[k] = l.position(t)?;
            continue;
        };
        let g = group.get_or_insert([(k, c); 4]);
        g[held] = (k, c);
        held += 1;
        if held == 4 {
            flush(g, held, out);
            (group, held) = (None, 0);
        }
    }
    if let Some(g) = &group {
        flush(g, held, out);
    }
    Ok(())
}
