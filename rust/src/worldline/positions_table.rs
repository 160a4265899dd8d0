//! The satellite's geocentric position (t, x, y, z) per accepted step, in
//! Newton form, for the positions-only evaluation TX needs.
//!
//! On a step whose coordinate-time range lies inside one piece of the
//! Earth's interpolant (all but the few steps that straddle a bodies' step
//! boundary) the table holds x_sat - x_E(t) itself, so an evaluation skips
//! the Earth. The difference of the two interpolants is as smooth as they
//! are: the Earth's motion varies on ~5e6 s (the year; the Moon's pull on
//! ~4e5 s), so its degree-9 interpolation error over a step of minutes is
//! below 1e-30 m. On a straddling step the table holds the barycentric
//! x_sat and the caller subtracts x_E(t), as the full evaluation does.
//!
//! The engine's dense output is a degree-9 polynomial in theta = (tau -
//! tau_i)/h on each step, over all 8 state components. Sampling its first
//! four at the 10 Chebyshev-Lobatto points of [0, 1] and taking divided
//! differences gives the same polynomial in Newton form (up to rounding:
//! Lebesgue constant ~2.5 for these nodes, so ~3 u^2 |y| of the samples'
//! own rounding); evaluation then runs 4 interleaved chains instead of 8
//! sequential ones. theta = 0 returns the stored step state exactly; the
//! differences are taken of y - y_i, so their rounding is relative to the
//! change over the step, not to |t| ~ 1e13 m.

use crate::dd::fma_path::{div_dd_g, fma_dispatch, mul_dd_g};
use crate::dd::DD;
use crate::rk::step_containing;
use crate::rk::Solution;

const N: usize = 10;
/// Coefficient rows per step (what a stored table holds).
pub(crate) const ROWS_PER_STEP: usize = N;
const COMPONENTS: usize = 4;
/// One coefficient row: the (t, x, y, z) components of one divided difference.
type Row = [DD; COMPONENTS];

/// Chebyshev-Lobatto points (1 - cos(j pi / 9)) / 2, j = 0..9, in DD, in
/// Leja order from theta = 0 (each next node maximises the product of its
/// distances to the ones before): in natural order the divided differences
/// lose ~1e3 u^2 of the step's change, in Leja order they stay stable.
fn nodes() -> [DD; N] {
    let mut t = [DD::ZERO; N];
    for (j, v) in t.iter_mut().enumerate() {
        *v = match j {
            0 => DD::ZERO,
            9 => DD::ONE,
            _ => (DD::ONE - (DD::PI * (j as f64 / 9.0)).cos()).mul_pow2(0.5),
        };
    }
    let mut used = [false; N];
    let mut out = [DD::ZERO; N];
    used[0] = true;
    for k in 1..N {
        let score = |j: usize| (0..k).map(|o| (t[j].hi - out[o].hi).abs()).product::<f64>();
        let best = (0..N).filter(|&j| !used[j]).max_by(|&a, &b| score(a).total_cmp(&score(b))).unwrap();
        used[best] = true;
        out[k] = t[best];
    }
    out
}

pub struct SatPositions {
    times: Vec<DD>,
    /// Per step: whether it holds geocentric positions (else barycentric).
    geocentric: Vec<bool>,
    nodes: [DD; N],
    /// Per step: the step state, then the divided differences 1..N of the
    /// 4 components' change from it (order-major).
    coef: Vec<Row>,
}

impl SatPositions {
    /// From a dense solution whose first four components are (t, x, y, z)
    /// (barycentric); `earth(t)` gives the Earth's position and the piece of
    /// its interpolant at coordinate time t (None outside its span).
    pub fn build(sol: &Solution, earth: &dyn Fn(DD) -> Option<([DD; 3], usize)>) -> Option<SatPositions> {
        if !sol.has_dense_output() || sol.dim() < COMPONENTS {
            return None;
        }
        let th = nodes();
        let steps = sol.steps();
        let times: Vec<DD> = (0..=steps).map(|i| sol.step_time(i)).collect();
        let mut coef = Vec::with_capacity(steps * N);
        let mut geocentric = Vec::with_capacity(steps);
        let mut y = vec![DD::ZERO; sol.dim()];
        for i in 0..steps {
            let h = times[i + 1] - times[i];
            let mut a = [[DD::ZERO; COMPONENTS]; N];
            for (j, row) in a.iter_mut().enumerate() {
                // the ends exactly (the engine returns its stored states there)
                let t = if th[j] == DD::ZERO {
                    times[i]
                } else if th[j] == DD::ONE {
                    times[i + 1]
                } else {
                    times[i] + h * th[j]
                };
                sol.eval_into(t, &mut y).ok()?;
                row.copy_from_slice(&y[..COMPONENTS]);
            }
            // node 0 is theta = 0; the step end is one of the others
            let end = a.iter().zip(th.iter()).find(|(_, &t)| t == DD::ONE)?.0[0];
            let geo = earth(a[0][0])?.1 == earth(end)?.1;
            if geo {
                for row in a.iter_mut() {
                    let e = earth(row[0])?.0;
                    for k in 0..3 {
                        row[1 + k] -= e[k];
                    }
                }
            }
            geocentric.push(geo);
            // differences from the step state: rounding relative to the
            // change over the step, not to |t| (~1e13 m)
            let y0 = a[0];
            for row in a.iter_mut() {
                for (x, y) in row.iter_mut().zip(&y0) {
                    *x -= *y;
                }
            }
            for k in 1..N {
                for j in (k..N).rev() {
                    let d = th[j] - th[j - k];
                    let prev = a[j - 1];
                    for (x, p) in a[j].iter_mut().zip(&prev) {
                        *x = (*x - *p) / d;
                    }
                }
            }
            // row 0 holds the step state itself (its difference is zero)
            a[0] = y0;
            coef.extend_from_slice(&a);
        }
        Some(SatPositions { times, geocentric, nodes: th, coef })
    }

    /// (geocentric flags, coefficient rows): what `from_parts` takes back
    /// (the step times are the solution's).
    pub(crate) fn parts(&self) -> (&[bool], &[Row]) {
        (&self.geocentric, &self.coef)
    }

    /// The table `build` makes from the dense solution `sol`, given its
    /// flags and rows; None unless there is a flag and `N` rows per step.
    pub(crate) fn from_parts(sol: &Solution, geocentric: Vec<bool>, coef: Vec<Row>) -> Option<SatPositions> {
        let steps = sol.steps();
        let times = (0..=steps).map(|i| sol.step_time(i)).collect();
        (steps >= 1 && geocentric.len() == steps && coef.len() == steps * N).then(|| SatPositions {
            times,
            geocentric,
            nodes: nodes(),
            coef,
        })
    }

    /// `eval` by the plain (no FMA, no AVX2) copy, for the tests' comparison.
    #[cfg(test)]
    pub(crate) fn eval_plain(&self, tau: DD) -> Option<(Row, bool)> {
        let (a, geo, frac) = self.step_at(tau)?;
        Some((frac.map_or(a[0], |(num, den)| horner::<false>(a, &self.nodes, num / den)), geo))
    }

    /// Per accepted step: (start tau, end tau, holds geocentric positions).
    pub fn steps(&self) -> impl Iterator<Item = (DD, DD, bool)> + '_ {
        self.geocentric.iter().enumerate().map(|(i, &g)| (self.times[i], self.times[i + 1], g))
    }

    /// (t, x, y, z) at tau inside the span (the caller checks it), and
    /// whether it is geocentric (else the caller subtracts x_E(t)). The
    /// same bits on every CPU: the four components' chains run in AVX2
    /// lanes where the CPU has AVX2 and FMA, else with TwoProd by FMA where
    /// it has FMA, else plain.
    pub fn eval(&self, tau: DD) -> Option<(Row, bool)> {
        let (a, geo, frac) = self.step_at(tau)?;
        let Some(theta) = frac.map(theta_of) else { return Some((a[0], geo)) };
        #[cfg(target_arch = "x86_64")]
        if crate::dd::cpu::avx2_lanes() {
            // SAFETY: the CPU has AVX2 and FMA (`avx2_lanes` checked it just above).
            if let Some(p) = unsafe { horner_avx2(a, &self.nodes, theta) } {
                return Some((p, geo));
            }
        }
        let nodes = &self.nodes;
        Some((fma_dispatch!(horner(a: &[Row] = a, nodes: &[DD; N] = nodes, theta: DD = theta) -> Row), geo))
    }

    /// The evaluation at tau as `eval` would run it, when it is the common
    /// case: tau inside a step that holds geocentric positions, not at the
    /// step's start (None otherwise: `eval` itself, or the caller's Earth
    /// subtraction, handles those). `eval_four` runs four at once.
    pub fn chain_at(&self, tau: DD) -> Option<Chain<'_>> {
        match self.step_at(tau)? {
            (a, true, Some((num, den))) => Some(Chain { a, nodes: &self.nodes, num, den }),
            _ => None,
        }
    }

    /// The step's coefficients, its kind, and theta = (tau - tau_i)/h as the
    /// pair (tau - tau_i, h), not yet divided (None when tau is the step's
    /// start, whose state is stored exactly).
    fn step_at(&self, tau: DD) -> Option<(&[Row], bool, Option<Fraction>)> {
        let i = step_containing(&self.times, tau)?;
        let a = &self.coef[i * N..(i + 1) * N];
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        Some((a, self.geocentric[i], (tau != t0).then(|| (tau - t0, t1 - t0))))
    }
}

/// theta = (tau - tau_i) / h as the pair (tau - tau_i, h), not yet divided.
type Fraction = (DD, DD);

/// theta = (tau - tau_i) / h from `step_at`'s pair, its division's
/// TwoProds by FMA where the CPU has it: the `/` operator's bits wherever
/// Dekker's TwoProd there is exact (operands and quotient in
/// 1e-280..1e290, or zero).
fn theta_of((num, den): Fraction) -> DD {
    fma_dispatch!(div_dd_g(num: DD = num, den: DD = den) -> DD)
}

/// One geocentric evaluation of `eval`, located but not run (`chain_at`).
#[derive(Clone, Copy)]
pub struct Chain<'a> {
    a: &'a [Row],
    nodes: &'a [DD; N],
    /// theta = num / den
    num: DD,
    den: DD,
}

/// Four chains evaluated together, in interleaved AVX2 chains where the
/// CPU has AVX2 and FMA, so that one evaluation's dependent double-double
/// steps overlap the others' (a single chain is latency bound), their
/// four theta divisions in one lane division. out[k] is `eval`'s
/// geocentric position for chains[k], bit for bit: the same lane
/// operations in the same order, and where the CPU lacks AVX2 and FMA or a
/// lane is not finite, `eval`'s own fallback (the FMA-dispatched scalar
/// division and Horner).
pub fn eval_four(chains: &[Chain<'_>; 4]) -> [Row; 4] {
    #[cfg(target_arch = "x86_64")]
    let lanes = if crate::dd::cpu::avx2_lanes() {
        // SAFETY: the CPU has AVX2 and FMA (`avx2_lanes` checked it just above).
        unsafe { horner_avx2_x4(chains) }
    } else {
        [None; 4]
    };
    #[cfg(not(target_arch = "x86_64"))]
    let lanes: [Option<Row>; 4] = [None; 4];
    std::array::from_fn(|k| {
        lanes[k].unwrap_or_else(|| {
            let Chain { a, nodes, num, den } = chains[k];
            let theta = theta_of((num, den));
            fma_dispatch!(horner(a: &[Row] = a, nodes: &[DD; N] = nodes, theta: DD = theta) -> Row)
        })
    })
}

/// Four `horner_avx2` chains in one loop.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn horner_avx2_x4(c: &[Chain<'_>; 4]) -> [Option<Row>; 4] {
    use crate::dd::simd4::{add, all_finite, div, load, mul, store};
    let at = |k: usize, j: usize| c[k].a[j].as_ptr() as *const f64;
    let mut p = [load(at(0, N - 1)), load(at(1, N - 1)), load(at(2, N - 1)), load(at(3, N - 1))];
    // chain k in lane k. theta by the lane division: the scalar bits where
    // finite; a non-finite theta makes the chain's row non-finite, which
    // `eval_four` then recomputes by the scalar code
    let theta = div(across(c[0].num, c[1].num, c[2].num, c[3].num), across(c[0].den, c[1].den, c[2].den, c[3].den));
    // the four theta - nodes[j] in one lane addition (`sub`'s operations;
    // a finite theta and the nodes lie in [0, 1], so `sub`'s non-finite
    // fallback never applies; a non-finite theta makes its row non-finite)
    for j in (1..N - 1).rev() {
        let w = add(theta, across(-c[0].nodes[j], -c[1].nodes[j], -c[2].nodes[j], -c[3].nodes[j]));
        // lane k of w broadcast to the four components of chain k
        let ws = broadcasts(w);
        for (k, pk) in p.iter_mut().enumerate() {
            *pk = add(load(at(k, j)), mul(ws[k], *pk));
        }
    }
    let thetas = broadcasts(theta);
    std::array::from_fn(|k| {
        let r = add(load(at(k, 0)), mul(thetas[k], p[k]));
        all_finite(r).then(|| {
            let mut out = [DD::ZERO; COMPONENTS];
            store(r, out.as_mut_ptr() as *mut f64);
            out
        })
    })
}

/// Four double-doubles, one per lane (lane k = the k-th).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn across(v0: DD, v1: DD, v2: DD, v3: DD) -> crate::dd::simd4::D4 {
    use std::arch::x86_64::_mm256_setr_pd as setr;
    crate::dd::simd4::D4 { hi: setr(v0.hi, v1.hi, v2.hi, v3.hi), lo: setr(v0.lo, v1.lo, v2.lo, v3.lo) }
}

/// Lane k of `w` in all four lanes, for k = 0..3.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn broadcasts(w: crate::dd::simd4::D4) -> [crate::dd::simd4::D4; 4] {
    use crate::dd::simd4::D4;
    use std::arch::x86_64::_mm256_permute4x64_pd as lane;
    [
        D4 { hi: lane::<0b00_00_00_00>(w.hi), lo: lane::<0b00_00_00_00>(w.lo) },
        D4 { hi: lane::<0b01_01_01_01>(w.hi), lo: lane::<0b01_01_01_01>(w.lo) },
        D4 { hi: lane::<0b10_10_10_10>(w.hi), lo: lane::<0b10_10_10_10>(w.lo) },
        D4 { hi: lane::<0b11_11_11_11>(w.hi), lo: lane::<0b11_11_11_11>(w.lo) },
    ]
}

/// The Newton form at theta, the components' chains interleaved.
#[inline(always)]
fn horner<const FMA: bool>(a: &[Row], nodes: &[DD; N], theta: DD) -> Row {
    let mut p = a[N - 1];
    for j in (1..N - 1).rev() {
        let w = theta - nodes[j];
        for c in 0..COMPONENTS {
            p[c] = a[j][c] + mul_dd_g::<FMA>(w, p[c]);
        }
    }
    // node 0 is theta = 0, where the difference from the state vanishes
    std::array::from_fn(|c| a[0][c] + mul_dd_g::<FMA>(theta, p[c]))
}

/// `horner` with the four components in AVX2 lanes: the same operations
/// lane by lane (dd/simd4.rs), so the same bits; None when a result is not
/// finite (the scalar copy's handling applies then).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn horner_avx2(a: &[Row], nodes: &[DD; N], theta: DD) -> Option<Row> {
    use crate::dd::simd4::{add, all_finite, load, mul, splat, store};
    // [DD; 4] is 8 f64 (DD is repr(C) { hi, lo })
    let at = |j: usize| a[j].as_ptr() as *const f64;
    let mut p = load(at(N - 1));
    for j in (1..N - 1).rev() {
        let w = theta - nodes[j];
        p = add(load(at(j)), mul(splat(w.hi, w.lo), p));
    }
    let r = add(load(at(0)), mul(splat(theta.hi, theta.lo), p));
    if !all_finite(r) {
        return None;
    }
    let mut out = [DD::ZERO; COMPONENTS];
    store(r, out.as_mut_ptr() as *mut f64);
    Some(out)
}
