//! Best 4-tuple selection: of the N satellites a user may use (those in
//! view with a usable proper time), the 4-tuple that a rule prefers, and
//! that tuple's U-error.
//!
//! Rules (scores, lower is better; ties go to the lexicographically smallest
//! index tuple, so the choice is the one an exhaustive double-double search
//! over all C(V, 4) tuples makes):
//! - `MaxJ`: score -|J|, J at the true event on the XT lines exactly as
//!   `jacobian::geometry` computes it (the bits of `emission_geometry`);
//! - `MinGdop`: GDOP by `dop::dop` from the XT lines' emission events (the
//!   bits of `emission_dop`); RankDeficient tuples are not eligible;
//! - `MinDd`: Delta_d = |x' - x| (its float64 hi part, as `u_errors`
//!   reports it) of TX on the TX lines from the tuple's tau, root nearest
//!   the true event (the bits of `u_error`); tuples without a chosen root
//!   are not eligible.
//!
//! Method: SCREEN every tuple in float64, giving an interval [lo, hi] that
//! holds the double-double score whenever that score exists (hi = +inf when
//! the screen cannot promise that it exists, lo = NaN when the screen is sure
//! it does not), then CONFIRM in double-double, in rounds: round r confirms
//! the tuples with lo in (T_{r-1}, T_r], T_0 = min hi; it stops when the best
//! confirmed score s satisfies s <= T_r (every unconfirmed tuple then has a
//! score >= lo > T_r >= s, so it can neither beat nor tie s), else
//! T_{r+1} = s (or +inf when nothing confirmed yet). Every tuple is
//! confirmed at most once, so the work is bounded by C(V, 4) of each.
//! For `MaxJ` round 1 runs alone first, without screening every tuple
//! (`max_j_first_round`: triples whose bound on |J| cannot reach T_0 are
//! skipped whole); when it settles the choice that is the answer, else all
//! rounds run as above.
//!
//! Screening margins (float64 unit roundoff eps = 1.1e-16):
//! - J: screen J = D / prod f_A with D = (n_2 - n_1) . ((n_3 - n_1) x (n_4 -
//!   n_1)) = det rows (1, n_A) and f_A = u_A^0 + n_A . u_A per satellite.
//!   `geometry` forms the rows (1, n_A) / f_A from the same float64
//!   differences (its scale -l^0 / eta(l, u) equals 1 / f_A to a few eps:
//!   l^0 = r_A on the light cone, both rounded) and takes det4. Both are
//!   float64 determinants of rows of norm <= sqrt(2) / f_A ~ 1.41, so by
//!   Hadamard |det| <= 4.0001 and each differs from the exact determinant of
//!   its rows by <= ~50 eps * 4 ~ 2e-14 absolute; row differences of a few
//!   eps move it by <= 4 * 4 eps * 4 ~ 3e-14. Margin: 1e-12 absolute plus
//!   1e-9 relative (the relative part covers the prod f_A scale), ~30x.
//! - GDOP: screen ||G^-1||_F (= sqrt trace (G^T G)^-1 for square G) from the
//!   adjugate of the 4x4 G with rows (-e_A, 1), the e_A being the very
//!   float64 unit vectors `dop` uses; its relative error is ~ kappa(G) eps.
//!   `dop` forms G^T G and inverts it by Cholesky: relative error
//!   <~ 10 kappa(G)^2 eps, and kappa(G) <= ||G||_F ||G^-1||_F = sqrt(8) GDOP,
//!   so <~ 1e-14 GDOP^2. Margin: relative 1e-9 + 1e-12 GDOP^2 (~100x);
//!   screen GDOP above 1e6 (`dop`'s trace Q > 1e12 cut) gets hi = +inf.
//! - Delta_d: a float64 copy of the TX formula in coordinates relative to the
//!   true event (emission events minus x in double-double, then rounded:
//!   inputs exact to eps |p|, |p| <~ 6e7 m). Its root error is estimated as
//!   eps * (P (1 + 1/|D|) + |chi| (b^2 + |a c|) / (|a| sqrt(Delta))) * 1e3
//!   (P = max |p_A|; 1/|D| the linear system's conditioning, the second term
//!   the square root's near a double root), plus 1e-9 Delta_d and 1e-6 m.
//!   Root admissibility and the nearest-root choice are decided only when
//!   clear by more than that error; otherwise both roots stay possible
//!   (interval over both, hi = +inf when no root is surely admissible). A
//!   clearly negative discriminant (beyond 1e-9 (b^2 + |a c|)) or two
//!   clearly inadmissible roots make the tuple ineligible without a
//!   confirmation. This is the "rigorous-ish" margin: not a proof, checked
//!   against the exhaustive search in the tests.

use super::batch::{delta, fix_on, Lines};
use super::dop::dop;
use super::jacobian::geometry;
use super::shapiro::ShapiroLight;
use super::status::Status;
use super::tx::RootRule;
use crate::dd::DD;
use crate::spacetime::{is_finite, sub, Vec4};
use crate::worldline::check_span;

/// Most usable satellites in view per user: C(64, 4) = 635376 tuples.
pub const MAX_VISIBLE: usize = 64;

/// The selection rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    MaxJ,
    MinGdop,
    MinDd,
}

impl Rule {
    /// Valid names, in the order of `Rule::parse`.
    pub const NAMES: [&'static str; 3] = ["max-j", "min-gdop", "min-dd"];

    pub fn parse(name: &str) -> Option<Rule> {
        match name {
            "max-j" => Some(Rule::MaxJ),
            "min-gdop" => Some(Rule::MinGdop),
            "min-dd" => Some(Rule::MinDd),
            _ => None,
        }
    }
}

/// One user's selection and the chosen tuple's U-error.
#[derive(Clone, Copy, Debug)]
pub struct Selection {
    /// Indices into the N satellites, ascending; -1 when none was chosen.
    pub chosen: [i32; 4],
    /// Usable satellites in view.
    pub n_visible: u8,
    /// TX's chosen event (NaN when none).
    pub event: Vec4,
    /// J and V_T at the true event on the XT lines (`geometry`).
    pub jacobian: f64,
    pub vt: f64,
    /// GDOP (`dop`) at the true event on the XT lines; NaN if rank deficient.
    pub gdop: f64,
    /// |x' - x| and t' - t, metres (hi parts, as `u_error` reports them).
    pub delta_d: f64,
    pub delta_t: f64,
    /// The U-error status of the chosen tuple (TX's), or why none was chosen.
    pub status: Status,
}

impl Selection {
    fn none(status: Status, n_visible: usize) -> Selection {
        let nan = f64::NAN;
        Selection {
            chosen: [-1; 4],
            n_visible: n_visible.min(255) as u8,
            event: [DD::NAN; 4],
            jacobian: nan,
            vt: nan,
            gdop: nan,
            delta_d: nan,
            delta_t: nan,
            status,
        }
    }
}

/// A usable satellite: its index, emission events and float64 screen data.
struct Sat {
    index: usize,
    tau: DD,
    xt: (Vec4, Vec4),
    /// The TX emission event (None: not evaluated yet, see `TxPoints`).
    tx: Option<Vec4>,
    /// Unit line of sight toward the XT emission point (as `dop` forms it).
    e: [f64; 3],
    /// 1 / (u^0 + e . u).
    inv_f: f64,
    /// TX emission event minus the true event, float64 (with `tx` only).
    p: [f64; 4],
}

/// When the TX emission events are evaluated: for every usable satellite
/// (`Eager`: MinDd screens with them), or only for the chosen tuple
/// (`Lazy`: MaxJ and MinGdop score the XT events alone). A lazy choice
/// whose TX evaluation fails is redone eagerly, so the two give the same
/// selection (eager drops the satellites whose TX line fails to evaluate).
#[derive(Clone, Copy, PartialEq, Eq)]
enum TxPoints {
    Eager,
    Lazy,
}

/// The TX emission event of satellite `index` at `tau` (None: evaluation failed or not finite).
fn tx_point(index: usize, tau: DD, tx: &Lines) -> Option<Vec4> {
    tx[index].position(tau).ok().filter(is_finite)
}

fn sat(index: usize, event: &Vec4, tau: DD, xt: &Lines, tx: &Lines, when: TxPoints) -> Option<Sat> {
    if !tau.is_finite() {
        return None;
    }
    let (x, u) = xt[index].event(tau).ok()?;
    if !is_finite(&x) || !is_finite(&u) {
        return None;
    }
    let g = match when {
        TxPoints::Eager => Some(tx_point(index, tau, tx)?),
        TxPoints::Lazy => None,
    };
    let d = sub(&x, event).map(|c| c.hi);
    let r = (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
    let e = [d[1] / r, d[2] / r, d[3] / r];
    let uh = u.map(|c| c.hi);
    let inv_f = 1.0 / (uh[0] + e[0] * uh[1] + e[1] * uh[2] + e[2] * uh[3]);
    let p = g.map_or([f64::NAN; 4], |g| sub(&g, event).map(|c| c.hi));
    if !(e.iter().all(|c| c.is_finite()) && inv_f.is_finite()) {
        return None;
    }
    Some(Sat { index, tau, xt: (x, u), tx: g, e, inv_f, p })
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn diff(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// D = det rows (1, e_A): the triple product of differences.
fn d_det(s: [&Sat; 4]) -> f64 {
    dot(diff(s[1].e, s[0].e), cross(diff(s[2].e, s[0].e), diff(s[3].e, s[0].e)))
}

/// ||G^-1||_F for G with rows (-e_A, 1), by the adjugate (signs of the
/// cofactors do not matter for the squares); NaN when det G = 0.
fn gdop_screen(s: [&Sat; 4]) -> f64 {
    let m: [[f64; 4]; 4] = std::array::from_fn(|a| [-s[a].e[0], -s[a].e[1], -s[a].e[2], 1.0]);
    let s0 = m[0][0] * m[1][1] - m[1][0] * m[0][1];
    let s1 = m[0][0] * m[1][2] - m[1][0] * m[0][2];
    let s2 = m[0][0] * m[1][3] - m[1][0] * m[0][3];
    let s3 = m[0][1] * m[1][2] - m[1][1] * m[0][2];
    let s4 = m[0][1] * m[1][3] - m[1][1] * m[0][3];
    let s5 = m[0][2] * m[1][3] - m[1][2] * m[0][3];
    let c5 = m[2][2] * m[3][3] - m[3][2] * m[2][3];
    let c4 = m[2][1] * m[3][3] - m[3][1] * m[2][3];
    let c3 = m[2][1] * m[3][2] - m[3][1] * m[2][2];
    let c2 = m[2][0] * m[3][3] - m[3][0] * m[2][3];
    let c1 = m[2][0] * m[3][2] - m[3][0] * m[2][2];
    let c0 = m[2][0] * m[3][1] - m[3][0] * m[2][1];
    let det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0;
    let b = [
        m[1][1] * c5 - m[1][2] * c4 + m[1][3] * c3,
        -m[0][1] * c5 + m[0][2] * c4 - m[0][3] * c3,
        m[3][1] * s5 - m[3][2] * s4 + m[3][3] * s3,
        -m[2][1] * s5 + m[2][2] * s4 - m[2][3] * s3,
        -m[1][0] * c5 + m[1][2] * c2 - m[1][3] * c1,
        m[0][0] * c5 - m[0][2] * c2 + m[0][3] * c1,
        -m[3][0] * s5 + m[3][2] * s2 - m[3][3] * s1,
        m[2][0] * s5 - m[2][2] * s2 + m[2][3] * s1,
        m[1][0] * c4 - m[1][1] * c2 + m[1][3] * c0,
        -m[0][0] * c4 + m[0][1] * c2 - m[0][3] * c0,
        m[3][0] * s4 - m[3][1] * s2 + m[3][3] * s0,
        -m[2][0] * s4 + m[2][1] * s2 - m[2][3] * s0,
        -m[1][0] * c3 + m[1][1] * c1 - m[1][2] * c0,
        m[0][0] * c3 - m[0][1] * c1 + m[0][2] * c0,
        -m[3][0] * s3 + m[3][1] * s1 - m[3][2] * s0,
        m[2][0] * s3 - m[2][1] * s1 + m[2][2] * s0,
    ];
    if det == 0.0 {
        return f64::NAN;
    }
    b.iter().map(|x| x * x).sum::<f64>().sqrt() / det.abs()
}

fn eta4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    -a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

const EPS: f64 = f64::EPSILON / 2.0;
/// Screen interval that admits anything (the score may exist and be any value).
const ANY: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);
/// Screen verdict: the score surely does not exist.
const NEVER: (f64, f64) = (f64::NAN, f64::INFINITY);

/// Float64 TX relative to the true event, nearest root: the interval of
/// Delta_d (see the module notes).
fn dd_screen(s: [&Sat; 4], dn: f64) -> (f64, f64) {
    let p4 = s[3].p;
    let e: [[f64; 4]; 3] = std::array::from_fn(|a| std::array::from_fn(|k| s[a].p[k] - p4[k]));
    // rows of eta(y, e_a) = Omega_a in y: (-e^0, e^1, e^2, e^3)
    let m: [[f64; 4]; 3] = e.map(|v| [-v[0], v[1], v[2], v[3]]);
    let omega: [f64; 3] = std::array::from_fn(|a| 0.5 * eta4(&e[a], &e[a]));
    let det3 = |c: [usize; 3], rhs: Option<usize>| -> f64 {
        // 3x3 determinant of columns c of m (column rhs replaced by omega)
        let col = |a: usize, j: usize| if Some(j) == rhs { omega[a] } else { m[a][c[j]] };
        col(0, 0) * (col(1, 1) * col(2, 2) - col(1, 2) * col(2, 1))
            - col(0, 1) * (col(1, 0) * col(2, 2) - col(1, 2) * col(2, 0))
            + col(0, 2) * (col(1, 0) * col(2, 1) - col(1, 1) * col(2, 0))
    };
    let others = |k: usize| -> [usize; 3] {
        let mut o = [0; 3];
        let mut i = 0;
        for j in 0..4 {
            if j != k {
                o[i] = j;
                i += 1;
            }
        }
        o
    };
    // null vector of m: chi_k = (-1)^k det(m without column k)
    let chi: [f64; 4] = std::array::from_fn(|k| if k % 2 == 0 { 1.0 } else { -1.0 } * det3(others(k), None));
    let k = (0..4).fold(0, |b, i| if chi[i].abs() > chi[b].abs() { i } else { b });
    if chi[k] == 0.0 || !chi[k].is_finite() {
        return ANY;
    }
    // particular solution with y_k = 0, by Cramer on the other columns
    let cols = others(k);
    let dk = det3(cols, None);
    let mut y = [0.0; 4];
    for (j, &cj) in cols.iter().enumerate() {
        y[cj] = det3(cols, Some(j)) / dk;
    }
    let (a, b, c) = (eta4(&chi, &chi), eta4(&y, &chi), eta4(&y, &y));
    let size = b * b + (a * c).abs();
    let mut delta = b * b - a * c;
    if delta < 0.0 {
        if -delta > 1e-9 * size {
            return NEVER;
        }
        delta = 0.0;
    }
    let sq = delta.sqrt();
    let q = -(b + if b >= 0.0 { sq } else { -sq });
    let lams = [if q != 0.0 { c / q } else { f64::NAN }, if a != 0.0 { q / a } else { f64::NAN }];
    let pmax = s.iter().map(|t| t.p.iter().fold(0.0f64, |m, v| m.max(v.abs()))).fold(0.0, f64::max);
    let chin = (chi.iter().map(|v| v * v).sum::<f64>()).sqrt();
    let cond_root = if sq > 0.0 && a != 0.0 { chin * size / (a.abs() * sq) } else { f64::INFINITY };
    let err0 = 1e3 * EPS * (pmax * (1.0 + 1.0 / dn.abs()) + cond_root);
    if !err0.is_finite() {
        return ANY;
    }
    // (distance, admissibility margin) of each finite root, relative to x
    let mut roots: Vec<(f64, f64)> = Vec::with_capacity(2);
    for lam in lams {
        if !lam.is_finite() {
            continue;
        }
        let x: [f64; 4] = std::array::from_fn(|i| p4[i] + y[i] + lam * chi[i]);
        let dist = (x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
        let margin = s.iter().map(|t| x[0] - t.p[0]).fold(f64::INFINITY, f64::min);
        roots.push((dist, margin));
    }
    let err = |d: f64| err0 + 1e-9 * d + 1e-6;
    let sure: Vec<(f64, f64)> = roots.iter().copied().filter(|r| r.1 > err(r.0)).collect();
    let maybe: Vec<(f64, f64)> = roots.iter().copied().filter(|r| r.1 >= -err(r.0)).collect();
    if maybe.is_empty() {
        return if roots.is_empty() { ANY } else { NEVER };
    }
    // a surely admissible root beats any root clearly farther
    let best_sure = sure.iter().map(|r| r.0 + err(r.0)).fold(f64::INFINITY, f64::min);
    let possible = maybe.iter().filter(|r| r.0 - err(r.0) <= best_sure);
    let lo = possible.clone().map(|r| r.0 - err(r.0)).fold(f64::INFINITY, f64::min).max(0.0);
    let hi = if sure.is_empty() { f64::INFINITY } else { possible.map(|r| r.0 + err(r.0)).fold(0.0, f64::max) };
    (lo, hi)
}

/// The interval of -|J| around a screen value j of J (module notes).
fn max_j_interval(j: f64) -> (f64, f64) {
    if !j.is_finite() {
        return ANY;
    }
    let m = 1e-9 * j.abs() + 1e-12;
    (-j.abs() - m, -j.abs() + m)
}

/// The screen interval of one tuple's score.
fn screen(rule: Rule, s: [&Sat; 4]) -> (f64, f64) {
    let dn = d_det(s);
    match rule {
        Rule::MaxJ => max_j_interval(dn * s[0].inv_f * s[1].inv_f * s[2].inv_f * s[3].inv_f),
        Rule::MinGdop => {
            let g = gdop_screen(s);
            if !g.is_finite() {
                return (0.0, f64::INFINITY);
            }
            let m = 1e-9 + 1e-12 * g * g;
            let lo = (g * (1.0 - m)).max(0.0);
            (lo, if g <= 1e6 { g * (1.0 + m) } else { f64::INFINITY })
        }
        Rule::MinDd => dd_screen(s, dn),
    }
}

/// The double-double score of one tuple (None: not eligible).
fn confirm(rule: Rule, event: &Vec4, s: [&Sat; 4], light: Option<&ShapiroLight>) -> Option<f64> {
    let v = match rule {
        Rule::MaxJ => -geometry(event, &s.map(|t| t.xt)).jacobian.abs(),
        Rule::MinGdop => dop(event, &s.map(|t| t.xt.0)).ok()?.gdop,
        Rule::MinDd => {
            let g = s.map(|t| t.tx.expect("MinDd evaluates the TX events eagerly"));
            let fix = fix_on(Ok(g), &RootRule::Nearest(*event), light);
            delta(&fix.event, event).0.hi
        }
    };
    v.is_finite().then_some(v)
}

/// Calls `f(k, [a, b, c, d])` for every 4-subset of 0..v in lexicographic order.
fn for_tuples(v: usize, mut f: impl FnMut(usize, [usize; 4])) {
    let mut k = 0;
    for a in 0..v {
        for b in a + 1..v {
            for c in b + 1..v {
                for d in c + 1..v {
                    f(k, [a, b, c, d]);
                    k += 1;
                }
            }
        }
    }
}

fn n_tuples(v: usize) -> usize {
    if v < 4 {
        0
    } else {
        v * (v - 1) * (v - 2) * (v - 3) / 24
    }
}

/// The screen intervals of every tuple, in `for_tuples` order.
fn screen_all(rule: Rule, sats: &[Sat]) -> Vec<(f64, f64)> {
    let mut bounds: Vec<(f64, f64)> = Vec::with_capacity(n_tuples(sats.len()));
    for_tuples(sats.len(), |_, t| bounds.push(screen(rule, t.map(|i| &sats[i]))));
    bounds
}

/// The best tuple (positions into `sats`) by screening and confirmation.
fn best_tuple(rule: Rule, event: &Vec4, sats: &[Sat], light: Option<&ShapiroLight>) -> Option<[usize; 4]> {
    // max-j's score is the geometry of the XT emission events alone (the light entered there)
    if rule == Rule::MaxJ {
        if let Some(t) = max_j_first_round(event, sats) {
            return Some(t);
        }
    }
    let v = sats.len();
    let bounds = screen_all(rule, sats);
    let mut thr = bounds.iter().map(|b| b.1).fold(f64::INFINITY, f64::min);
    let mut done = f64::NEG_INFINITY;
    let mut first = true;
    let mut best: Option<(f64, [usize; 4])> = None;
    loop {
        for_tuples(v, |k, t| {
            let lo = bounds[k].0;
            // NaN lo: surely not eligible; never confirmed
            let fresh = if first { lo <= thr } else { lo > done && lo <= thr };
            if fresh {
                consider(rule, event, sats, t, light, &mut best);
            }
        });
        match best {
            Some((s, _)) if s <= thr => break,
            _ if thr == f64::INFINITY => break,
            _ => {}
        }
        first = false;
        done = thr;
        thr = best.map_or(f64::INFINITY, |b| b.0);
    }
    best.map(|b| b.1)
}

/// Confirms tuple t and keeps the better of it and `best` (ties: the
/// lexicographically smaller tuple).
fn consider(
    rule: Rule,
    event: &Vec4,
    sats: &[Sat],
    t: [usize; 4],
    light: Option<&ShapiroLight>,
    best: &mut Option<(f64, [usize; 4])>,
) {
    if let Some(sc) = confirm(rule, event, t.map(|i| &sats[i]), light) {
        if best.is_none_or(|(bs, bt)| sc < bs || (sc == bs && t < bt)) {
            *best = Some((sc, t));
        }
    }
}

/// Per (a, b, c) of the `MaxJ` screen: N = (e_b - e_a) x (e_c - e_a),
/// N . e_a and f = inv_f_a inv_f_b inv_f_c, from e_a, e_c, the difference
/// e_b - e_a and inv_f_a inv_f_b (the one formula of the seed and of `scan`).
#[inline(always)]
fn triple(ea: [f64; 3], ba: [f64; 3], fab: f64, ec: [f64; 3], fc: f64) -> ([f64; 3], f64, f64) {
    let n = cross(ba, diff(ec, ea));
    (n, dot(n, ea), fab * fc)
}

/// The screen value j of (a, b, c, d) from `triple`'s (N, N . e_a, f) and e_d, inv_f_d.
#[inline(always)]
fn screen_value(n: [f64; 3], n_a: f64, f: f64, ed: [f64; 3], fd: f64) -> f64 {
    (dot(n, ed) - n_a) * (f * fd)
}

/// The screen value j of the ascending tuple t, as `scan` forms it.
fn screen_j(sats: &[Sat], t: [usize; 4]) -> f64 {
    let [a, b, c, d] = t.map(|i| &sats[i]);
    let (n, n_a, f) = triple(a.e, diff(b.e, a.e), a.inv_f * b.inv_f, c.e, c.inv_f);
    screen_value(n, n_a, f, d.e, d.inv_f)
}

/// A tuple with a large |J|, found greedily in O(V): the satellite nearest
/// the user's zenith (its geocentric direction), the one farthest from it,
/// the one that makes the largest triangle with both, the one that makes
/// the largest screen |j| with the three. Ascending.
fn seed_tuple(event: &Vec4, sats: &[Sat]) -> [usize; 4] {
    let up = [event[1].hi, event[2].hi, event[3].hi];
    let argmax = |score: &dyn Fn(&Sat) -> f64, taken: &[usize]| -> usize {
        let mut best: Option<(f64, usize)> = None;
        for (i, s) in sats.iter().enumerate() {
            let v = score(s);
            if !taken.contains(&i) && best.is_none_or(|(bv, _)| v > bv) {
                best = Some((v, i));
            }
        }
        best.map_or_else(|| (0..sats.len()).find(|i| !taken.contains(i)).unwrap_or(0), |b| b.1)
    };
    let a = argmax(&|s| dot(s.e, up), &[]);
    let ea = sats[a].e;
    let b = argmax(&|s| dot(diff(s.e, ea), diff(s.e, ea)), &[a]);
    let ba = diff(sats[b].e, ea);
    let c = argmax(&|s| dot(cross(ba, diff(s.e, ea)), cross(ba, diff(s.e, ea))), &[a, b]);
    let n = cross(ba, diff(sats[c].e, ea));
    let d = argmax(&|s| (dot(n, diff(s.e, ea)) * s.inv_f).abs(), &[a, b, c]);
    let mut t = [a, b, c, d];
    t.sort_unstable();
    t
}

/// Round 1 of `best_tuple` for `MaxJ`, without the other rounds' bounds:
/// the tuples with lo <= T_0 = min hi, confirmed; their best when it is at
/// most T_0 (then `best_tuple`'s rounds stop after round 1 with it), else
/// None (`best_tuple` then runs every round).
///
/// Screen value: j = (N . e_d - N . e_a) (inv_f_a inv_f_b inv_f_c inv_f_d),
/// D = N . (e_d - e_a) being `d_det`'s triple product in cyclic order (its
/// float64 error is of the same few eps |N| ~ 1e-15 as `d_det`'s, inside
/// the margin of the module notes). The set lo <= T_0 does not depend on
/// the order in which tuples are screened (nor do the confirmations, ties
/// going to the smaller tuple). The running min T of hi starts at the hi
/// of a greedy `seed_tuple` (a tuple's hi, computed as in the loop), and
/// whatever cannot reach T is skipped whole, its tuples having lo at least
/// lo(B) > T >= T_0 (lo decreases with |j|). The final T is T_0, or an ulp above
/// it where |j| < ~1e-12 (there hi(|j|) = -|j| + 1e-9 |j| + 1e-12 is not
/// monotone in float64): every tuple with lo <= T is confirmed and the
/// answer must score <= T, so the choice is the same. Skipped whole:
/// - a pair (a, b) whose bound B_ab on every triple's bound gives
///   lo(B_ab) > T: |N| <= |e_b - e_a| |e_c - e_a| <= 2 |e_b - e_a| and
///   |N . e_a| = |det(e_a, e_b, e_c)| <= |e_a x e_b|, so B_ab = (2 |e_b -
///   e_a| + |e_a x e_b|) |inv_f_a inv_f_b| F^2 (1 + 1e-10), F the largest
///   |inv_f| after b (the 1e-10 covers the float64 rounding of both);
/// - a triple whose bound B on the screen |j| of every (a, b, c, d), d > c,
///   gives lo(B) > T: |N . e_d - N . e_a| <= |N| + |N . e_a| for unit e_d,
///   so B = (|N| + |N . e_a|) |f| F_c (1 + 1e-12 for rounding), F_c the
///   largest |inv_f| after c.
fn max_j_first_round(event: &Vec4, sats: &[Sat]) -> Option<[usize; 4]> {
    if sats.len() > MAX_VISIBLE {
        // beyond the arrays of `Soa`: the full rounds decide
        return None;
    }
    let soa = Soa::of(sats);
    let thr = max_j_interval(screen_j(sats, seed_tuple(event, sats))).1;
    let mut cands: Vec<(f64, [usize; 4])> = Vec::new();
    #[cfg(target_arch = "x86_64")]
    let thr = if crate::dd::cpu::avx2_lanes() {
        // SAFETY: the CPU has AVX2 (`avx2_lanes` checked it just above).
        unsafe { scan_avx2(&soa, thr, &mut cands) }
    } else {
        scan(&soa, thr, &mut cands)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let thr = scan(&soa, thr, &mut cands);
    let mut best = None;
    for &(lo, t) in &cands {
        if lo <= thr {
            consider(Rule::MaxJ, event, sats, t, None, &mut best);
        }
    }
    match best {
        Some((s, t)) if s <= thr => Some(t),
        _ => None,
    }
}

/// The screen data of the usable satellites as arrays (unit vectors e,
/// inv_f and the largest |inv_f| after each), for loops the compiler
/// vectorises.
struct Soa {
    v: usize,
    e: [[f64; MAX_VISIBLE]; 3],
    f: [f64; MAX_VISIBLE],
    f_after: [f64; MAX_VISIBLE + 1],
}

impl Soa {
    fn of(sats: &[Sat]) -> Soa {
        let v = sats.len();
        let mut soa = Soa { v, e: [[0.0; MAX_VISIBLE]; 3], f: [0.0; MAX_VISIBLE], f_after: [0.0; MAX_VISIBLE + 1] };
        for (i, s) in sats.iter().enumerate() {
            for k in 0..3 {
                soa.e[k][i] = s.e[k];
            }
            soa.f[i] = s.inv_f;
        }
        for i in (0..v).rev() {
            soa.f_after[i] = soa.f_after[i + 1].max(sats[i].inv_f.abs());
        }
        soa
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scan_avx2(soa: &Soa, thr: f64, cands: &mut Vec<(f64, [usize; 4])>) -> f64 {
    scan(soa, thr, cands)
}

/// The loops of `max_j_first_round` from the running min `thr`: pairs and
/// triples that cannot reach it skipped, the tuples with lo <= the running
/// min pushed to `cands`; returns the final min (T_0). Per pair (a, b) the
/// triples (N, N . e_a, f, bound) of every c, then per triple kept the
/// screen values j of every d, each a branch-free loop over arrays.
#[inline(always)]
fn scan(soa: &Soa, mut thr: f64, cands: &mut Vec<(f64, [usize; 4])>) -> f64 {
    let (v, [ex, ey, ez], fi) = (soa.v, &soa.e, &soa.f);
    let (mut n, mut na, mut ff, mut bd) =
        ([[0.0; MAX_VISIBLE]; 3], [0.0; MAX_VISIBLE], [0.0; MAX_VISIBLE], [0.0; MAX_VISIBLE]);
    let mut js = [0.0; MAX_VISIBLE];
    for a in 0..v {
        let ea = [ex[a], ey[a], ez[a]];
        for b in a + 1..v.saturating_sub(2) {
            let ba = diff([ex[b], ey[b], ez[b]], ea);
            let fab = fi[a] * fi[b];
            let f_max = soa.f_after[b + 1];
            let ab = cross(ea, [ex[b], ey[b], ez[b]]);
            let pair = (2.0 * dot(ba, ba).sqrt() + dot(ab, ab).sqrt()) * (fab.abs() * f_max * f_max) * (1.0 + 1e-10);
            // a non-finite bound has lo = -inf: screened
            if max_j_interval(pair).0 > thr {
                continue;
            }
            for c in b + 1..v - 1 {
                let (t, n_a, f) = triple(ea, ba, fab, [ex[c], ey[c], ez[c]], fi[c]);
                (n[0][c], n[1][c], n[2][c], na[c], ff[c]) = (t[0], t[1], t[2], n_a, f);
                // the triple's bound
                bd[c] = (dot(t, t).sqrt() + n_a.abs()) * (f.abs() * soa.f_after[c + 1]) * (1.0 + 1e-12);
            }
            for c in b + 1..v - 1 {
                if max_j_interval(bd[c]).0 > thr {
                    continue;
                }
                let (t, nac, fc) = ([n[0][c], n[1][c], n[2][c]], na[c], ff[c]);
                let js = &mut js[c + 1..v];
                let (xs, ys, zs, fs) = (&ex[c + 1..v], &ey[c + 1..v], &ez[c + 1..v], &fi[c + 1..v]);
                // the largest finite |j| (its hi is the least: hi decreases with |j|)
                // (-1: none finite; a non-finite j has hi = +inf)
                let mut top = -1.0f64;
                for ((((j, &x), &y), &z), &f) in js.iter_mut().zip(xs).zip(ys).zip(zs).zip(fs) {
                    *j = screen_value(t, nac, fc, [x, y, z], f);
                    top = top.max(if j.is_finite() { j.abs() } else { -1.0 });
                }
                if top >= 0.0 {
                    thr = thr.min(max_j_interval(top).1);
                }
                for (k, &j) in js.iter().enumerate() {
                    let lo = max_j_interval(j).0;
                    if lo <= thr {
                        cands.push((lo, [a, b, c, c + 1 + k]));
                    }
                }
            }
        }
    }
    thr
}

/// The chosen tuple's U-error (as `u_error`, from the given tau), its TX
/// emission events `g`.
fn finish(
    event: &Vec4,
    sats: &[Sat],
    t: [usize; 4],
    g: [Vec4; 4],
    n_visible: usize,
    light: Option<&ShapiroLight>,
) -> Selection {
    let s = t.map(|i| &sats[i]);
    let geo = geometry(event, &s.map(|x| x.xt));
    let gdop = dop(event, &s.map(|x| x.xt.0)).map_or(f64::NAN, |d| d.gdop);
    let fix = fix_on(Ok(g), &RootRule::Nearest(*event), light);
    let (dd, dt) = delta(&fix.event, event);
    Selection {
        chosen: s.map(|x| x.index as i32),
        n_visible: n_visible.min(255) as u8,
        event: fix.event,
        jacobian: geo.jacobian,
        vt: geo.vt,
        gdop,
        delta_d: dd.hi,
        delta_t: dt.hi,
        status: fix.status,
    }
}

/// Usable satellites in view: visible, finite tau, the XT line evaluates
/// (and, `Eager`, the TX line too).
fn usable(event: &Vec4, tau: &[DD], visible: &[bool], xt: &Lines, tx: &Lines, when: TxPoints) -> Vec<Sat> {
    (0..tau.len().min(visible.len()).min(xt.len()).min(tx.len()))
        .filter(|&i| visible[i])
        .filter_map(|i| sat(i, event, tau[i], xt, tx, when))
        .collect()
}

/// The TX emission events of tuple t: those evaluated already, the others
/// now (None when one fails).
fn tx_points(sats: &[Sat], t: [usize; 4], tx: &Lines) -> Option<[Vec4; 4]> {
    let mut g = [[DD::NAN; 4]; 4];
    for (k, &i) in t.iter().enumerate() {
        g[k] = match sats[i].tx {
            Some(x) => x,
            None => tx_point(sats[i].index, sats[i].tau, tx)?,
        };
    }
    Some(g)
}

/// One user: the best visible 4-tuple under `rule` and its U-error.
/// `tau[i]` is satellite i's XT proper time on `xt[i]` (NaN: unusable),
/// `visible[i]` its visibility; the four lines sets are in the same order.
pub fn select(event: &Vec4, tau: &[DD], visible: &[bool], xt: &Lines, tx: &Lines, rule: Rule) -> Selection {
    select_on(event, tau, visible, xt, tx, rule, None)
}

/// `select` with TX (the chosen tuple's U-error, and the MinDd scores) on
/// Minkowski (None) or Shapiro light. The MinDd screen stays the Minkowski
/// linearisation: its bounds hold for Minkowski TX only.
pub fn select_on(
    event: &Vec4,
    tau: &[DD],
    visible: &[bool],
    xt: &Lines,
    tx: &Lines,
    rule: Rule,
    light: Option<&ShapiroLight>,
) -> Selection {
    if !is_finite(event) {
        return Selection::none(Status::NotFinite, 0);
    }
    if rule != Rule::MinDd {
        let sats = usable(event, tau, visible, xt, tx, TxPoints::Lazy);
        let v = sats.len();
        if v < 4 {
            // too few as well in the eager set (a subset), whose size n_visible reports
            return chosen_eagerly(event, tau, visible, (xt, tx), rule, light);
        }
        let chosen = best_tuple(rule, event, &sats, light);
        if let Some((t, g)) = chosen.and_then(|t| Some((t, tx_points(&sats, t, tx)?))) {
            // the eager set is this set less the satellites whose TX line
            // fails; it holds the chosen four, so its best tuple is the same
            // (ties go to the same smallest tuple). It is this whole set, and
            // n_visible the same, when every tau lies in its TX line's span:
            // the lines of this crate evaluate to a finite event everywhere
            // inside their span (`WorldLine::position`)
            if sats.iter().all(|s| s.tx.is_some() || check_span(s.tau, tx[s.index].span()).is_ok()) {
                return finish(event, &sats, t, g, v, light);
            }
        }
    }
    chosen_eagerly(event, tau, visible, (xt, tx), rule, light)
}

/// `select_on` with every usable satellite's TX event evaluated first.
fn chosen_eagerly(
    event: &Vec4,
    tau: &[DD],
    visible: &[bool],
    (xt, tx): (&Lines, &Lines),
    rule: Rule,
    light: Option<&ShapiroLight>,
) -> Selection {
    let sats = usable(event, tau, visible, xt, tx, TxPoints::Eager);
    let v = sats.len();
    if v < 4 {
        return Selection::none(Status::TooFewInView, v);
    }
    match best_tuple(rule, event, &sats, light) {
        Some(t) => finish(event, &sats, t, eager_points(&sats, t), v, light),
        None => Selection::none(no_tuple_status(rule, event, &sats, light), v),
    }
}

/// The TX emission events of tuple t of an eager set.
fn eager_points(sats: &[Sat], t: [usize; 4]) -> [Vec4; 4] {
    t.map(|i| sats[i].tx.expect("eager sets evaluate every TX event"))
}

/// Why no tuple is eligible: for `MinDd` the lexicographically first
/// tuple's TX status, else NotFinite (J) or RankDeficient (GDOP).
fn no_tuple_status(rule: Rule, event: &Vec4, sats: &[Sat], light: Option<&ShapiroLight>) -> Status {
    match rule {
        Rule::MaxJ => Status::NotFinite,
        Rule::MinGdop => Status::RankDeficient,
        Rule::MinDd => finish(event, sats, [0, 1, 2, 3], eager_points(sats, [0, 1, 2, 3]), sats.len(), light).status,
    }
}

/// The exhaustive double-double search (every tuple confirmed): the oracle
/// of the tests.
#[cfg(test)]
pub fn select_exhaustive(event: &Vec4, tau: &[DD], visible: &[bool], xt: &Lines, tx: &Lines, rule: Rule) -> Selection {
    let sats = usable(event, tau, visible, xt, tx, TxPoints::Eager);
    let v = sats.len();
    if v < 4 {
        return Selection::none(Status::TooFewInView, v);
    }
    let mut best: Option<(f64, [usize; 4])> = None;
    for_tuples(v, |_, t| {
        if let Some(sc) = confirm(rule, event, t.map(|i| &sats[i]), None) {
            if best.is_none_or(|(bs, _)| sc < bs) {
                best = Some((sc, t));
            }
        }
    });
    match best {
        Some((_, t)) => finish(event, &sats, t, eager_points(&sats, t), v, None),
        None => Selection::none(no_tuple_status(rule, event, &sats, None), v),
    }
}
