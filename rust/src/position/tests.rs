//! Rust-side tests of the positioning core. Oracles: the light-cone
//! residual itself, exact constructions (emission events placed on the
//! past light cone of a known event), an independent float64 discriminant,
//! and explicit time ordering for causality.

use super::batch::u_error;
use super::fill::{par_fill, Cols, Widths};
use super::jacobian::geometry;
use super::status::Status;
use super::tx::{choose, locate, RootRule};
use super::xt::emission_time;
use crate::dd::DD;
use crate::spacetime::Vec4;
use crate::spacetime::{eta, sub};
use crate::worldline::nominal::{Constellation, NominalWorldLine};
use crate::worldline::{check_span, EvalError, WorldLine};

/// splitmix64: a tiny deterministic generator for test inputs.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        crate::tests::splitmix64(&mut self.0)
    }
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn unit(&mut self) -> [f64; 3] {
        loop {
            let v = [self.uniform(-1., 1.), self.uniform(-1., 1.), self.uniform(-1., 1.)];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n > 0.1 && n <= 1.0 {
                return v.map(|c| c / n);
            }
        }
    }
}

fn galileo(numbers: &[usize]) -> Vec<NominalWorldLine> {
    numbers.iter().map(|&n| NominalWorldLine::new(Constellation::Galileo.orbit(n, false).unwrap())).collect()
}

fn user(rng: &mut Rng, radius_m: f64, hours: f64) -> Vec4 {
    let n = rng.unit();
    let t = hours * 3600.0 * 299_792_458.0;
    [DD::from_f64(t), DD::from_prod(radius_m, n[0]), DD::from_prod(radius_m, n[1]), DD::from_prod(radius_m, n[2])]
}

#[test]
fn xt_residual_is_below_dd_resolution() {
    // oracle: f(tau) = t - t_A - |x - x_A| at the returned tau, evaluated
    // again; budget 1e-17 m (u^2 |t| ~ 3e-19 m plus the world line's rounding)
    let lines = galileo(&[2, 5, 20, 23, 1, 14]);
    let mut rng = Rng(1);
    let mut max_evals = 0;
    for i in 0..2000 {
        let hours = rng.uniform(0.0, 30.0);
        let ev = user(&mut rng, [6.378137e6, 1.5e7, 3e7, 5e7][i % 4], hours);
        for l in &lines {
            let e = emission_time(l, &ev);
            assert_eq!(e.status, Status::Ok);
            max_evals = max_evals.max(e.evals);
            let (x, _) = l.eval(e.tau);
            let d = sub(&ev, &x);
            let f = d[0] - (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
            assert!(f.abs().hi <= 1e-17, "residual {} m", f.hi);
            assert!(d[0].hi > 0.0, "emission in the past");
        }
    }
    assert!(max_evals <= 6, "Newton used {max_evals} evaluations");
    assert!(mean_evals(&lines) <= 3.5);
}

/// Mean evaluations (f64 + DD) per XT solve over a fixed set of users.
fn mean_evals(lines: &[NominalWorldLine]) -> f64 {
    let mut rng = Rng(11);
    let (mut n, mut total) = (0, 0usize);
    for i in 0..400 {
        let ev = user(&mut rng, [6.378137e6, 1.5e7, 3e7, 5e7][i % 4], 11.0 + (i % 15) as f64);
        for l in lines {
            total += emission_time(l, &ev).evals as usize;
            n += 1;
        }
    }
    total as f64 / n as f64
}

/// A nominal line restricted to a finite proper-time span.
struct Spanned(NominalWorldLine, (DD, DD));
impl WorldLine for Spanned {
    fn span(&self) -> (DD, DD) {
        self.1
    }
    fn event(&self, tau: DD) -> Result<(Vec4, Vec4), EvalError> {
        check_span(tau, self.1)?;
        Ok(self.0.eval(tau))
    }
}

#[test]
fn xt_reports_outside_span_and_not_finite() {
    let nom = galileo(&[2])[0];
    let day = 86400.0 * 299_792_458.0;
    let line = Spanned(nom, (DD::from_f64(0.0), DD::from_f64(day)));
    let mut rng = Rng(2);
    let inside = user(&mut rng, 1.5e7, 12.0);
    let e = emission_time(&line, &inside);
    assert_eq!(e.status, Status::Ok);
    let free = emission_time(&nom, &inside);
    // a different first guess (the default event_f64), the same root to 1e-17 m
    assert!((e.tau - free.tau).abs().hi <= 1e-17, "span changed an interior solve");
    for hours in [-1.0, 0.0, 30.0] {
        // t = 0: the emission is before tau = 0 (light time ~ 0.1 s)
        let ev = user(&mut rng, 1.5e7, hours);
        let e = emission_time(&line, &ev);
        assert_eq!(e.status, Status::OutsideSpan, "hours {hours}");
        assert!(e.tau.is_nan());
    }
    let mut bad = inside;
    bad[2] = DD::NAN;
    assert_eq!(emission_time(&nom, &bad).status, Status::NotFinite);
}

/// Four emission events on the past light cone of `x`, at distances ~r and
/// directions ~n: spatial offsets d = r n, time offset |d| in DD, so the
/// cone is exact to u^2 (the construction the TX must invert).
fn on_past_cone(x: &Vec4, r: [f64; 4], n: [[f64; 3]; 4]) -> [Vec4; 4] {
    let mut g = [[DD::ZERO; 4]; 4];
    for a in 0..4 {
        let d = [0, 1, 2].map(|k| DD::from_prod(r[a], n[a][k]));
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        g[a] = [x[0] - len, x[1] - d[0], x[2] - d[1], x[3] - d[2]];
    }
    g
}

fn spatial_dist(a: &Vec4, b: &Vec4) -> f64 {
    let d = sub(a, b);
    (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt().hi
}

#[test]
fn round_trip_on_galileo_and_orientation_picks_the_true_root() {
    // oracle: the true event; XT then TX on the same nominal lines.
    // Budget 1e-15 m for |J| > 1e-3 (the criterion).
    let lines = galileo(&[2, 5, 20, 23]);
    let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
    let mut rng = Rng(3);
    let mut two = 0;
    for i in 0..4000 {
        let ev = user(&mut rng, [6.378137e6, 1.5e7, 3e7, 5e7][i % 4], 11.0 + 2.0 * (i % 8) as f64);
        let ue = u_error(&ev, &refs, &refs);
        if ue.jacobian_xt.abs() <= 1e-3 {
            continue;
        }
        assert!(matches!(ue.status, Status::Ok | Status::TwoAdmissible), "{:?}", ue.status);
        assert!(ue.delta_d.hi <= 1e-15 && ue.delta_t.abs().hi <= 1e-15, "dd {} dt {}", ue.delta_d.hi, ue.delta_t.hi);
        two += (ue.status == Status::TwoAdmissible) as usize;
        // the orientation rule with the true sign of J picks the same root
        let o = if ue.jacobian_xt > 0.0 { 1 } else { -1 };
        let (x, st) = choose(&ue.fix.location, &RootRule::Orientation(o));
        assert!(matches!(st, Status::Ok | Status::TwoAdmissible));
        assert!(spatial_dist(&x, &ev) <= 1e-15);
    }
    assert!(two > 0, "no bifurcation user met: the orientation check was vacuous");
}

#[test]
fn geometry_matches_its_closed_form() {
    // oracle: J = D / prod(u^0 + n.u) and V_T = |D|/6 for static
    // "satellites" (u = (1, 0, 0, 0)), where J = D exactly; and the regular
    // tetrahedron volume 8 / (9 sqrt 3) for unit vectors at its vertices.
    let x: Vec4 = [DD::from_f64(1e8), DD::ZERO, DD::ZERO, DD::ZERO];
    let s = 1.0 / 3f64.sqrt();
    let n = [[s, s, s], [s, -s, -s], [-s, s, -s], [-s, -s, s]];
    let g = on_past_cone(&x, [2e7, 2.5e7, 3e7, 3.5e7], n);
    let u0: Vec4 = [DD::ONE, DD::ZERO, DD::ZERO, DD::ZERO];
    let geo = geometry(&x, &[(g[0], u0), (g[1], u0), (g[2], u0), (g[3], u0)]);
    let vt_regular = 8.0 / (9.0 * 3f64.sqrt());
    assert!((geo.vt - vt_regular).abs() <= 1e-15);
    assert!((geo.jacobian.abs() - 6.0 * vt_regular).abs() <= 1e-14);
}

/// Independent float64 discriminant sign: origin g_1 (not g_4), null vector
/// by Gaussian elimination of the 3x4 system, particular solution with the
/// null vector's largest component set to zero. Returns (disc, scale).
fn f64_discriminant(g: &[Vec4; 4]) -> Option<(f64, f64)> {
    let o = g[0];
    let e: Vec<[f64; 4]> = (1..4).map(|a| sub(&g[a], &o).map(|c| c.hi)).collect();
    let et = |v: &[f64; 4], w: &[f64; 4]| -v[0] * w[0] + v[1] * w[1] + v[2] * w[2] + v[3] * w[3];
    // rows: eta(y, e_a) = Omega_a  ->  (-e0, e1, e2, e3) . y = Omega_a
    let mut m: Vec<[f64; 5]> = e.iter().map(|v| [-v[0], v[1], v[2], v[3], et(v, v) / 2.0]).collect();
    let mut piv = Vec::new();
    let mut row = 0;
    for col in 0..4 {
        if row == 3 {
            break;
        }
        let p = (row..3).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[p][col].abs() < 1e-300 {
            continue;
        }
        m.swap(row, p);
        for i in 0..3 {
            if i != row {
                let f = m[i][col] / m[row][col];
                let pivot = m[row];
                for (x, &p) in m[i].iter_mut().zip(&pivot) {
                    *x -= f * p;
                }
            }
        }
        piv.push(col);
        row += 1;
    }
    if piv.len() < 3 {
        return None;
    }
    let free = (0..4).find(|c| !piv.contains(c))?;
    let mut n = [0.0; 4];
    let mut yp = [0.0; 4];
    n[free] = 1.0;
    for (r, &c) in piv.iter().enumerate() {
        n[c] = -m[r][free] / m[r][c];
        yp[c] = m[r][4] / m[r][c];
    }
    let (a, b, c) = (et(&n, &n), et(&yp, &n), et(&yp, &yp));
    Some((b * b - a * c, b * b + (a * c).abs()))
}

#[test]
fn a_million_configurations_without_panic_with_consistent_statuses() {
    // 1e6 configurations: half exact (emissions on the past cone of a known
    // event, a quarter of those nearly coplanar directions), half arbitrary
    // events. Checks: roots satisfy the four light-cone equations (budget
    // 1e-20 relative to |e|^2), admissible flags equal the explicit time
    // ordering, chi timelike never has two admissible roots, the true event
    // is recovered as a root, NoRealSolution agrees with the f64
    // discriminant where that is clearly signed (|disc| > 1e-6 scale).
    let mut rng = Rng(4);
    let mut counts = [0usize; 9];
    let mut checked_disc = 0;
    for i in 0..1_000_000 {
        let exact = i % 2 == 0;
        let mut budget = f64::NAN;
        let x: Vec4 = [rng.uniform(-1e8, 1e8), rng.uniform(-5e7, 5e7), rng.uniform(-5e7, 5e7), rng.uniform(-5e7, 5e7)]
            .map(DD::from_f64);
        let g = if exact {
            let mut n = [rng.unit(), rng.unit(), rng.unit(), rng.unit()];
            if i % 8 == 0 {
                // nearly coplanar directions: z component ~ 1e-9 ... 1e-3
                let eps = 10f64.powf(rng.uniform(-9.0, -3.0));
                for v in n.iter_mut() {
                    v[2] *= eps;
                    let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    *v = v.map(|c| c / s);
                }
            }
            let r = [0; 4].map(|_| rng.uniform(1e5, 6e7));
            let rows = n.map(|v| [1.0, v[0], v[1], v[2]].map(DD::from_f64));
            let d = crate::spacetime::det4(&rows).abs().hi;
            let (rmin, rmax) = r.iter().fold((f64::MAX, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
            // conditioning of the inverse: grows as rmax/|D| and rmax/rmin
            budget = 1e-28 * rmax * (rmax / rmin) / d;
            on_past_cone(&x, r, n)
        } else {
            [0; 4].map(|_| {
                [rng.uniform(-3e7, 3e7), rng.uniform(-3e7, 3e7), rng.uniform(-3e7, 3e7), rng.uniform(-3e7, 3e7)]
                    .map(DD::from_f64)
            })
        };
        let loc = locate(&g);
        let (ev, st) = choose(&loc, &RootRule::Nearest(x));
        counts[st.code() as usize] += 1;
        let size: f64 = (0..3).map(|a| eta(&sub(&g[a], &g[3]), &sub(&g[a], &g[3])).abs().hi).fold(0.0, f64::max) + 1.0;
        for k in 0..2 {
            let root = loc.roots[k];
            if !root[0].is_finite() {
                assert!(!loc.admissible[k]);
                continue;
            }
            let mut future = true;
            for ga in &g {
                let l = sub(&root, ga);
                let q = eta(&l, &l).abs().hi;
                let l2 = l.iter().map(|c| c.hi * c.hi).sum::<f64>();
                assert!(q <= 1e-20 * (size + l2), "light-cone residual {q} at config {i}");
                future &= l[0].hi >= 0.0;
            }
            assert_eq!(future, loc.admissible[k], "config {i}");
        }
        if loc.chi_class < 0 {
            assert!(
                !(loc.admissible[0] && loc.admissible[1]) || loc.double_root,
                "chi timelike, two admissible roots, config {i}"
            );
        }
        match st {
            Status::Ok | Status::Degenerate => {}
            Status::TwoAdmissible => assert!(loc.admissible[0] && loc.admissible[1]),
            Status::NoneAdmissible => assert!(!loc.admissible[0] && !loc.admissible[1]),
            Status::NoRealSolution => assert!(loc.roots[0][0].is_nan() && loc.roots[1][0].is_nan()),
            s => panic!("unexpected status {s:?}"),
        }
        if exact && st != Status::Degenerate {
            assert!(st != Status::NoRealSolution && st != Status::NoneAdmissible, "config {i}: {st:?}");
            // oracle: the exact event; budget in metres from the conditioning
            let best = spatial_dist(&loc.roots[0], &x).min(spatial_dist(&loc.roots[1], &x));
            assert!(best <= budget, "config {i}: true event {best} m from the roots, budget {budget}");
            if st != Status::Ok || !loc.double_root {
                // nearest-to-truth rule picked the root nearest the truth
                assert!(spatial_dist(&ev, &x) <= best || st == Status::Ok);
            }
        }
        // (the f64 reference is itself ill-conditioned on the nearly coplanar set)
        let reference = if i % 8 == 0 { None } else { f64_discriminant(&g) };
        if let Some((disc, scale)) = reference {
            if disc.abs() > 1e-6 * scale {
                checked_disc += 1;
                assert_eq!(disc < 0.0, st == Status::NoRealSolution, "config {i}: f64 disc {disc}, status {st:?}");
            }
        }
    }
    assert!(
        counts[Status::NoRealSolution as usize] > 1000 && counts[Status::TwoAdmissible as usize] > 1000,
        "{counts:?}"
    );
    assert!(checked_disc > 800_000, "{checked_disc}");
}

#[test]
fn emission_fill_is_independent_of_chunk_and_threads() {
    // oracle: the sequential solves, one by one
    let lines = galileo(&[2, 5, 20, 23]);
    let k = lines.len();
    let mut rng = Rng(5);
    let events: Vec<Vec4> = (0..500).map(|_| user(&mut rng, 3e7, 15.0)).collect();
    let base: Vec<f64> =
        events.iter().flat_map(|e| lines.iter().map(|l| emission_time(l, e).tau)).flat_map(|t| [t.hi, t.lo]).collect();
    let widths = Widths { f64s: vec![2], ..Default::default() };
    for (threads, chunk) in [(1, 7), (2, 1), (4, 64), (3, 1000)] {
        let mut got = vec![0.0; base.len()];
        let cols = Cols { f64s: vec![&mut got], ..Default::default() };
        super::batch::with_threads(Some(threads), || {
            par_fill(
                events.len() * k,
                chunk,
                cols,
                &widths,
                |i| emission_time(&lines[i % k], &events[i / k]).tau,
                |t, r, j| r.dd(0, j, [*t]),
            )
        })
        .unwrap()
        .unwrap();
        assert!(got.iter().zip(&base).all(|(a, b)| a.to_bits() == b.to_bits()), "threads {threads} chunk {chunk}");
    }
}

/// A wiggling timelike line: x = A sin(w tau), t = gamma tau, speed A w < 1;
/// strong curvature makes plain Newton overshoot, so the bracket and
/// bisection safeguards do the work. With `speed > 1` it is superluminal and
/// f is no longer monotone.
struct Wiggle {
    amp: f64,
    w: f64,
}
impl WorldLine for Wiggle {
    fn span(&self) -> (DD, DD) {
        (DD::from_f64(f64::NEG_INFINITY), DD::from_f64(f64::INFINITY))
    }
    fn event(&self, tau: DD) -> Result<(Vec4, Vec4), EvalError> {
        let (s, c) = (tau * self.w).sin_cos();
        let v = self.amp * self.w;
        let g = (1.0 + v * v).sqrt();
        Ok(([tau * g, s * self.amp, DD::ZERO, DD::ZERO], [DD::from_f64(g), c * v, DD::ZERO, DD::ZERO]))
    }
}

#[test]
fn xt_safeguards_converge_on_a_wiggling_line_and_never_hang() {
    // oracle: the light-cone residual at the returned tau (budget 1e-20 m at
    // these small times); superluminal lines must end in a status, not a hang
    let mut rng = Rng(6);
    let mut statuses = std::collections::HashMap::new();
    let mut max_evals = [0u8; 2];
    for i in 0..2000 {
        let line = Wiggle { amp: 1e3, w: if i % 2 == 0 { 5e-4 } else { 3e-3 } };
        let ev: Vec4 = [rng.uniform(1e3, 1e5), rng.uniform(-5e3, 5e3), rng.uniform(-5e3, 5e3), 0.0].map(DD::from_f64);
        let e = emission_time(&line, &ev);
        *statuses.entry((i % 2, e.status.code())).or_insert(0) += 1;
        max_evals[i % 2] = max_evals[i % 2].max(e.evals);
        if e.status == Status::Ok {
            let (x, _) = line.event(e.tau).unwrap();
            let d = sub(&ev, &x);
            let f = d[0] - (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
            assert!(f.abs().hi <= 1e-20, "residual {} m, line {i}", f.hi);
        } else {
            assert_eq!(i % 2, 1, "timelike line failed: {:?}", e.status);
            assert!(e.tau.is_nan());
        }
    }
    assert_eq!(statuses.get(&(0, 0)), Some(&1000), "{statuses:?}");
    // the plain Newton path alone would need at most 4: the safeguards ran
    assert!(max_evals[0] > 4 && max_evals[1] > 4, "{max_evals:?}");
}

// ---- all-in-view least squares (least_squares.rs) ----

use super::least_squares::{locate_lsq, locate_lsq_from, residuals, LsqFix};

/// XT proper times of `ev` on every line (all must converge).
fn xt_taus(lines: &[&dyn WorldLine], ev: &Vec4) -> Vec<DD> {
    lines
        .iter()
        .map(|l| {
            let e = emission_time(*l, ev);
            assert_eq!(e.status, Status::Ok);
            e.tau
        })
        .collect()
}

fn max_component_err(a: &Vec4, b: &Vec4) -> f64 {
    sub(a, b).iter().fold(0.0, |m, c| m.max(c.abs().hi))
}

/// Rows (1, -n_A) at x and J^T r (float64), for the orthogonality check.
fn jt_r(x: &Vec4, g: &[Vec4], r: &[f64]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (ga, ra) in g.iter().zip(r) {
        let d = sub(x, ga).map(|c| c.hi);
        let rho = (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
        out[0] += ra;
        for k in 1..4 {
            out[k] -= d[k] / rho * ra;
        }
    }
    out
}

#[test]
fn lsq_recovers_the_true_event_from_exact_emission_coordinates() {
    // oracle: the true event; tau^A by XT on the same nominal lines, N = 5..8.
    // Budget 1e-15 m in every component (t, x, y, z).
    let sets: [&[usize]; 4] =
        [&[2, 5, 20, 23, 1], &[2, 5, 20, 23, 1, 14], &[3, 7, 11, 16, 19, 25, 27], &[1, 4, 8, 10, 13, 17, 22, 26]];
    let mut rng = Rng(21);
    let (mut worst, mut max_it, mut total_it, mut count) = (0.0f64, 0u8, 0usize, 0usize);
    for (s, set) in sets.iter().enumerate() {
        let lines = galileo(set);
        let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
        for i in 0..300 {
            let ev = user(&mut rng, [6.378137e6, 1.5e7, 3e7, 5e7][i % 4], 1.0 + (i % 29) as f64);
            let tau = xt_taus(&refs, &ev);
            let fix = locate_lsq_from(&refs, &tau, &RootRule::Orientation(0));
            assert_eq!(fix.status, Status::Ok, "set {s} user {i}");
            let err = max_component_err(&fix.event, &ev);
            assert!(err <= 1e-15, "set {s} user {i}: error {err} m after {} iterations", fix.iterations);
            assert!(fix.residuals.iter().all(|r| r.abs() <= 1e-15), "{:?}", fix.residuals);
            assert_eq!(fix.residuals.len(), set.len());
            worst = worst.max(err);
            max_it = max_it.max(fix.iterations);
            total_it += fix.iterations as usize;
            count += 1;
        }
    }
    eprintln!("lsq exact N=5..8: worst {worst:e} m, iterations max {max_it} mean {}", total_it as f64 / count as f64);
    assert!(max_it <= 4, "{max_it} iterations");
}

#[test]
fn lsq_with_four_satellites_is_the_tx_root() {
    // oracle: TX's admissible root nearest the true event (the existing
    // round trip), both from the same XT proper times. Budget 1e-15 m in
    // every component, for |J| > 1e-3 as in the TX round-trip test.
    let lines = galileo(&[2, 5, 20, 23]);
    let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
    let mut rng = Rng(22);
    let (mut worst, mut two, mut max_it) = (0.0f64, 0, 0u8);
    for i in 0..2000 {
        let ev = user(&mut rng, [6.378137e6, 1.5e7, 3e7, 5e7][i % 4], 11.0 + 2.0 * (i % 8) as f64);
        let ue = u_error(&ev, &refs, &refs);
        if ue.jacobian_xt.abs() <= 1e-3 {
            continue;
        }
        let rule = RootRule::Nearest(ev);
        let fix = locate_lsq_from(&refs, &ue.tau, &rule);
        assert_eq!(fix.status, ue.fix.status, "user {i}");
        let err = max_component_err(&fix.event, &ue.fix.event);
        assert!(err <= 1e-15, "user {i}: {err} m from the TX root");
        worst = worst.max(err);
        max_it = max_it.max(fix.iterations);
        two += (fix.status == Status::TwoAdmissible) as usize;
    }
    eprintln!("lsq N=4 vs TX: worst {worst:e} m, max iterations {max_it}, {two} two-admissible users");
    assert!(two > 0, "no bifurcation user: the rule was not exercised");
}

#[test]
fn lsq_noisy_residuals_are_a_least_squares_fit() {
    // tau^A perturbed by up to 1e-3 m. Oracles: the normal equations
    // J^T r = 0 (|J^T r|_inf <= 1e-12 |r|_2 sqrt(N), float64 precision of the
    // sum), S at the fit <= S at the true event (a feasible point) and <= S
    // at TX's start; the fit within 1 m of the truth.
    let lines = galileo(&[2, 5, 20, 23, 1, 14, 8]);
    let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
    let mut rng = Rng(23);
    let mut worst_ortho = 0.0f64;
    for i in 0..500 {
        let ev = user(&mut rng, [6.378137e6, 1.5e7, 3e7][i % 3], 2.0 + (i % 20) as f64);
        let tau: Vec<DD> = xt_taus(&refs, &ev).into_iter().map(|t| t + rng.uniform(-1e-3, 1e-3)).collect();
        let g: Vec<Vec4> = refs.iter().zip(&tau).map(|(l, &t)| l.position(t).unwrap()).collect();
        let fix: LsqFix = locate_lsq(&g, &RootRule::Orientation(0));
        assert_eq!(fix.status, Status::Ok, "user {i}");
        let ss = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
        let s_fit = ss(&fix.residuals);
        let s_true = ss(&residuals(&ev, &g).iter().map(|r| r.hi).collect::<Vec<_>>());
        let tx = locate(&[g[0], g[1], g[2], g[3]]);
        let (x0, _) = choose(&tx, &RootRule::Nearest(ev));
        let s_start = ss(&residuals(&x0, &g).iter().map(|r| r.hi).collect::<Vec<_>>());
        assert!(s_fit <= s_true && s_fit <= s_start, "user {i}: S fit {s_fit} true {s_true} start {s_start}");
        let norm_r = s_fit.sqrt();
        assert!(norm_r > 1e-6, "noise vanished");
        let o = jt_r(&fix.event, &g, &fix.residuals).iter().fold(0.0f64, |m, c| m.max(c.abs())) / norm_r;
        assert!(o <= 1e-12 * (g.len() as f64).sqrt(), "user {i}: |J^T r| / |r| = {o}");
        worst_ortho = worst_ortho.max(o);
        assert!(max_component_err(&fix.event, &ev) <= 1.0);
    }
    eprintln!("lsq noisy: worst |J^T r|_inf / |r|_2 = {worst_ortho:e}");
}

#[test]
fn lsq_bad_input_is_a_status_never_a_panic() {
    let nom = galileo(&[2, 5, 20, 23, 1]);
    let refs: Vec<&dyn WorldLine> = nom.iter().map(|l| l as &dyn WorldLine).collect();
    let mut rng = Rng(24);
    let ev = user(&mut rng, 1.5e7, 12.0);
    let tau = xt_taus(&refs, &ev);
    let rule = RootRule::Orientation(0);
    // NaN / inf proper time
    for bad in [f64::NAN, f64::INFINITY] {
        let mut t = tau.clone();
        t[4] = DD::from_f64(bad);
        let f = locate_lsq_from(&refs, &t, &rule);
        assert_eq!(f.status, Status::NotFinite);
        assert!(f.event.iter().all(|c| c.is_nan()) && f.residuals.iter().all(|r| r.is_nan()));
    }
    // outside a finite span
    let day = 86400.0 * 299_792_458.0;
    let sp: Vec<Spanned> = nom.iter().map(|l| Spanned(*l, (DD::ZERO, DD::from_f64(day)))).collect();
    let sr: Vec<&dyn WorldLine> = sp.iter().map(|l| l as &dyn WorldLine).collect();
    let mut t = tau.clone();
    t[2] = DD::from_f64(2.0 * day);
    assert_eq!(locate_lsq_from(&sr, &t, &rule).status, Status::OutsideSpan);
    // fewer than four, one satellite repeated five times, two satellites
    assert_eq!(locate_lsq_from(&refs[..3], &tau[..3], &rule).status, Status::RankDeficient);
    let same = vec![nom[0].eval(tau[0]).0; 5];
    assert_eq!(locate_lsq(&same, &rule).status, Status::RankDeficient);
    let pair: Vec<Vec4> = (0..6).map(|a| nom[a % 2].eval(tau[a % 2]).0).collect();
    let st = locate_lsq(&pair, &rule).status;
    assert!(st != Status::Ok && st != Status::TwoAdmissible, "{st:?}");
    // arbitrary events: any status, bounded iterations, NaN exactly on failure
    let mut seen = std::collections::BTreeMap::new();
    for i in 0..20000 {
        let n = 4 + i % 5;
        let g: Vec<Vec4> = (0..n)
            .map(|_| {
                [rng.uniform(-3e7, 3e7), rng.uniform(-3e7, 3e7), rng.uniform(-3e7, 3e7), rng.uniform(-3e7, 3e7)]
                    .map(DD::from_f64)
            })
            .collect();
        let f = locate_lsq(&g, &rule);
        *seen.entry(f.status.name()).or_insert(0) += 1;
        assert!(f.iterations as usize <= super::least_squares::MAX_ITER);
        let ok = matches!(f.status, Status::Ok | Status::TwoAdmissible);
        assert_eq!(ok, f.event.iter().all(|c| c.is_finite()), "config {i}: {:?}", f.status);
        assert_eq!(f.residuals.len(), n);
    }
    eprintln!("lsq arbitrary configurations: {seen:?}");
}

#[test]
fn lsq_fill_is_independent_of_chunk_and_threads() {
    // oracle: the sequential fixes, one by one (event, residuals, status bits)
    let lines = galileo(&[2, 5, 20, 23, 1, 14]);
    let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
    let k = refs.len();
    let mut rng = Rng(25);
    let taus: Vec<Vec<DD>> = (0..300)
        .map(|_| xt_taus(&refs, &user(&mut rng, 3e7, 15.0)).into_iter().map(|t| t + rng.uniform(-1e-3, 1e-3)).collect())
        .collect();
    let rule = RootRule::Orientation(0);
    let one = |f: &LsqFix| -> Vec<f64> {
        let mut v: Vec<f64> = f.event.iter().flat_map(|c| [c.hi, c.lo]).collect();
        v.extend(&f.residuals);
        v.push(f.status.code() as f64);
        v
    };
    let base: Vec<f64> = taus.iter().flat_map(|t| one(&locate_lsq_from(&refs, t, &rule))).collect();
    let widths = Widths { f64s: vec![8 + k + 1], ..Default::default() };
    for (threads, chunk) in [(1, 7), (2, 1), (4, 64), (3, 1000)] {
        let mut got = vec![0.0; base.len()];
        let cols = Cols { f64s: vec![&mut got], ..Default::default() };
        super::batch::with_threads(Some(threads), || {
            par_fill(
                taus.len(),
                chunk,
                cols,
                &widths,
                |i| locate_lsq_from(&refs, &taus[i], &rule),
                |f, r, j| r.f64s(0, j, one(f)),
            )
        })
        .unwrap()
        .unwrap();
        assert!(got.iter().zip(&base).all(|(a, b)| a.to_bits() == b.to_bits()), "threads {threads} chunk {chunk}");
    }
}

/// A random event x (t in 1e12..1e13 m, |x_k| <= `x_m`) and n emission
/// events on its past cone at distances in `r_m` (`on_past_cone`).
fn emissions_on_cone(rng: &mut Rng, x_m: f64, r_m: (f64, f64), n: usize) -> (Vec4, Vec<Vec4>) {
    let x: Vec4 = [rng.uniform(1e12, 1e13), rng.uniform(-x_m, x_m), rng.uniform(-x_m, x_m), rng.uniform(-x_m, x_m)]
        .map(DD::from_f64);
    let mut g: Vec<Vec4> = Vec::new();
    while g.len() < n {
        let r = [0; 4].map(|_| rng.uniform(r_m.0, r_m.1));
        g.extend(on_past_cone(&x, r, [rng.unit(), rng.unit(), rng.unit(), rng.unit()]));
    }
    g.truncate(n);
    (x, g)
}

#[test]
fn bancroft_start_solves_exact_configurations() {
    // oracle: the exact event of `on_past_cone` (N = 4..7 emissions); the
    // float64 closed form must have a candidate within 1 m of it (a start:
    // kappa(M) ~ 1e6..1e8 times 1e-16 of |h| ~ 1e7..1e8 m leaves ~1e-2 m at worst)
    let mut rng = Rng(26);
    let (mut worst, mut worst_fast, mut given_up) = (0.0f64, 0.0f64, 0usize);
    for i in 0..2000 {
        let (x, g) = emissions_on_cone(&mut rng, 3e7, (2e7, 3e7), 4 + i % 4);
        let cands = super::bancroft::bancroft(&g);
        let best = cands.iter().map(|c| max_component_err(c, &x)).fold(f64::INFINITY, f64::min);
        assert!(best <= 1.0, "config {i}: best candidate {best} m away ({} candidates)", cands.len());
        worst = worst.max(best);
        // the unpivoted QR: the same bound, or no candidate (the caller then starts from TX)
        let rows = super::bancroft::Rows::new(&g);
        let fast: Vec<Vec4> = super::bancroft::bancroft_fast(&rows).iter().map(|y| rows.event(y)).collect();
        let best_fast = fast.iter().map(|c| max_component_err(c, &x)).fold(f64::INFINITY, f64::min);
        assert!(fast.is_empty() || best_fast <= 1.0, "config {i}: fast candidate {best_fast} m away");
        given_up += fast.is_empty() as usize;
        worst_fast = worst_fast.max(if fast.is_empty() { 0.0 } else { best_fast });
    }
    assert!(given_up < 20, "bancroft_fast gave no candidate for {given_up} of 2000 configurations");
    eprintln!("bancroft: worst start error {worst:e} m (fast: {worst_fast:e} m, none for {given_up})");
}

/// The candidates of `bancroft_fast`'s equations (its rows and its
/// quadratic, `bancroft::row` and `bancroft::candidates`) with nalgebra's
/// Householder QR (its `QR`, `q_tr_mul`, triangular solve) in place of the
/// written-out one: the oracle of that QR, which must agree with it.
fn bancroft_by_nalgebra(rows: &super::bancroft::Rows) -> Vec<[f64; 4]> {
    use super::bancroft::{candidates, row};
    use nalgebra::{Dyn, OMatrix, U2, U4};
    let mb: Vec<([f64; 4], [f64; 2])> = rows.h.iter().map(row).collect();
    let m = OMatrix::<f64, Dyn, U4>::from_fn(mb.len(), |a, k| mb[a].0[k]);
    let mut rhs = OMatrix::<f64, Dyn, U2>::from_fn(mb.len(), |a, k| mb[a].1[k]);
    let qr = m.qr();
    let r = qr.r();
    qr.q_tr_mul(&mut rhs);
    let x = r.fixed_view::<4, 4>(0, 0).solve_upper_triangular(&rhs.fixed_rows::<4>(0)).unwrap();
    candidates([0, 1, 2, 3].map(|k| x[(k, 0)]), [0, 1, 2, 3].map(|k| x[(k, 1)]))
}

#[test]
fn bancroft_fast_agrees_with_nalgebras_householder_qr() {
    // oracle: nalgebra's QR of the same N x 4 system (N = 5..40) on GNSS-like configurations around
    // random events, the same number of candidates, each within 1e-11 of max(|y|, |h|) (|h| ~ 3e7 m:
    // 3e-4 m for the root near the event; seen: 1.1e-14)
    let mut rng = Rng(31);
    let mut worst = 0.0f64;
    for i in 0..2000 {
        let n = 5 + i % 36;
        let (_, g) = emissions_on_cone(&mut rng, 7e6, (2e7, 2.6e7), n);
        let rows = super::bancroft::Rows::new(&g);
        let ours = super::bancroft::bancroft_fast(&rows);
        let oracle = bancroft_by_nalgebra(&rows);
        assert!(!ours.is_empty(), "config {i}: no candidate");
        assert_eq!(ours.len(), oracle.len(), "config {i} (N = {n}): candidates");
        let size = rows.h.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for y in &ours {
            let d = oracle
                .iter()
                .map(|o| (0..4).fold(0.0f64, |m, k| m.max((y[k] - o[k]).abs())))
                .fold(f64::INFINITY, f64::min);
            // relative to the larger of |y| and |h|: the far root (~6e8 m) moves by ~1e-13 of itself
            let scale = y.iter().fold(size, |m, v| m.max(v.abs()));
            assert!(d <= 1e-11 * scale, "config {i} (N = {n}): candidate {d:e} m from nalgebra's (scale {scale:e} m)");
            worst = worst.max(d / scale);
        }
    }
    eprintln!("bancroft_fast vs nalgebra: worst {worst:e} of max(|y|, |h|)");
}

#[test]
fn lsq_starts_from_bancroft_when_the_first_four_are_degenerate() {
    // the first satellite repeated in the first four: TX is Degenerate (chi
    // zero), Bancroft starts. Oracle: the true event, 1e-15 m per component.
    let lines = galileo(&[2, 5, 20, 23, 1, 14]);
    let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
    let mut rng = Rng(27);
    for i in 0..200 {
        let ev = user(&mut rng, [6.378137e6, 1.5e7, 3e7][i % 3], 3.0 + (i % 20) as f64);
        let tau = xt_taus(&refs, &ev);
        let mut g: Vec<Vec4> = refs.iter().zip(&tau).map(|(l, &t)| l.position(t).unwrap()).collect();
        g.insert(1, g[0]);
        assert_eq!(locate(&[g[0], g[1], g[2], g[3]]).base, Status::Degenerate);
        let fix = locate_lsq(&g, &RootRule::Orientation(0));
        assert_eq!(fix.status, Status::Ok, "user {i}");
        assert!(max_component_err(&fix.event, &ev) <= 1e-15, "user {i}: {:e} m", max_component_err(&fix.event, &ev));
    }
}

/// Galileo satellites with the radius changed by `dr_m` (TX lines of the
/// selection tests: Delta_d of ~ a kilometre, different per tuple).
fn galileo_shifted(numbers: &[usize], dr_m: f64) -> Vec<NominalWorldLine> {
    numbers
        .iter()
        .map(|&n| {
            let mut o = Constellation::Galileo.orbit(n, false).unwrap();
            o.radius_m += dr_m;
            NominalWorldLine::new(o)
        })
        .collect()
}

/// Users, XT proper times on `xt` (some NaN) and random visibility masks.
fn selection_inputs(xt: &[&dyn WorldLine], users: usize, seed: u64) -> Vec<(Vec4, Vec<DD>, Vec<bool>)> {
    let mut rng = Rng(seed);
    (0..users)
        .map(|i| {
            let hours = rng.uniform(5.0, 25.0);
            let ev = user(&mut rng, [6.378137e6, 1.5e7, 3e7, 5e7][i % 4], hours);
            let mut tau = xt_taus(xt, &ev);
            let p_vis = [1.0, 0.8, 0.5, 0.3][i % 4];
            let vis: Vec<bool> = (0..xt.len()).map(|_| rng.uniform(0.0, 1.0) < p_vis).collect();
            if i % 5 == 0 {
                let k = (rng.next() % xt.len() as u64) as usize;
                tau[k] = DD::NAN;
            }
            (ev, tau, vis)
        })
        .collect()
}

fn selection_bits(s: &super::select::Selection) -> Vec<u64> {
    let mut v: Vec<u64> = s.chosen.iter().map(|&c| c as i64 as u64).collect();
    v.extend(s.event.iter().flat_map(|c| [c.hi.to_bits(), c.lo.to_bits()]));
    v.extend([s.jacobian, s.vt, s.gdop, s.delta_d, s.delta_t].map(f64::to_bits));
    v.extend([s.n_visible as u64, s.status.code() as u64]);
    v
}

#[test]
fn selection_equals_the_exhaustive_double_double_search() {
    // oracle: select_exhaustive, which confirms every 4-tuple in double-double
    // (no screening); choice and every output must have the same bits
    use super::select::{select, select_exhaustive, Rule};
    let sats = [1, 2, 5, 8, 11, 14, 20, 23, 26];
    let (xl, tl) = (galileo(&sats), galileo_shifted(&sats, 1000.0));
    let xr: Vec<&dyn WorldLine> = xl.iter().map(|l| l as &dyn WorldLine).collect();
    let tr: Vec<&dyn WorldLine> = tl.iter().map(|l| l as &dyn WorldLine).collect();
    let mut seen = std::collections::BTreeMap::new();
    for (ev, tau, vis) in selection_inputs(&xr, 400, 31) {
        for rule in [Rule::MaxJ, Rule::MinGdop, Rule::MinDd] {
            let (a, b) = (select(&ev, &tau, &vis, &xr, &tr, rule), select_exhaustive(&ev, &tau, &vis, &xr, &tr, rule));
            assert_eq!(selection_bits(&a), selection_bits(&b), "{rule:?}: {a:?} vs {b:?}");
            *seen.entry(a.status.name()).or_insert(0) += 1;
        }
    }
    assert!(seen.get("TOO_FEW_IN_VIEW").is_some_and(|&n| n > 0), "{seen:?}");
    eprintln!("selection statuses: {seen:?}");
}

#[test]
fn selection_with_tx_lines_that_fail_equals_the_exhaustive_search() {
    // oracle: select_exhaustive (every TX event evaluated first, the failing
    // satellites dropped): max-j and min-gdop evaluate TX lazily, so the
    // chosen tuple, n_visible and every output must still have its bits when
    // some TX lines end before the users' emission times (spans to 15 h;
    // users at 5-25 h), including sets left with fewer than four
    use super::select::{select, select_exhaustive, Rule};
    let sats = [1, 2, 5, 8, 11, 14, 20, 23];
    let (xl, tl) = (galileo(&sats), galileo_shifted(&sats, 700.0));
    let end = |i: usize| if i.is_multiple_of(3) { 15.0 * 3600.0 * 299_792_458.0 } else { 1e20 };
    let sp: Vec<Spanned> = tl.iter().enumerate().map(|(i, l)| Spanned(*l, (DD::ZERO, DD::from_f64(end(i))))).collect();
    let xr: Vec<&dyn WorldLine> = xl.iter().map(|l| l as &dyn WorldLine).collect();
    let tr: Vec<&dyn WorldLine> = sp.iter().map(|l| l as &dyn WorldLine).collect();
    let (mut failed, mut too_few) = (0, 0);
    for (ev, tau, vis) in selection_inputs(&xr, 300, 47) {
        for rule in [Rule::MaxJ, Rule::MinGdop, Rule::MinDd] {
            let (a, b) = (select(&ev, &tau, &vis, &xr, &tr, rule), select_exhaustive(&ev, &tau, &vis, &xr, &tr, rule));
            assert_eq!(selection_bits(&a), selection_bits(&b), "{rule:?}: {a:?} vs {b:?}");
            let usable = (0..sats.len()).filter(|&i| vis[i] && tau[i].is_finite()).count();
            failed += (usize::from(a.n_visible) < usable) as usize;
            too_few += (a.status == Status::TooFewInView && usable >= 4) as usize;
        }
    }
    assert!(failed > 50 && too_few > 0, "failed {failed}, too few {too_few}");
}

#[test]
fn selection_of_nan_tau_and_invisible_satellites_is_a_status() {
    use super::select::{select, Rule};
    let sats = [1, 2, 5, 8, 11];
    let xl = galileo(&sats);
    let xr: Vec<&dyn WorldLine> = xl.iter().map(|l| l as &dyn WorldLine).collect();
    let mut rng = Rng(3);
    let ev = user(&mut rng, 3e7, 15.0);
    let mut tau = xt_taus(&xr, &ev);
    let all = vec![true; 5];
    let s = select(&ev, &tau, &all, &xr, &xr, Rule::MaxJ);
    assert_eq!((s.n_visible, s.status), (5, Status::Ok));
    assert!(s.delta_d <= 1e-6, "{s:?}"); // the same lines for XT and TX: metres
    tau[1] = DD::NAN;
    tau[3] = DD::NAN;
    let s = select(&ev, &tau, &all, &xr, &xr, Rule::MinGdop);
    assert_eq!((s.n_visible, s.status, s.chosen), (3, Status::TooFewInView, [-1; 4]));
    assert!(s.gdop.is_nan() && s.delta_d.is_nan() && s.jacobian.is_nan());
    let s = select(&ev, &xt_taus(&xr, &ev), &[true, false, true, true, true], &xr, &xr, Rule::MinDd);
    assert_eq!((s.n_visible, s.chosen), (4, [0, 2, 3, 4]));
    let nan_ev = [DD::NAN; 4];
    assert_eq!(select(&nan_ev, &tau, &all, &xr, &xr, Rule::MinDd).status, Status::NotFinite);
}

#[test]
fn selection_fill_is_independent_of_chunk_and_threads() {
    // oracle: the sequential selections, one by one (every output's bits)
    use super::select::{select, Rule};
    let sats = [1, 2, 5, 8, 11, 14, 20];
    let (xl, tl) = (galileo(&sats), galileo_shifted(&sats, -500.0));
    let xr: Vec<&dyn WorldLine> = xl.iter().map(|l| l as &dyn WorldLine).collect();
    let tr: Vec<&dyn WorldLine> = tl.iter().map(|l| l as &dyn WorldLine).collect();
    let inputs = selection_inputs(&xr, 200, 9);
    let one = |i: usize| {
        let (ev, tau, vis) = &inputs[i];
        select(ev, tau, vis, &xr, &tr, [Rule::MaxJ, Rule::MinGdop, Rule::MinDd][i % 3])
    };
    let base: Vec<u64> = (0..inputs.len()).flat_map(|i| selection_bits(&one(i))).collect();
    let w = base.len() / inputs.len();
    let widths = Widths { f64s: vec![w], ..Default::default() };
    for (threads, chunk) in [(1, 7), (2, 1), (4, 64), (3, 1000)] {
        let mut got = vec![0.0; base.len()];
        let cols = Cols { f64s: vec![&mut got], ..Default::default() };
        super::batch::with_threads(Some(threads), || {
            par_fill(inputs.len(), chunk, cols, &widths, one, |s, r, j| {
                r.f64s(0, j, selection_bits(s).into_iter().map(f64::from_bits))
            })
        })
        .unwrap()
        .unwrap();
        assert!(got.iter().zip(&base).all(|(a, b)| a.to_bits() == *b), "threads {threads} chunk {chunk}");
    }
}

/// n unit vectors within a cone of half-width ~`spread` around +z (kappa of
/// the rows (1, -n_A) grows as the spread falls).
fn cone_directions(rng: &mut Rng, n: usize, spread: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|_| {
            let v = [rng.uniform(-spread, spread), rng.uniform(-spread, spread), 1.0];
            let r = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            v.map(|c| c / r)
        })
        .collect()
}

/// kappa_2 of the rows (1, -n_A) from nalgebra's singular values.
fn kappa_by_svd(dirs: &[[f64; 3]]) -> f64 {
    let j = nalgebra::DMatrix::from_fn(dirs.len(), 4, |a, k| if k == 0 { 1.0 } else { -dirs[a][k - 1] });
    let sv = j.singular_values();
    sv.max() / sv.min()
}

#[test]
fn semi_normal_step_equals_faers_least_squares_solve() {
    // oracle: faer's Householder solve (Q^T r, then R) of the same J, rows
    // (1, -n_A) of random unit vectors, N = 4..12, kappa(J) up to ~1e4 (the
    // spread 0.05): the steps agree to 10 kappa^2 eps relative, kappa from
    // nalgebra's SVD (the normal equations' error; the step is a correction,
    // so this only sets the convergence rate)
    use super::least_squares::{factor, faer_step, gn_step};
    let mut rng = Rng(41);
    let mut semi = 0;
    for i in 0..3000 {
        let n = 4 + (i / 3) % 9;
        let spread = [1.0, 0.3, 0.05][i % 3];
        let dirs = cone_directions(&mut rng, n, spread);
        let r: Vec<f64> = (0..n).map(|_| rng.uniform(-1e3, 1e3)).collect();
        let Ok(f) = factor(&dirs) else { continue };
        let (a, b) = (gn_step(&f, &r, &dirs).unwrap(), faer_step(&dirs, &r));
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let kappa = kappa_by_svd(&dirs);
        assert!(err <= 10.0 * kappa * kappa * f64::EPSILON * scale, "case {i}: kappa {kappa:e} {a:?} vs {b:?}");
        semi += f.semi_normal() as usize;
    }
    assert!(semi > 1000, "the semi-normal path ran {semi} times");
}

#[test]
fn semi_normal_factorisations_have_kappa_below_1e6_by_the_singular_values() {
    // oracle: kappa_2(J) = s_max / s_min from nalgebra's SVD of the same J:
    // `factor` takes the normal equations only when kappa <= 1e6 (its bound
    // is an upper bound), takes them for well-conditioned J, and leaves the
    // rest to the column-pivoted QR, which refuses rank < 4 (kappa > 1e12)
    use super::least_squares::factor;
    let mut rng = Rng(7);
    let (mut normal, mut qr, mut deficient) = (0, 0, 0);
    for i in 0..4000 {
        let n = 4 + (i / 9) % 9;
        // directions within a cone of half-width `spread` around +z: kappa grows as spread falls
        let spread = 10f64.powi(-((i % 9) as i32));
        let dirs = cone_directions(&mut rng, n, spread);
        let kappa = kappa_by_svd(&dirs);
        match factor(&dirs) {
            Ok(f) if f.semi_normal() => {
                assert!(kappa <= 1e6, "case {i}: normal equations at kappa {kappa:e}");
                normal += 1;
            }
            Ok(_) => {
                assert!(kappa > 1e2, "case {i}: a well-conditioned J (kappa {kappa:e}) left to the QR");
                qr += 1;
            }
            Err(_) => {
                assert!(kappa > 1e10, "case {i}: refused at kappa {kappa:e}");
                deficient += 1;
            }
        }
    }
    assert!(normal > 500 && qr > 500 && deficient > 100, "{normal} normal, {qr} QR, {deficient} refused");
}
