//! Engine benchmark and profiling driver (not a test): Galileo satellite 1
//! and the 27-satellite constellation, case all, two periods, from the
//! DE421 segment outputs at the preset epoch (copied below from
//! `rps_rs.ephemeris.geocentric_states`).
//!
//!   cargo run --release --example orbit_bench -- [rtol] [repeats] [x y z]
//!
//! x y z (optional): a reference geocentric position at tau_end (decimal
//! strings, metres, e.g. heyoka's); the position error is then printed.
//! With ORBIT_BENCH_SINGLE set, the constellation is skipped (profiling);
//! ORBIT_BENCH_INTEGRATOR=encke times the Encke integrator (default direct),
//! ORBIT_BENCH_CASE another case than all.

use rps_rs::dd::DD;
use rps_rs::dynamics::bodies::{state_from_spk_terms, BodiesSolution, Body};
use rps_rs::dynamics::geodesic::Case;
use rps_rs::dynamics::Metric;
use rps_rs::worldline::nominal::{CircularOrbit, Constellation};
use rps_rs::worldline::perturbed::{bodies_t_end_m, integrate_satellite, integrate_satellites, Integrator};
use rps_rs::worldline::WorldLine;
use std::sync::Arc;
use std::time::Instant;

const MOON_KM: [[f64; 6]; 3] = [
    [
        351782.58753621764,
        -164219.26527921978,
        -93913.91486399586,
        37262.56655706728,
        69759.53339494822,
        23617.02859364886,
    ],
    [
        4326.938809415939,
        -2019.903023532316,
        -1155.1446187693175,
        458.3309438464438,
        858.0448352699447,
        290.49032330067877,
    ],
    [0.0; 6],
];
const SUN_KM: [[f64; 6]; 3] = [
    [
        -91696.12372768529,
        1018113.8456137741,
        431458.5600547467,
        -1162.3752116119151,
        279.5507177626655,
        153.30298413660088,
    ],
    [
        -21993668.879769936,
        -134606624.96629983,
        -58341887.43281285,
        2587784.248090931,
        -345531.1084901779,
        -149827.83850226706,
    ],
    [
        4326.938809415939,
        -2019.903023532316,
        -1155.1446187693175,
        458.3309438464438,
        858.0448352699447,
        290.49032330067877,
    ],
];

/// Decimal string -> DD (relative error ~1e-30, enough for a 1e-10 m check).
fn parse_dd(s: &str) -> DD {
    let (neg, s) = s.strip_prefix('-').map_or((false, s), |r| (true, r));
    let mut acc = DD::ZERO;
    let mut frac = 0;
    let mut seen_point = false;
    for ch in s.chars() {
        if ch == '.' {
            seen_point = true;
            continue;
        }
        acc = acc * 10.0 + f64::from(ch.to_digit(10).expect("decimal digit"));
        if seen_point {
            frac += 1;
        }
    }
    let v = acc / DD::from_f64(10.0).powi(frac);
    if neg {
        -v
    } else {
        v
    }
}

#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}

extern "C" {
    fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

/// CPU time of the calling thread, seconds (Linux CLOCK_THREAD_CPUTIME_ID):
/// on a shared machine it is far less noisy than the wall time.
fn thread_cpu_s() -> f64 {
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into the valid pointer.
    let rc = unsafe { clock_gettime(3, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime");
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

/// Best wall time and best thread CPU time over `repeats` calls, and the last result.
fn best_of<T>(repeats: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
    let mut out = None;
    for _ in 0..repeats {
        let (t, c) = (Instant::now(), thread_cpu_s());
        let r = f();
        cpu = cpu.min(thread_cpu_s() - c);
        wall = wall.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (wall, cpu, out.expect("repeats >= 1"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let rtol: f64 = args.get(1).map_or(1e-18, |s| s.parse().expect("rtol"));
    let repeats: usize = args.get(2).map_or(5, |s| s.parse().expect("repeats"));
    let reference: Option<Vec<DD>> = (args.len() >= 6).then(|| args[3..6].iter().map(|s| parse_dd(s)).collect());
    let case = Case::parse(&std::env::var("ORBIT_BENCH_CASE").unwrap_or("all".into())).expect("ORBIT_BENCH_CASE");
    let integ = std::env::var("ORBIT_BENCH_INTEGRATOR")
        .ok()
        .map_or(Integrator::Direct, |s| Integrator::parse(&s).expect("ORBIT_BENCH_INTEGRATOR: direct or encke"));
    let orbits: Vec<CircularOrbit> = (1..=27).map(|n| Constellation::Galileo.orbit(n, false).unwrap()).collect();
    let mut init = Vec::new();
    if case.moon {
        init.push((Body::Moon, state_from_spk_terms(&MOON_KM)));
    }
    if case.sun {
        init.push((Body::Sun, state_from_spk_terms(&SUN_KM)));
    }
    let t_end = bodies_t_end_m(&orbits, 2.0);
    let (bodies_s, _, bodies) = best_of(repeats, || BodiesSolution::integrate(&init, t_end, rtol).unwrap());
    let bodies = Arc::new(bodies);
    let (sat_s, sat_cpu_s, run) = best_of(repeats, || {
        integrate_satellite(bodies.clone(), Metric::Paper, integ, case, &orbits[0], 2.0, rtol).unwrap()
    });
    let s = run.stats;
    println!(
        "rtol {rtol:e}: bodies {:.3} ms; satellite 1: {:.3} ms wall, {:.3} ms cpu, {} steps, {} rejected, {} rhs evals ({:.3} us cpu/eval incl. engine)",
        bodies_s * 1e3,
        sat_s * 1e3,
        sat_cpu_s * 1e3,
        s.steps,
        s.rejected,
        s.rhs_evals,
        sat_cpu_s * 1e6 / s.rhs_evals as f64
    );
    let tau_end = run.line.span().1;
    let (x, _) = run.line.event(tau_end).unwrap();
    println!("x_geo(tau_end) = {:?}", [x[1], x[2], x[3]]);
    if let Some(r) = reference {
        let d: Vec<DD> = (0..3).map(|k| x[1 + k] - r[k]).collect();
        let err = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        println!("position error vs reference: {:.3e} m", err.hi);
    }
    if std::env::var_os("ORBIT_BENCH_SINGLE").is_some() {
        return;
    }
    let (all_s, _, runs) =
        best_of(repeats.min(3), || integrate_satellites(&bodies, Metric::Paper, integ, case, &orbits, 2.0, rtol));
    assert!(runs.iter().all(|r| r.is_ok()));
    println!("27 satellites: {:.1} ms on {} rayon threads", all_s * 1e3, rayon::current_num_threads());
}
