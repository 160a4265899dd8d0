use super::*;
use crate::dynamics::bodies::{state_from_si, Body};
use crate::dynamics::geodesic::{Case, Geodesic};
use crate::rk::OdeSystem;
use crate::worldline::nominal::Constellation;

fn moon_sun(t_end: f64) -> BodiesSolution {
    // rounded DE421-like geocentric states (test inputs only)
    let moon = state_from_si([3.56e8, -1.66e8, -9.5e7], [436.6, 817.3, 276.7]);
    let sun = state_from_si([-2.2e10, -1.3e11, -5.8e10], [2.9e4, -4.5e3, -1.9e3]);
    BodiesSolution::integrate(&[(Body::Moon, moon), (Body::Sun, sun)], DD::from_f64(t_end), 1e-20).unwrap()
}

/// The deviation's derivative from the direct double-double right-hand
/// side at the full state nominal + deviation (barycentric, the Earth from
/// the bodies' double-double dense output):
///   dU' = du/dtau - a_E u0^2 - v_E du0/dtau + rate^2 X_n,
/// a_E the Newtonian pull of the Moon and the Sun on the Earth, in
/// double-double. The big terms cancel in double-double, ~1e-32 of them,
/// far below the float64 rounding under test.
fn oracle(bodies: &BodiesSolution, case: Case, nominal: &NominalWorldLine, tau: DD, dev: &[DD; 8]) -> [DD; 8] {
    let (xn, un) = nominal.eval(tau);
    let t = xn[0] + dev[0];
    let u0 = nominal.gamma + dev[4];
    let s = bodies.state(t).unwrap();
    let mut y = [DD::ZERO; 8];
    y[0] = t;
    y[4] = u0;
    for k in 0..3 {
        y[1 + k] = xn[1 + k] + dev[1 + k] + s[k];
        y[5 + k] = un[1 + k] + dev[5 + k] + s[3 + k] * u0;
    }
    let mut f = [DD::ZERO; 8];
    Geodesic::new(bodies, case).rhs(tau, &y, &mut f);
    let mut a_e = [DD::ZERO; 3];
    for b in 1..bodies.n_bodies() {
        let d = [s[6 * b] - s[0], s[6 * b + 1] - s[1], s[6 * b + 2] - s[2]];
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let w = bodies.gm(b) / (r2 * r2.sqrt());
        for k in 0..3 {
            a_e[k] += w * d[k];
        }
    }
    let rate2 = nominal.rate() * nominal.rate();
    let mut out = [DD::ZERO; 8];
    out[0] = dev[4];
    out[4] = f[4];
    for k in 0..3 {
        out[1 + k] = dev[5 + k];
        out[5 + k] = f[5 + k] - a_e[k] * u0 * u0 - s[3 + k] * f[4] + rate2 * xn[1 + k];
    }
    out
}

/// Oracle: the direct double-double geodesic right-hand side (`oracle`)
/// at deviations of the size seen after two periods (dX ~ 3e4 m, dU ~
/// 1e-8, du0 ~ 1e-8, dt ~ 3e5 m), every case, at times across the span.
/// The acceleration agrees within 1e-14 of the largest term's scale
/// (rate^2 |dX| + the tidal and J2 pulls; measured <= ~2e-16), and du0'
/// within 1e-13 of |gu| u0 ~ 1e-23 /m.
#[test]
fn deviation_rhs_matches_the_direct_double_double_rhs() {
    let orbit = Constellation::Galileo.orbit(5, false).unwrap();
    let nominal = NominalWorldLine::new(orbit);
    let bodies = moon_sun(3.1e13);
    let earth_alone = BodiesSolution::integrate(&[], DD::from_f64(3.1e13), 1e-20).unwrap();
    let mut worst = 0.0f64;
    for name in ["earth", "j2", "all"] {
        let case = Case::parse(name).unwrap();
        let b = if name == "all" { &bodies } else { &earth_alone };
        let sys = EnckeGeodesic::new(b, nominal, case.j2);
        for i in 0..40 {
            let f = i as f64;
            let tau = DD::from_f64(3.0e13 * f / 40.0) + 0.123;
            let dev = [
                DD::from_f64(3e5 * (f / 40.0)),
                DD::from_f64(1.2e4 * (0.7 * f).cos()),
                DD::from_f64(-2.1e4 * (0.3 * f).sin()),
                DD::from_f64(3.3e4 * (f / 40.0)),
                DD::from_f64(1.0026e-8),
                DD::from_f64(4e-9 * (0.5 * f).sin()),
                DD::from_f64(-9e-9),
                DD::from_f64(1.3e-8 * (0.2 * f).cos()),
            ];
            let want = oracle(b, case, &nominal, tau, &dev);
            let mut got = [0.0; 8];
            sys.rhs(&sys.frame(tau - 3e10), tau, &dev.map(|v| v.hi), &mut got);
            let rate2 = (nominal.rate() * nominal.rate()).hi;
            let scale = rate2 * 4e4 + 1e-21;
            for k in 5..8 {
                let e = (want[k] - got[k]).abs().hi / scale;
                worst = worst.max(e);
                assert!(e < 1e-14, "{name} tau {} comp {k}: rel {e:e}", tau.hi);
            }
            let e = (want[4] - got[4]).abs().hi;
            assert!(e <= 1e-13 * want[4].abs().hi.max(1e-30), "{name} du0': {e:e} of {:e}", want[4].hi);
            for k in [0, 1, 2, 3] {
                assert_eq!(got[k], want[k].hi);
            }
        }
    }
    println!("worst acceleration difference: {worst:e} of the scale");
}

/// Invariant: on the nominal circle itself with the Earth alone (no
/// deviation, u0 = gamma) the deviation's acceleration is the paper
/// metric's departure from Schwarzschild's circle, (M/R^3)(S - gamma^2) X_n
/// ~ 1e-10 of the circle's, and nothing of the circle's own acceleration
/// survives (rate^2 R ~ 5e-18 /m would show at 1e-16 of it).
#[test]
fn the_circle_cancels_analytically() {
    let nominal = NominalWorldLine::new(Constellation::Galileo.orbit(1, false).unwrap());
    let b = BodiesSolution::integrate(&[], DD::from_f64(1e13), 1e-20).unwrap();
    let sys = EnckeGeodesic::new(&b, nominal, false);
    let mut f = [0.0; 8];
    let tau = DD::from_f64(4.4e12);
    sys.rhs(&sys.frame(tau + 1e9), tau, &[0.0; 8], &mut f);
    let want = oracle(&b, Case::parse("earth").unwrap(), &nominal, tau, &[DD::ZERO; 8]);
    let circle = (nominal.rate() * nominal.rate() * nominal.orbit.radius_m).hi;
    for k in 5..8 {
        assert!(f[k].abs() < 1e-9 * circle, "comp {k}: {:e} of {circle:e}", f[k]);
        assert!((want[k] - f[k]).abs().hi < 1e-15 * f[k].abs().max(1e-40) + 1e-35, "comp {k}");
    }
}
