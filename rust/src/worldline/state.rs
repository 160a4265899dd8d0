//! World lines written out as float64 words and read back, so an integrated
//! set can be shipped to other processes (Python pickling, Dask workers)
//! instead of being integrated again there.
//!
//! Layout (every count and flag a float64 integer, every DD two words hi, lo):
//! `MAGIC, n_bodies_sets, n_lines`, then each bodies set (`n_bodies`, body
//! codes, `t_end`, `has_solution`, [solution]), then each line (`0` and the
//! circular orbit's radius, theta, psi, a0, prograde; or `1`, the index of its
//! bodies set, its solution and its tables; or `2` for an Encke trajectory,
//! the index of its bodies set, its nominal orbit as for `0`, the deviation's
//! mixed solution and its tables). A solution is `dim, dense, steps,
//! rejected, rhs_evals, n_times`, then the times, the states and the
//! coefficients; a mixed solution is `steps, rejected, rhs_evals, n_times`,
//! then the times, the 8 double-double components of each state and the
//! float64 coefficients. The tables are the two a perturbed line builds on
//! first use (XT's float64 guesses, TX's positions), each `0` (not built
//! yet), `1` (built, none: sampling failed) or `2` and the table: the guess
//! table's `n_nodes` and the nodes' 8 words; the positions table's
//! coefficient rows (4 DD each, `N` per step of the solution) and a
//! geocentric flag per step. What follows from the line is not written
//! (the guess nodes' spacing and ends from its span, the positions table's
//! step times from its solution), so a table cannot disagree with its line
//! there; the node count must be the span's. Shipping built tables spares
//! the reading process building them again (a table is a function of the
//! solution alone: the values are those it would build; the geocentric
//! flags are read as written). Reading rebuilds
//! exactly the values written, so a line read back evaluates bit for bit like
//! the original. Malformed input is an error, never a panic.

use crate::dd::DD;
use crate::dynamics::bodies::{BodiesSolution, Body, MAX_BODIES};
use crate::rk::mixed::MixedSolution;
use crate::rk::verner98_tableau::DEGREE;
use crate::rk::{RkStats, Solution};
use crate::worldline::encke::EnckeTrajectory;
use crate::worldline::guess_table::GuessTable;
use crate::worldline::nominal::{CircularOrbit, NominalWorldLine};
use crate::worldline::perturbed::{PerturbedWorldLine, Trajectory};
use crate::worldline::positions_table::{SatPositions, ROWS_PER_STEP};
use crate::worldline::{Stored, WorldLine};
use std::sync::Arc;

/// First word of every state (format 2, with the tables; format 1,
/// 7_021_931, had none and is not read: states travel only between
/// processes of one installation).
const MAGIC: f64 = 7_021_932.0;
/// Largest work counter read back (2^53: every such integer is exact in float64).
const COUNT_MAX: usize = 1 << 53;

fn push_dd(out: &mut Vec<f64>, d: DD) {
    out.push(d.hi);
    out.push(d.lo);
}

fn push_solution(out: &mut Vec<f64>, s: &Solution) {
    let (dim, times, states, coeffs, dense, stats) = s.parts();
    out.push(dim as f64);
    out.push(dense as u8 as f64);
    push_stats(out, stats);
    out.push(times.len() as f64);
    for v in times.iter().chain(states).chain(coeffs) {
        push_dd(out, *v);
    }
}

fn push_stats(out: &mut Vec<f64>, stats: RkStats) {
    for n in [stats.steps, stats.rejected, stats.rhs_evals] {
        out.push(n as f64);
    }
}

fn push_mixed(out: &mut Vec<f64>, s: &MixedSolution<8>) {
    let (times, states, coeffs, stats) = s.parts();
    push_stats(out, stats);
    out.push(times.len() as f64);
    for v in times.iter().chain(states.iter().flatten()) {
        push_dd(out, *v);
    }
    out.extend(coeffs.iter().flatten());
}

fn push_orbit(out: &mut Vec<f64>, o: &CircularOrbit) {
    for d in [o.radius_m, o.theta, o.psi, o.a0] {
        push_dd(out, d);
    }
    out.push(o.prograde as u8 as f64);
}

/// A table's flag: 0 not built, 1 built but none, 2 built (the table follows).
fn table_flag<T>(t: Option<&Option<T>>) -> f64 {
    match t {
        None => 0.0,
        Some(None) => 1.0,
        Some(Some(_)) => 2.0,
    }
}

fn push_tables(out: &mut Vec<f64>, p: &PerturbedWorldLine) {
    let (guess, positions) = p.tables();
    out.push(table_flag(guess));
    if let Some(Some(g)) = guess {
        out.push(g.nodes().len() as f64);
        out.extend(g.nodes().iter().flatten());
    }
    out.push(table_flag(positions));
    if let Some(Some(t)) = positions {
        let (geocentric, coef) = t.parts();
        for d in coef.iter().flatten() {
            push_dd(out, *d);
        }
        out.extend(geocentric.iter().map(|&g| g as u8 as f64));
    }
}

/// The bodies in their code order (a body's code is its index).
const BODY_CODES: [Body; MAX_BODIES] = [Body::Earth, Body::Moon, Body::Sun, Body::Venus, Body::Mars, Body::Jupiter];

fn body_code(b: Body) -> f64 {
    BODY_CODES.iter().position(|c| *c == b).expect("every body has a code") as f64
}

/// The words of `lines`; Err naming the first line that cannot be written out.
pub fn encode(lines: &[Arc<dyn WorldLine>]) -> Result<Vec<f64>, String> {
    let mut sets: Vec<&Arc<BodiesSolution>> = Vec::new();
    let mut kinds = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        match line.stored() {
            Some(Stored::Nominal(o)) => kinds.push((Stored::Nominal(o), 0)),
            Some(Stored::Perturbed(p)) => {
                let k = match sets.iter().position(|s| Arc::ptr_eq(s, p.bodies())) {
                    Some(k) => k,
                    None => {
                        sets.push(p.bodies());
                        sets.len() - 1
                    }
                };
                kinds.push((Stored::Perturbed(p), k));
            }
            None => return Err(format!("world line {i} has no stored form (a test line?)")),
        }
    }
    let mut out = vec![MAGIC, sets.len() as f64, lines.len() as f64];
    for set in &sets {
        let (bodies, sol, t_end) = set.parts();
        out.push(bodies.len() as f64);
        out.extend(bodies.iter().map(|b| body_code(*b)));
        push_dd(&mut out, t_end);
        out.push(sol.is_some() as u8 as f64);
        if let Some(s) = sol {
            push_solution(&mut out, s);
        }
    }
    for (kind, set) in kinds {
        match kind {
            Stored::Nominal(o) => {
                out.push(0.0);
                push_orbit(&mut out, o);
            }
            Stored::Perturbed(p) => match p.trajectory() {
                Trajectory::Direct(sat) => {
                    out.push(1.0);
                    out.push(set as f64);
                    push_solution(&mut out, sat);
                    push_tables(&mut out, p);
                }
                Trajectory::Encke(e) => {
                    let (nominal, dev) = e.parts();
                    out.push(2.0);
                    out.push(set as f64);
                    push_orbit(&mut out, &nominal.orbit);
                    push_mixed(&mut out, dev);
                    push_tables(&mut out, p);
                }
            },
        }
    }
    Ok(out)
}

/// Reads words front to back; every read checks what is left.
struct Reader<'a> {
    words: &'a [f64],
    at: usize,
}

impl Reader<'_> {
    fn word(&mut self) -> Result<f64, String> {
        let w = *self.words.get(self.at).ok_or("world-line state ends early")?;
        self.at += 1;
        Ok(w)
    }

    /// A count or flag: a non-negative integer below `max`.
    fn count(&mut self, max: usize) -> Result<usize, String> {
        let w = self.word()?;
        if !(w >= 0.0 && w < max as f64 && w.fract() == 0.0) {
            return Err(format!("world-line state word {} = {w} is not a count below {max}", self.at - 1));
        }
        Ok(w as usize)
    }

    fn dd(&mut self) -> Result<DD, String> {
        Ok(DD { hi: self.word()?, lo: self.word()? })
    }

    fn dds(&mut self, n: usize) -> Result<Vec<DD>, String> {
        if n.checked_mul(2).is_none_or(|m| m > self.words.len() - self.at) {
            return Err("world-line state ends early".to_string());
        }
        (0..n).map(|_| self.dd()).collect()
    }

    fn stats(&mut self) -> Result<RkStats, String> {
        Ok(RkStats {
            steps: self.count(COUNT_MAX)?,
            rejected: self.count(COUNT_MAX)?,
            rhs_evals: self.count(COUNT_MAX)?,
        })
    }

    fn orbit(&mut self) -> Result<CircularOrbit, String> {
        let (radius_m, theta, psi, a0) = (self.dd()?, self.dd()?, self.dd()?, self.dd()?);
        let prograde = self.count(2)? == 1;
        Ok(CircularOrbit { radius_m, theta, psi, a0, prograde })
    }

    fn mixed(&mut self) -> Result<MixedSolution<8>, String> {
        let stats = self.stats()?;
        let n_times = self.count(self.words.len() + 1)?;
        let times = self.dds(n_times)?;
        let flat = self.dds(n_times.saturating_mul(8))?;
        let states = flat.chunks_exact(8).map(|c| std::array::from_fn(|k| c[k])).collect();
        let n_coeffs = n_times.saturating_sub(1).saturating_mul(DEGREE * 8);
        if n_coeffs > self.words.len() - self.at {
            return Err("world-line state ends early".to_string());
        }
        let words = &self.words[self.at..self.at + n_coeffs];
        self.at += n_coeffs;
        let coeffs = words.chunks_exact(8).map(|c| std::array::from_fn(|k| c[k])).collect();
        MixedSolution::from_parts(times, states, coeffs, stats)
            .ok_or_else(|| "world-line state holds an inconsistent Encke deviation".to_string())
    }

    /// `n` plain words.
    fn words_n(&mut self, n: usize) -> Result<&[f64], String> {
        if n > self.words.len() - self.at {
            return Err("world-line state ends early".to_string());
        }
        self.at += n;
        Ok(&self.words[self.at - n..self.at])
    }

    /// A table's flag, then the table if it was built (`push_tables`).
    fn table<T>(&mut self, read: impl FnOnce(&mut Self) -> Result<T, String>) -> Result<Option<Option<T>>, String> {
        Ok(match self.count(3)? {
            0 => None,
            1 => Some(None),
            _ => Some(Some(read(self)?)),
        })
    }

    /// The guess table of a line whose float64 span is `span`.
    fn guess_table(&mut self, span: (f64, f64)) -> Result<GuessTable, String> {
        let n = self.count(self.words.len() + 1)?;
        let flat = self.words_n(n.saturating_mul(8))?;
        let nodes = flat.chunks_exact(8).map(|c| std::array::from_fn(|k| c[k])).collect();
        GuessTable::from_nodes(span, nodes)
            .ok_or_else(|| "world-line state holds a guess table that does not fit its line".to_string())
    }

    /// The positions table of a direct trajectory `sol` (None: an Encke one, which has none).
    fn positions_table(&mut self, sol: Option<&Solution>) -> Result<SatPositions, String> {
        let sol = sol.ok_or("world-line state holds a positions table for an Encke trajectory")?;
        let steps = sol.steps();
        let flat = self.dds(steps.saturating_mul(ROWS_PER_STEP * 4))?;
        let coef = flat.chunks_exact(4).map(|c| std::array::from_fn(|k| c[k])).collect();
        let flags = self.words_n(steps)?;
        if flags.iter().any(|&w| w != 0.0 && w != 1.0) {
            return Err("world-line state holds a geocentric flag that is neither 0 nor 1".to_string());
        }
        let geocentric = flags.iter().map(|&w| w == 1.0).collect();
        SatPositions::from_parts(sol, geocentric, coef)
            .ok_or_else(|| "world-line state holds a positions table that does not fit its line".to_string())
    }

    fn solution(&mut self) -> Result<Solution, String> {
        let dim = self.count(64)?;
        let dense = self.count(2)? == 1;
        let stats = self.stats()?;
        let n_times = self.count(self.words.len() + 1)?;
        let times = self.dds(n_times)?;
        let states = self.dds(n_times.saturating_mul(dim))?;
        let per_step = if dense { DEGREE * dim } else { 0 };
        let coeffs = self.dds(n_times.saturating_sub(1).saturating_mul(per_step))?;
        Solution::from_parts(dim, times, states, coeffs, dense, stats)
            .ok_or_else(|| "world-line state holds an inconsistent solution".to_string())
    }
}

/// The world lines of `encode`'s words; Err for anything `encode` cannot have written.
pub fn decode(words: &[f64]) -> Result<Vec<Arc<dyn WorldLine>>, String> {
    let mut r = Reader { words, at: 0 };
    if r.word()? != MAGIC {
        return Err("not a world-line state (wrong first word)".to_string());
    }
    let n_sets = r.count(words.len() + 1)?;
    let n_lines = r.count(words.len() + 1)?;
    let mut sets = Vec::with_capacity(n_sets);
    for _ in 0..n_sets {
        let n = r.count(MAX_BODIES + 1)?;
        let bodies = (0..n).map(|_| Ok(BODY_CODES[r.count(MAX_BODIES)?])).collect::<Result<Vec<_>, String>>()?;
        let t_end = r.dd()?;
        let sol = if r.count(2)? == 1 { Some(r.solution()?) } else { None };
        let set = BodiesSolution::from_parts(bodies, sol, t_end).ok_or("world-line state holds inconsistent bodies")?;
        sets.push(Arc::new(set));
    }
    let mut lines: Vec<Arc<dyn WorldLine>> = Vec::with_capacity(n_lines);
    for _ in 0..n_lines {
        let kind = r.count(3)?;
        if kind == 0 {
            lines.push(Arc::new(NominalWorldLine::new(r.orbit()?)));
            continue;
        }
        let set = sets.get(r.count(n_sets.max(1))?).ok_or("world-line state names a missing bodies set")?.clone();
        let traj = if kind == 1 {
            let sat = r.solution()?;
            if sat.dim() != 8 || !sat.has_dense_output() {
                return Err("world-line state holds a satellite without its 8-component dense output".into());
            }
            Trajectory::Direct(sat)
        } else {
            let nominal = NominalWorldLine::new(r.orbit()?);
            Trajectory::Encke(Box::new(EnckeTrajectory::from_parts(nominal, r.mixed()?)))
        };
        let line = PerturbedWorldLine::new(traj, set);
        let span = line.guess_span();
        let guess = r.table(|r| r.guess_table(span))?;
        let sol = match line.trajectory() {
            Trajectory::Direct(sat) => Some(sat),
            Trajectory::Encke(_) => None,
        };
        let positions = r.table(|r| r.positions_table(sol))?;
        line.set_tables(guess, positions);
        lines.push(Arc::new(line));
    }
    if r.at != words.len() {
        return Err(format!("world-line state has {} words past its end", words.len() - r.at));
    }
    Ok(lines)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::worldline::nominal::Constellation;

    #[test]
    fn nominal_lines_read_back_evaluate_bit_for_bit() {
        let lines: Vec<Arc<dyn WorldLine>> = (1..=3)
            .map(|n| {
                Arc::new(NominalWorldLine::new(Constellation::Galileo.orbit(n, false).expect("slot")))
                    as Arc<dyn WorldLine>
            })
            .collect();
        let words = encode(&lines).expect("nominal lines have a stored form");
        let back = decode(&words).expect("encode's words read back");
        for (a, b) in lines.iter().zip(&back) {
            for tau in [0.0, 1.0e13, -3.5e12] {
                let (xa, ua) = a.event(DD::from_f64(tau)).expect("analytic");
                let (xb, ub) = b.event(DD::from_f64(tau)).expect("analytic");
                assert!(xa.iter().zip(&xb).chain(ua.iter().zip(&ub)).all(|(p, q)| p.hi == q.hi && p.lo == q.lo));
            }
        }
    }

    /// An Encke and a direct satellite sharing the Moon and Sun, and a line
    /// against Venus in the GCRS metric (their tables not built yet).
    fn integrated_lines() -> [Arc<dyn WorldLine>; 3] {
        use crate::dynamics::bodies::state_from_si;
        use crate::dynamics::geodesic::Case;
        use crate::dynamics::Metric;
        use crate::worldline::perturbed::{bodies_t_end_m, integrate_satellite, Integrator};
        let orbit = Constellation::Galileo.orbit(2, false).expect("slot");
        let moon = state_from_si([3.56e8, -1.66e8, -9.5e7], [436.6, 817.3, 276.7]);
        let sun = state_from_si([-2.2e10, -1.3e11, -5.8e10], [2.9e4, -4.5e3, -1.9e3]);
        let venus = state_from_si([4.1e10, 2.0e10, 9.0e9], [-1.0e4, 2.0e4, 8.0e3]);
        let t_end = bodies_t_end_m(&[orbit], 0.3);
        let shared = [(Body::Moon, moon), (Body::Sun, sun)];
        let bodies = Arc::new(BodiesSolution::integrate(&shared, t_end, 1e-18).expect("bodies"));
        let planets = Arc::new(BodiesSolution::integrate(&[(Body::Venus, venus)], t_end, 1e-18).expect("bodies"));
        let case = Case::parse("all").expect("case");
        let run = |b: &Arc<BodiesSolution>, metric, integ| -> Arc<dyn WorldLine> {
            integrate_satellite(b.clone(), metric, integ, case, &orbit, 0.3, 1e-16).expect("orbit").line
        };
        [
            run(&bodies, Metric::Paper, Integrator::Encke),
            run(&bodies, Metric::Paper, Integrator::Direct),
            run(&planets, Metric::Gcrs { zonal: 2 }, Integrator::Direct),
        ]
    }

    fn build_tables(lines: &[Arc<dyn WorldLine>]) {
        lines.iter().for_each(|line| line.build_tables());
    }

    fn bits(words: &[f64]) -> Vec<u64> {
        words.iter().map(|w| w.to_bits()).collect()
    }

    /// Oracle: the original lines themselves: read back, every event and
    /// raw state is the same bit for bit.
    #[test]
    fn encke_and_direct_lines_read_back_evaluate_bit_for_bit() {
        let lines = integrated_lines();
        let words = encode(&lines).expect("integrated lines have a stored form");
        let back = decode(&words).expect("encode's words read back");
        assert_eq!(back.len(), lines.len());
        let same = |a: &[DD], b: &[DD]| a.iter().zip(b).all(|(p, q)| p.hi == q.hi && p.lo == q.lo);
        for (a, b) in lines.iter().zip(&back) {
            assert_eq!(a.span(), b.span());
            let end = a.span().1;
            for f in [0.0, 0.137, 0.5, 0.91, 1.0] {
                let tau = end * f;
                let ((xa, ua), (xb, ub)) = (a.event(tau).expect("inside"), b.event(tau).expect("inside"));
                assert!(same(&xa, &xb) && same(&ua, &ub), "event at {f} of the span");
                assert!(same(&a.position(tau).expect("inside"), &b.position(tau).expect("inside")));
            }
        }
        for cut in [words.len() / 2, words.len() - 1] {
            assert!(decode(&words[..cut]).is_err(), "cut at {cut}");
        }
    }

    /// Oracle: the tables built afresh from the read-back solutions. Lines
    /// whose tables were built ship them, as the very words a fresh build
    /// gives; a state written before any table was built reads back without
    /// them; a bad table flag or a cut table is an error.
    #[test]
    fn built_tables_ship_with_the_words_a_fresh_build_gives() {
        let lines = integrated_lines();
        let bare = encode(&lines).expect("stored form");
        build_tables(&lines);
        let full = encode(&lines).expect("stored form");
        assert!(full.len() > bare.len() + 1000, "{} words without tables, {} with", bare.len(), full.len());
        let fresh = decode(&bare).expect("read back");
        assert_eq!(bits(&encode(&fresh).expect("stored form")), bits(&bare), "no table built on reading");
        build_tables(&fresh);
        assert_eq!(bits(&encode(&fresh).expect("stored form")), bits(&full), "a fresh build gives the shipped tables");
        let shipped = decode(&full).expect("read back");
        assert_eq!(bits(&encode(&shipped).expect("stored form")), bits(&full), "the tables arrive built");
        for (a, b) in lines.iter().zip(&shipped) {
            let tau = a.span().1 * 0.61;
            let same = |p: &[DD], q: &[DD]| p.iter().zip(q).all(|(x, y)| x.hi == y.hi && x.lo == y.lo);
            assert!(same(&a.position(tau).expect("inside"), &b.position(tau).expect("inside")));
            assert_eq!(a.event_f64(tau.hi).expect("inside"), b.event_f64(tau.hi).expect("inside"));
        }
        for cut in [full.len() - 1, full.len() - 200, bare.len() + 5] {
            assert!(decode(&full[..cut]).is_err(), "cut at {cut}");
        }
        // the last line (direct) ends the state: its guess table, then the positions
        // table's flag, n_times, times, coefficient rows and geocentric flags
        let refused = |words: &[f64], what: &str| match decode(words) {
            Err(e) => assert!(e.contains(what), "{e}"),
            Ok(_) => panic!("a state with {what} read back"),
        };
        let mut bad_flag = full.clone();
        *bad_flag.last_mut().unwrap() = 0.5;
        refused(&bad_flag, "geocentric flag");
        let Some(Stored::Perturbed(last)) = lines[2].stored() else { panic!("a perturbed line") };
        let steps = last.step_times().len() - 1;
        let flag_at = full.len() - steps - steps * ROWS_PER_STEP * 8 - 1;
        assert_eq!(full[flag_at], 2.0, "the positions table's flag where the layout puts it");
        let (a, b) = last.guess_span();
        let nodes = ((b - a) / crate::worldline::guess_table::GUESS_STEP_M).ceil() as usize + 1;
        let count_at = flag_at - 8 * nodes - 1;
        assert_eq!(full[count_at], nodes as f64, "n_nodes where the layout puts it");
        // one node fewer than the span lays out (the words that follow kept in place)
        let mut short = full[..count_at].to_vec();
        short.push((nodes - 1) as f64);
        short.extend_from_slice(&full[count_at + 9..]);
        refused(&short, "guess table that does not fit");
    }

    /// An Encke line has no positions table: a state that gives it one is refused.
    #[test]
    fn a_positions_table_for_an_encke_line_is_refused() {
        let lines = integrated_lines();
        let encke = [lines[0].clone()];
        let words = encode(&encke).expect("stored form");
        let mut with = words.clone();
        // the Encke line ends the state with its two table flags (none built): claim a positions table
        assert_eq!(&words[words.len() - 2..], &[0.0, 0.0]);
        *with.last_mut().unwrap() = 2.0;
        let err = decode(&with).err().expect("refused");
        assert!(err.contains("Encke"), "{err}");
    }

    #[test]
    fn malformed_words_are_errors_not_panics() {
        let line: Arc<dyn WorldLine> =
            Arc::new(NominalWorldLine::new(Constellation::Galileo.orbit(1, false).expect("slot")));
        let words = encode(&[line]).expect("stored form");
        assert!(decode(&[]).is_err());
        assert!(decode(&words[..words.len() - 1]).is_err());
        let mut longer = words.clone();
        longer.push(0.0);
        assert!(decode(&longer).is_err());
        let mut bad_count = words.clone();
        bad_count[2] = 1.5;
        assert!(decode(&bad_count).is_err());
        let mut huge = words;
        huge[2] = 1e300;
        assert!(decode(&huge).is_err());
    }
}
