//! Bounded random drivers (run by `cargo test`): the TX formula, the XT
//! solver and the RK integrator fed random inputs that include NaN, +-inf,
//! huge (1e300), tiny (1e-300), subnormal and zero components.
//!
//! What each driver proves for every input: no panic; no unbounded loop
//! (world-line evaluations and right-hand-side evaluations are counted and
//! stay under the solver's stated budget); and statuses consistent with the
//! values returned (a success carries finite values, a failure NaN; a
//! non-finite input is NOT_FINITE). Inputs come from splitmix64 with fixed
//! seeds, so a failure is reproducible from its seed and index.

use super::splitmix64;
use crate::dd::DD;
use crate::position::status::Status;
use crate::position::tx::{choose, locate, RootRule};
use crate::position::xt::{emission_time, MAX_EVALS};
use crate::rk::{integrate, OdeSystem, RkError, RkOptions};
use crate::spacetime::Vec4;
use crate::worldline::nominal::{Constellation, NominalWorldLine};
use crate::worldline::{check_span, EvalError, WorldLine};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        splitmix64(&mut self.0)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    /// A value of scale `scale`, or (with probability ~1/4) a nasty one.
    fn nasty(&mut self, scale: f64) -> f64 {
        let sign = if self.next() & 1 == 0 { 1.0 } else { -1.0 };
        match self.next() % 32 {
            0 => f64::NAN,
            1 => f64::INFINITY * sign,
            2 => 1e300 * sign,
            3 => 1e-300 * sign,
            4 => 5e-324 * sign,
            5 => 0.0,
            6 => f64::MAX * sign,
            7 => scale * 1e15 * sign,
            _ => self.uniform(-scale, scale),
        }
    }
    /// A double-double whose lo part is either 0, a plausible tail, or nasty.
    fn dd(&mut self, scale: f64) -> DD {
        let hi = self.nasty(scale);
        let lo = match self.next() % 8 {
            0 => self.nasty(scale),
            1 | 2 => hi * 1e-17 * self.uniform(-1.0, 1.0),
            _ => 0.0,
        };
        DD::from_parts(hi, lo)
    }
    fn vec4(&mut self, scale: f64) -> Vec4 {
        [self.dd(scale), self.dd(scale), self.dd(scale), self.dd(scale)]
    }
}

fn all_finite(v: &Vec4) -> bool {
    v.iter().all(|c| c.is_finite())
}

fn all_nan(v: &Vec4) -> bool {
    v.iter().all(|c| c.hi.is_nan())
}

#[test]
fn tx_random_inputs_no_panic_statuses_match_values() {
    // 50 000 configurations of four emission events, each component random
    // at the Galileo scale (3e7 m) or nasty.
    let mut rng = Rng(0x5eed_0001);
    let mut seen = [0usize; 9];
    for i in 0..50_000 {
        let g = [rng.vec4(3e7), rng.vec4(3e7), rng.vec4(3e7), rng.vec4(3e7)];
        let loc = locate(&g);
        let inputs_finite = g.iter().all(all_finite);
        if !inputs_finite {
            assert_eq!(loc.base, Status::NotFinite, "case {i}: non-finite input gave {:?}", loc.base);
        }
        for k in 0..2 {
            if loc.admissible[k] {
                assert!(all_finite(&loc.roots[k]), "case {i}: admissible root {k} not finite");
            }
        }
        let reference = rng.vec4(3e7);
        for rule in [
            RootRule::Orientation(1),
            RootRule::Orientation(-1),
            RootRule::Orientation(0),
            RootRule::Nearest(reference),
        ] {
            let (event, status) = choose(&loc, &rule);
            seen[status.code() as usize] += 1;
            match status {
                Status::Ok | Status::TwoAdmissible => {
                    assert!(all_finite(&event), "case {i}: {status:?} with a non-finite event")
                }
                Status::Degenerate => assert!(all_finite(&event) || all_nan(&event), "case {i}: partial NaN"),
                Status::NotFinite | Status::Ambiguous | Status::NoRealSolution | Status::NoneAdmissible => {
                    assert!(all_nan(&event), "case {i}: {status:?} with a value")
                }
                Status::NoConvergence | Status::OutsideSpan | Status::RankDeficient | Status::TooFewInView => {
                    panic!("case {i}: TX cannot give {status:?}")
                }
            }
            if loc.base != Status::Ok && loc.base != Status::Degenerate {
                assert_eq!(status, loc.base, "case {i}: the base failure must pass through");
            }
        }
    }
    // the driver must reach the interesting statuses, not only NOT_FINITE
    for s in [Status::Ok, Status::Degenerate, Status::NotFinite, Status::NoRealSolution, Status::NoneAdmissible] {
        assert!(seen[s.code() as usize] > 0, "no configuration reached {s:?}: {seen:?}");
    }
}

/// A world line that counts its evaluations; optionally a finite span and
/// a nasty value returned at some proper times.
struct Counted {
    inner: NominalWorldLine,
    span: Option<(DD, DD)>,
    poison_above: f64,
    calls: AtomicUsize,
}

impl WorldLine for Counted {
    fn span(&self) -> (DD, DD) {
        self.span.unwrap_or_else(|| self.inner.span())
    }
    fn event(&self, tau: DD) -> Result<(Vec4, Vec4), EvalError> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        if let Some(s) = self.span {
            check_span(tau, s)?;
        }
        let (x, u) = self.inner.event(tau)?;
        if tau.hi > self.poison_above {
            return Ok(([DD::NAN, x[1], x[2], x[3]], u));
        }
        Ok((x, u))
    }
}

#[test]
fn xt_random_inputs_bounded_evaluations_statuses_match_values() {
    let mut rng = Rng(0x5eed_0002);
    let t19 = 19.0 * 3600.0 * 299_792_458.0;
    let mut ok = 0;
    for i in 0..5_000 {
        let orbit = Constellation::Galileo.orbit(1 + (rng.next() % 27) as usize, rng.next() & 1 == 0).unwrap();
        let span = match rng.next() % 3 {
            0 => None,
            1 => Some((DD::ZERO, DD::from_f64(rng.uniform(0.0, 2.0 * t19)))),
            // ends random, huge, tiny or infinite (NaN ends are not a span), ordered
            _ => {
                let (a, b) = (rng.nasty(t19), rng.nasty(t19));
                let (a, b) = if a.is_nan() || b.is_nan() { (0.0, t19) } else { (a.min(b), a.max(b)) };
                Some((DD::from_f64(a), DD::from_f64(b)))
            }
        };
        let poison_above = if rng.next().is_multiple_of(4) { rng.uniform(0.0, 2.0 * t19) } else { f64::INFINITY };
        let line = Counted { inner: NominalWorldLine::new(orbit), span, poison_above, calls: AtomicUsize::new(0) };
        // user: usually plausible (t near 19 h, |x| up to 1e8 m), sometimes nasty
        let event = if rng.next().is_multiple_of(2) {
            [DD::from_f64(t19 + rng.uniform(-1e12, 1e12)), rng.dd(1e8), rng.dd(1e8), rng.dd(1e8)]
        } else {
            rng.vec4(t19)
        };
        let e = emission_time(&line, &event);
        let calls = line.calls.load(Ordering::Relaxed);
        // the opening float64 steps go through event() too (default event_f64)
        assert!(calls <= MAX_EVALS + 8, "case {i}: {calls} evaluations, budget {MAX_EVALS} + opening");
        assert!(e.evals as usize <= calls.max(1), "case {i}: reported {} evals, made {calls}", e.evals);
        if !all_finite(&event) {
            assert_eq!(e.status, Status::NotFinite, "case {i}");
        }
        match e.status {
            Status::Ok => {
                ok += 1;
                assert!(e.tau.is_finite(), "case {i}: OK with tau {:?}", e.tau);
                let (s0, s1) = line.span();
                assert!(e.tau >= s0 && e.tau <= s1, "case {i}: OK root {:?} outside span", e.tau);
            }
            Status::NoConvergence | Status::OutsideSpan | Status::NotFinite => {
                assert!(e.tau.hi.is_nan(), "case {i}: {:?} with tau {:?}", e.status, e.tau)
            }
            s => panic!("case {i}: XT cannot give {s:?}"),
        }
    }
    assert!(ok > 250, "only {ok} solves succeeded: the driver is not exercising convergence");
}

/// y' = a y + b y^2 + c (componentwise, dimension 2), counting its calls.
struct Riccati {
    a: f64,
    b: f64,
    c: f64,
    calls: AtomicUsize,
}

impl OdeSystem for Riccati {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: DD, y: &[DD], f: &mut [DD]) {
        self.calls.fetch_add(1, Ordering::Relaxed);
        f[0] = y[0] * self.a + y[0] * y[0] * self.b + self.c;
        f[1] = y[1] * (-self.a) + y[0] * self.c;
    }
}

#[test]
fn rk_random_inputs_bounded_rhs_evaluations_results_finite_or_errors() {
    let mut rng = Rng(0x5eed_0003);
    const MAX_STEPS: usize = 400;
    // 16 stages per attempt + 10 for the dense extension per accepted step,
    // plus the starting-step estimate
    const BUDGET: usize = MAX_STEPS * 26 + 8;
    let mut ok = 0;
    for i in 0..1_000 {
        let sys = Riccati { a: rng.nasty(2.0), b: rng.nasty(0.5), c: rng.nasty(1.0), calls: AtomicUsize::new(0) };
        let y0 = [rng.dd(1.0), rng.dd(1.0)];
        let t0 = rng.dd(10.0);
        let t_end = t0 + rng.dd(10.0);
        let rtol = match rng.next() % 4 {
            0 => rng.nasty(1e-15),
            _ => 10f64.powf(rng.uniform(-20.0, -12.0)),
        };
        let h_init = if rng.next().is_multiple_of(3) { Some(rng.dd(1.0)) } else { None };
        let opts = RkOptions { rtol, atol: 0.0, h_init, max_steps: MAX_STEPS, dense: rng.next() & 1 == 0 };
        let r = integrate(&sys, t0, &y0, t_end, &opts);
        let calls = sys.calls.load(Ordering::Relaxed);
        assert!(calls <= BUDGET, "case {i}: {calls} rhs evaluations, budget {BUDGET}");
        match r {
            Ok(sol) => {
                ok += 1;
                assert!(sol.steps() >= 1 && sol.steps() <= MAX_STEPS, "case {i}");
                let y = sol.step_state(sol.steps());
                assert!(y.iter().all(|v| v.is_finite()), "case {i}: Ok with a non-finite end state");
                let (a, b) = sol.t_span();
                assert!(a == t0 && b == t_end, "case {i}: span {a:?}..{b:?}");
                // dense output outside the span is an error, inside finite or an error
                let mid = (t0 + t_end).mul_pow2(0.5);
                if let Ok(v) = sol.eval(mid) {
                    assert!(v.iter().all(|c| c.is_finite()), "case {i}: dense output not finite");
                }
                assert!(sol.eval(t_end + (t_end - t0)).is_err(), "case {i}: eval beyond the span");
            }
            Err(RkError::BadTolerance { .. }) => assert!(!(1e-28..=1e-12).contains(&rtol), "case {i}: rtol {rtol}"),
            Err(RkError::BadSpan) => assert!(!(t0.is_finite() && t_end.is_finite() && t_end > t0), "case {i}"),
            Err(_) => {}
        }
    }
    assert!(ok > 30, "only {ok} integrations succeeded: the driver is not exercising the stepper");
}
