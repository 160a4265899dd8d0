use super::*;
use crate::rk::{integrate, OdeSystem, RkOptions};

/// x'' = -w^2 x as a deviation of amplitude `amp` (x(0) = 0, x'(0) = amp w),
/// the sizes of the full quantity being `big` times larger: the shape of an
/// Encke deviation (rtol relative to the orbit, not to the deviation).
struct Oscillator {
    w: f64,
    amp: f64,
    big: f64,
}

impl MixedSystem<2> for Oscillator {
    type Frame = ();
    fn frame(&self, _t: DD) {}
    fn rhs(&self, _frame: &(), _t: DD, y: &[f64; 2], f: &mut [f64; 2]) {
        *f = [y[1], -self.w * self.w * y[0]];
    }
    fn groups(&self) -> Vec<Range<usize>> {
        vec![0..1, 1..2]
    }
    fn sizes(&self, _t: DD, _y: &[DD; 2], out: &mut [f64]) {
        out[0] = self.big * self.amp;
        out[1] = self.big * self.amp * self.w;
    }
}

/// The same system in double-double for the double-double engine.
impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: DD, y: &[DD], f: &mut [DD]) {
        f[0] = y[1];
        f[1] = -(y[0] * self.w * self.w);
    }
}

fn exact(o: &Oscillator, t: DD) -> [DD; 2] {
    let (s, c) = (t * o.w).sin_cos();
    [s * o.amp, c * (o.amp * o.w)]
}

fn opts(rtol: f64, h: f64) -> MixedOptions {
    MixedOptions { rtol, atol: 0.0, h_init: DD::from_f64(h), max_steps: 100_000 }
}

/// Oracle: the closed form A sin(w t) in double-double. 30 periods of a
/// 3e4 m deviation of a 3e7 m orbit (the Encke shape: ~3000 steps at rtol
/// 1e-18 of the orbit). The double-double state keeps the position error at
/// the truncation and float64-stage level: measured 2.3e-12 m at the end
/// (~8e-17 of the amplitude) and at 600 dense-output points; budget 2e-11
/// m. A float64 state would add ~ulp(3e4 m) = 3.6e-12 m of rounding per
/// step, a random walk of ~2e-10 m over these steps.
#[test]
fn oscillator_deviation_matches_its_closed_form() {
    let o = Oscillator { w: 1.0, amp: 3e4, big: 1e3 };
    let t_end = DD::from_f64(60.0) * DD::PI;
    let sol = integrate_mixed(&o, DD::ZERO, &[DD::ZERO, DD::from_f64(3e4)], t_end, &opts(1e-18, 0.1)).unwrap();
    assert!((sol.step_times().len() - 1) > 1000, "{} steps", (sol.step_times().len() - 1));
    let end = sol.eval(t_end).unwrap();
    let ex = exact(&o, t_end);
    let err = (end[0] - ex[0]).abs().hi;
    assert!(err < 2e-11, "end: {err:e} m after {} steps", (sol.step_times().len() - 1));
    let mut worst = 0.0f64;
    for i in 0..600 {
        let t = t_end * ((i as f64 + 0.37) / 600.0);
        let y = sol.eval(t).unwrap();
        worst = worst.max((y[0] - exact(&o, t)[0]).abs().hi);
    }
    assert!(worst < 2e-11, "dense output: {worst:e} m");
    assert_eq!(sol.eval(t_end * 1.01).unwrap_err(), RkError::OutsideSpan { t: (t_end * 1.01).hi });
    assert_eq!(sol.step_state(0)[0], DD::ZERO);
}

/// Oracle: the double-double engine (`rk::integrate`) on the same
/// oscillator at rtol 1e-24: the two agree within the mixed engine's own
/// error (budget 2e-11 m, the closed-form budget above) at the end and
/// between steps, at a loose rtol too (1e-15 of the orbit: measured 4e-9 m,
/// budget 1e-7 m, i.e. the tolerance times the ~3e3 steps... of the same order
/// as the double-double engine at that rtol).
#[test]
fn mixed_engine_agrees_with_the_double_double_engine() {
    let o = Oscillator { w: 2.0, amp: 1e4, big: 1e3 };
    let t_end = DD::from_f64(20.0);
    let y0 = [DD::ZERO, DD::from_f64(2e4)];
    let dd = integrate(&o, DD::ZERO, &y0, t_end, &RkOptions { rtol: 1e-24, ..RkOptions::default() }).unwrap();
    for (rtol, budget) in [(1e-18, 2e-11), (1e-15, 1e-7)] {
        let sol = integrate_mixed(&o, DD::ZERO, &y0, t_end, &opts(rtol, 0.05)).unwrap();
        for i in 0..=50 {
            let t = t_end * (i as f64 / 50.0);
            let (a, b) = (sol.eval(t).unwrap(), dd.eval(t).unwrap());
            assert!((a[0] - b[0]).abs().hi < budget, "rtol {rtol:e} t {}: {:e}", t.hi, (a[0] - b[0]).hi);
        }
    }
}

#[test]
fn bad_settings_are_errors_before_any_step() {
    let o = Oscillator { w: 1.0, amp: 1.0, big: 1.0 };
    let y0 = [DD::ZERO, DD::ONE];
    let run = |t_end: f64, opts: &MixedOptions| integrate_mixed(&o, DD::ZERO, &y0, DD::from_f64(t_end), opts);
    assert_eq!(run(1.0, &opts(1e-30, 0.1)).unwrap_err(), RkError::BadTolerance { rtol: 1e-30 });
    assert_eq!(run(-1.0, &opts(1e-16, 0.1)).unwrap_err(), RkError::BadSpan);
    assert_eq!(run(1.0, &opts(1e-16, 0.0)).unwrap_err(), RkError::BadInitialStep { h: 0.0 });
    let mut few = opts(1e-16, 1e-3);
    few.max_steps = 5;
    assert!(matches!(run(1.0, &few).unwrap_err(), RkError::MaxSteps { .. }));
    let nan = [DD::from_f64(f64::NAN), DD::ONE];
    assert!(matches!(
        integrate_mixed(&o, DD::ZERO, &nan, DD::ONE, &opts(1e-16, 0.1)).unwrap_err(),
        RkError::NonFinite { .. }
    ));
}
