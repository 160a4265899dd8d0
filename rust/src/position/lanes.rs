//! The batch entry points that run users in SIMD lanes where they can: XT
//! of several events on one world line (`emission_times`) and TX of several
//! users (`fixes`). The width is chosen at run time (`dd::cpu::width`): 8
//! lanes with AVX-512F, 4 with AVX2 (both with FMA), else the scalar code;
//! `RPS_RS_SIMD=0` or `dd::cpu::set_simd(false)` forces the scalar code.
//!
//! Every lane performs the scalar path's operations in the scalar order
//! (`dd/lanes.rs`), so the results are bit-identical to `emission_time` and
//! `fix_from`; a lane the kernels mark as off their path is recomputed by
//! those scalar functions. A partial group of users is padded by repeating
//! its last user (the padding's results are dropped). Lanes exist for
//! nominal world lines (the world-line evaluation in lanes); for other
//! lines TX still locates in lanes from scalar evaluations, XT runs scalar.

use super::batch::{emission_positions, fix_from, u_error_from, Fix, Lines, UError};
use super::status::Status;
use super::tx::{choose, Location, RootRule};
use super::xt::{emission_time, Emission};
use crate::dd::cpu::{width, Width};
use crate::dd::DD;
use crate::spacetime::Vec4;
use crate::worldline::WorldLine;

/// Users per group: a multiple of every lane width.
pub const GROUP: usize = 8;

/// XT of `events` on `line` into `out` (same length): `emission_time` for
/// each, in lanes where the CPU and the line allow.
pub fn emission_times(line: &dyn WorldLine, events: &[Vec4], out: &mut [Emission]) {
    emission_times_with(width(), line, events, out)
}

/// XT on `line` of the users in `users` that `wanted` marks, `GROUP` of
/// them at a time in lanes: `each(user, emission)` for every solve, in
/// user order (none when no user is wanted).
pub fn emission_times_of(
    line: &dyn WorldLine,
    users: std::ops::Range<usize>,
    events: &[Vec4],
    wanted: impl Fn(usize) -> bool,
    mut each: impl FnMut(usize, &Emission),
) {
    let (mut which, mut evs) = ([0usize; GROUP], [[DD::ZERO; 4]; GROUP]);
    let mut ems = [Emission::skipped(super::status::Status::TooFewInView); GROUP];
    let mut m = 0;
    let mut solve = |m: usize, which: &[usize], evs: &[Vec4]| {
        emission_times(line, &evs[..m], &mut ems[..m]);
        which[..m].iter().zip(&ems[..m]).for_each(|(&u, e)| each(u, e));
    };
    for u in users.filter(|&u| wanted(u)) {
        (which[m], evs[m]) = (u, events[u]);
        m += 1;
        if m == GROUP {
            solve(m, &which, &evs);
            m = 0;
        }
    }
    if m > 0 {
        solve(m, &which, &evs);
    }
}

/// `emission_times` at a given width (at most the CPU's).
fn emission_times_with(width: Width, line: &dyn WorldLine, events: &[Vec4], out: &mut [Emission]) {
    #[cfg(target_arch = "x86_64")]
    if let Some(w) = line.as_nominal() {
        match width {
            // SAFETY: width() reports AVX-512F + FMA, resp. AVX2 + FMA, on this CPU
            Width::Avx512 => return unsafe { x86::xt_avx512(w, line, events, out) },
            Width::Avx2 => return unsafe { x86::xt_avx2(w, line, events, out) },
            Width::Scalar => {}
        }
    }
    for (o, e) in out.iter_mut().zip(events) {
        *o = emission_time(line, e);
    }
}

/// TX of users with proper times `taus` on four `lines`, each root chosen
/// by `rule(i)`: `fix_from(emission_positions(lines, tau), rule)` for each.
pub fn fixes(lines: &Lines, taus: &[[DD; 4]], rule: &dyn Fn(usize) -> RootRule, out: &mut [Fix]) {
    fixes_with(width(), lines, taus, rule, out)
}

/// `fixes` at a given width (at most the CPU's).
fn fixes_with(width: Width, lines: &Lines, taus: &[[DD; 4]], rule: &dyn Fn(usize) -> RootRule, out: &mut [Fix]) {
    #[cfg(target_arch = "x86_64")]
    {
        match width {
            // SAFETY: as in emission_times
            Width::Avx512 => return unsafe { x86::tx_avx512(lines, taus, rule, out) },
            Width::Avx2 => return unsafe { x86::tx_avx2(lines, taus, rule, out) },
            Width::Scalar => {}
        }
    }
    for (i, (o, t)) in out.iter_mut().zip(taus).enumerate() {
        *o = fix_from(emission_positions(lines, t), &rule(i));
    }
}

/// `batch::u_error` for each of `events` into `out` (same length): XT of
/// every line over all the users in lanes, then TX of the users whose four
/// solves succeeded in lanes, the rest of each element as `u_error`.
pub fn u_errors(events: &[Vec4], xt_lines: &Lines, tx_lines: &Lines, out: &mut [UError]) {
    let n = events.len();
    let mut ems = vec![[Emission::skipped(Status::Ok); 4]; n];
    let mut one = vec![Emission::skipped(Status::Ok); n];
    for (a, line) in xt_lines.iter().enumerate().take(4) {
        emission_times(*line, events, &mut one);
        for (e, o) in ems.iter_mut().zip(&one) {
            e[a] = *o;
        }
    }
    let ok: Vec<usize> = (0..n).filter(|&i| ems[i].iter().all(|e| e.status == Status::Ok)).collect();
    let taus: Vec<[DD; 4]> = ok.iter().map(|&i| ems[i].map(|e| e.tau)).collect();
    let mut fx = vec![fix_from(Err(Status::NotFinite), &RootRule::Orientation(0)); ok.len()];
    fixes(tx_lines, &taus, &|j| RootRule::Nearest(events[ok[j]]), &mut fx);
    let mut next = ok.iter().zip(&fx).peekable();
    for (i, o) in out.iter_mut().enumerate() {
        let fix = match next.peek() {
            Some((&j, f)) if j == i => {
                let f = **f;
                next.next();
                Some(f)
            }
            _ => None,
        };
        // (fix is always Some here: the scalar TX only as a formality)
        let scalar = |tau: &[DD; 4]| fix_from(emission_positions(tx_lines, tau), &RootRule::Nearest(events[i]));
        *o = u_error_from(&events[i], &ems[i], |tau| fix.unwrap_or_else(|| scalar(tau)));
    }
}

/// The chosen root of a located configuration (`fix_from`'s second half).
fn fix_of(location: Location, rule: &RootRule) -> Fix {
    let (event, status) = choose(&location, rule);
    Fix { location, event, status }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::*;
    use crate::dd::lanes::{Lane, DL, F4, F8};
    use crate::position::{tx_lanes, xt_lanes};
    use crate::worldline::nominal::NominalWorldLine;
    use crate::worldline::nominal_lanes::position;

    #[target_feature(enable = "avx512f,avx2,fma")]
    pub unsafe fn xt_avx512(w: &NominalWorldLine, line: &dyn WorldLine, ev: &[Vec4], out: &mut [Emission]) {
        xt::<F8>(w, line, ev, out)
    }

    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn xt_avx2(w: &NominalWorldLine, line: &dyn WorldLine, ev: &[Vec4], out: &mut [Emission]) {
        xt::<F4>(w, line, ev, out)
    }

    #[target_feature(enable = "avx512f,avx2,fma")]
    pub unsafe fn tx_avx512(lines: &Lines, taus: &[[DD; 4]], rule: &dyn Fn(usize) -> RootRule, out: &mut [Fix]) {
        tx::<F8>(lines, taus, rule, out)
    }

    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn tx_avx2(lines: &Lines, taus: &[[DD; 4]], rule: &dyn Fn(usize) -> RootRule, out: &mut [Fix]) {
        tx::<F4>(lines, taus, rule, out)
    }

    /// `items` in groups of `V::N`, the last one padded with its last item.
    #[inline(always)]
    fn groups<T: Copy>(items: &[T], n: usize) -> impl Iterator<Item = (usize, [T; 8], usize)> + '_ {
        (0..items.len()).step_by(n).map(move |s| {
            let len = n.min(items.len() - s);
            let mut g = [items[s + len - 1]; 8];
            g[..len].copy_from_slice(&items[s..s + len]);
            (s, g, len)
        })
    }

    #[inline(always)]
    unsafe fn xt<V: Lane>(w: &NominalWorldLine, line: &dyn WorldLine, ev: &[Vec4], out: &mut [Emission]) {
        for (s, g, len) in groups(ev, V::N) {
            let mut o = [Emission::skipped(Status::Ok); 8];
            let redo = xt_lanes::solve::<V>(w, &g, &mut o);
            for i in 0..len {
                out[s + i] = if redo & (1 << i) != 0 { emission_time(line, &g[i]) } else { o[i] };
            }
        }
    }

    #[inline(always)]
    unsafe fn tx<V: Lane>(lines: &Lines, taus: &[[DD; 4]], rule: &dyn Fn(usize) -> RootRule, out: &mut [Fix]) {
        let n = V::N;
        for (s, g, len) in groups(taus, n) {
            // the emission events: nominal lines in lanes, others scalar
            let mut em = [[[DD::ZERO; 4]; 4]; 8];
            let mut redo = 0u32;
            for (a, line) in lines.iter().enumerate().take(4) {
                if let Some(wl) = line.as_nominal() {
                    let mut t = [DD::ZERO; 8];
                    for (ti, gi) in t.iter_mut().zip(&g[..n]) {
                        *ti = gi[a];
                    }
                    let (x, off) = position(wl, DL::<V>::load(&t));
                    redo |= V::bits(off);
                    let mut c = [[DD::ZERO; 8]; 4];
                    for k in 0..4 {
                        x[k].store(&mut c[k]);
                    }
                    for (i, e) in em.iter_mut().enumerate().take(n) {
                        e[a] = [c[0][i], c[1][i], c[2][i], c[3][i]];
                    }
                } else {
                    for (i, e) in em.iter_mut().enumerate().take(n) {
                        match line.position(g[i][a]) {
                            Ok(x) => e[a] = x,
                            Err(_) => redo |= 1 << i,
                        }
                    }
                }
            }
            let mut loc = [tx_lanes_placeholder(); 8];
            redo |= tx_lanes::locate::<V>(&em[..n], &mut loc);
            for i in 0..len {
                out[s + i] = if redo & (1 << i) != 0 {
                    fix_from(emission_positions(lines, &g[i]), &rule(s + i))
                } else {
                    fix_of(loc[i], &rule(s + i))
                };
            }
        }
    }

    /// A Location to overwrite.
    fn tx_lanes_placeholder() -> Location {
        crate::position::tx::locate(&[[DD::NAN; 4]; 4])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dd::cpu::{has_avx2_fma, has_avx512f};
    use crate::worldline::nominal::{Constellation, NominalWorldLine};

    /// The widths this CPU can run.
    fn widths() -> Vec<Width> {
        let mut w = vec![Width::Scalar];
        if has_avx2_fma() {
            w.push(Width::Avx2);
        }
        if has_avx512f() && has_avx2_fma() {
            w.push(Width::Avx512);
        }
        w
    }

    /// Users from the ground to beyond the orbits, at times from the epoch
    /// to a week, with a few odd ones (non-finite, at the Earth's centre).
    fn events(n: usize) -> Vec<Vec4> {
        let mut s = 0.577_f64;
        let mut next = move || {
            s = (s * 3.7 + 0.123).fract();
            s
        };
        (0..n)
            .map(|i| {
                let r = 6.4e6 + 6e7 * next();
                let (z, ph) = (2.0 * next() - 1.0, std::f64::consts::TAU * next());
                let q = (1.0 - z * z).sqrt();
                let t = DD::from_f64(2e14 * next()) + 1e-3 * next();
                let mut e = [t, DD::from_f64(r * q * ph.cos()), DD::from_f64(r * q * ph.sin()), DD::from_f64(r * z)];
                match i % 37 {
                    5 => e[2] = DD::NAN,
                    11 => e[0] = DD::from_f64(f64::INFINITY),
                    17 => e[1..].iter_mut().for_each(|c| *c = DD::ZERO),
                    _ => {}
                }
                e
            })
            .collect()
    }

    fn bits(v: &Vec4) -> [(u64, u64); 4] {
        v.map(|c| (c.hi.to_bits(), c.lo.to_bits()))
    }

    /// Oracle: the scalar solves `emission_time` and `fix_from`. At every
    /// width the CPU has, the lanes give their bits (proper times, roots,
    /// chosen events, evaluation counts, statuses, the last iterate), for
    /// any number of users (partial groups included).
    #[test]
    fn lanes_have_the_scalar_bits() {
        let lines: Vec<NominalWorldLine> =
            [2, 5, 20, 23].map(|n| NominalWorldLine::new(Constellation::Galileo.orbit(n, false).unwrap())).to_vec();
        let refs: Vec<&dyn WorldLine> = lines.iter().map(|l| l as &dyn WorldLine).collect();
        for n in [1, 3, 8, 13, 301] {
            let ev = events(n);
            let mut taus = vec![[DD::ZERO; 4]; n];
            for (a, line) in refs.iter().enumerate() {
                let want: Vec<Emission> = ev.iter().map(|e| emission_time(*line, e)).collect();
                for w in widths() {
                    let mut got = vec![Emission::skipped(Status::Ok); n];
                    emission_times_with(w, *line, &ev, &mut got);
                    for (i, (g, e)) in got.iter().zip(&want).enumerate() {
                        let key =
                            |e: &Emission| ((e.tau.hi.to_bits(), e.tau.lo.to_bits()), e.status, e.evals, e.last());
                        let (kg, ke) = (key(g), key(e));
                        assert_eq!((kg.0, kg.1, kg.2), (ke.0, ke.1, ke.2), "XT {w:?} line {a} user {i}");
                        assert_eq!(bits(&kg.3 .0), bits(&ke.3 .0), "XT last X {w:?} line {a} user {i}");
                    }
                }
                for (t, e) in taus.iter_mut().zip(&want) {
                    t[a] = e.tau;
                }
            }
            let rule = |i: usize| RootRule::Nearest(ev[i]);
            let want: Vec<Fix> =
                taus.iter().enumerate().map(|(i, t)| fix_from(emission_positions(&refs, t), &rule(i))).collect();
            for w in widths() {
                let mut got = vec![fix_from(Err(Status::NotFinite), &RootRule::Orientation(0)); n];
                fixes_with(w, &refs, &taus, &rule, &mut got);
                for (i, (g, e)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(bits(&g.event), bits(&e.event), "TX {w:?} user {i}");
                    assert_eq!(
                        g.location.roots.map(|r| bits(&r)),
                        e.location.roots.map(|r| bits(&r)),
                        "TX roots {w:?} {i}"
                    );
                    let flags = |f: &Fix| {
                        (f.status, f.location.admissible, f.location.chi_class, f.location.double_root, f.location.base)
                    };
                    assert_eq!(flags(g), flags(e), "TX flags {w:?} user {i}");
                }
            }
            // the U-error elements (XT and TX on the same lines here)
            let want: Vec<UError> = ev.iter().map(|e| crate::position::batch::u_error(e, &refs, &refs)).collect();
            let mut got = want.clone();
            u_errors(&ev, &refs, &refs, &mut got);
            for (i, (g, e)) in got.iter().zip(&want).enumerate() {
                let key = |u: &UError| {
                    (
                        u.tau.map(|t| t.hi.to_bits()),
                        bits(&u.fix.event),
                        u.delta_d.hi.to_bits(),
                        u.jacobian_xt.to_bits(),
                        u.status,
                    )
                };
                assert_eq!(key(g), key(e), "U-error user {i}");
            }
        }
    }
}
