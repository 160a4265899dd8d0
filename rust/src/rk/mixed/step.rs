//! One trial step of the mixed-precision 9(8) pair: float64 stages from a
//! double-double state, the double-double update, the float64 error
//! estimate and the float64 interpolant coefficients of an accepted step.
//!
//! Every linear combination sum_j w_j k_j of the stage derivatives is
//! compensated (Dot2: TwoProd and TwoSum, the errors and w.lo k_j summed
//! apart) and rounded once. A plain float64 sum would be wrong by ~1e-16
//! sum |w_j k_j|, and the tableau's weights cancel heavily (sum_j |a_ij| is
//! 124 in row 16, the interpolant's sum |r_mk| up to 7e4): the rounding of
//! the stage arguments then sets a floor ~50 times the right-hand side's
//! own (1.4e-10 m on a 3e4 m oscillator over 30 periods, against 3e-12 m),
//! and the interpolant's coefficients are ~1e-8 m off. The low parts of the
//! weights go in as well: their float64 rounding (e.g. sum b_i = 1 to
//! 1e-16) acts on every step alike, a systematic error that grows with the
//! phase.

use super::MixedSystem;
use crate::dd::fma_path::{fma_dispatch, two_prod_g};
use crate::dd::{two_sum, DD};
use crate::rk::verner98_tableau as tab;

const K: usize = tab::STAGES + tab::EXTRA;
/// Largest dimension of a mixed system (the Encke deviation has 8).
const MAX_DIM: usize = 8;

pub(super) struct Workspace<const N: usize> {
    /// k[i] = f(t + c_i h, Y_i), float64.
    k: [[f64; N]; K],
    arg: [f64; N],
    pub y_new: [DD; N],
    pub err: [f64; N],
    /// h sum |b_i - bhat_i| |k_i|: the scale of err's own rounding.
    pub err_scale: [f64; N],
    pub rhs_evals: usize,
}

/// out[c] = sum_j w_j k[j n + c] (c < n = out.len()), compensated, rounded once.
#[inline(always)]
fn dot2_impl<const FMA: bool>(k: &[f64], row: &[(usize, DD)], out: &mut [f64]) {
    let n = out.len();
    let (mut s, mut e) = ([0.0f64; MAX_DIM], [0.0f64; MAX_DIM]);
    for &(j, w) in row {
        let kj = &k[j * n..(j + 1) * n];
        for c in 0..n {
            let (p, pe) = two_prod_g::<FMA>(w.hi, kj[c]);
            let (t, te) = two_sum(s[c], p);
            s[c] = t;
            e[c] += pe + te + w.lo * kj[c];
        }
    }
    for c in 0..n {
        out[c] = s[c] + e[c];
    }
}

fn dot2(k: &[f64], row: &[(usize, DD)], out: &mut [f64]) {
    fma_dispatch!(dot2_impl(k: &[f64] = k, row: &[(usize, DD)] = row, out: &mut [f64] = out) -> ())
}

impl<const N: usize> Workspace<N> {
    pub fn new() -> Self {
        assert!(N <= MAX_DIM, "mixed systems have at most {MAX_DIM} components");
        Workspace {
            k: [[0.0; N]; K],
            arg: [0.0; N],
            y_new: [DD::ZERO; N],
            err: [0.0; N],
            err_scale: [0.0; N],
            rhs_evals: 0,
        }
    }

    fn eval<S: MixedSystem<N>>(&mut self, sys: &S, frame: &S::Frame, t: DD, i: usize) -> bool {
        self.rhs_evals += 1;
        sys.rhs(frame, t, &self.arg, &mut self.k[i]);
        self.k[i].iter().all(|v| v.is_finite())
    }

    /// k[0] = f(t, y) at the start.
    pub fn eval_first<S: MixedSystem<N>>(&mut self, sys: &S, frame: &S::Frame, t: DD, y: &[DD; N]) -> bool {
        self.arg = y.map(|v| v.hi);
        self.eval(sys, frame, t, 0)
    }

    /// k[STAGES] = f(t_new, y_new) of an accepted step.
    pub fn eval_end<S: MixedSystem<N>>(&mut self, sys: &S, frame: &S::Frame, t_new: DD) -> bool {
        self.arg = self.y_new.map(|v| v.hi);
        self.eval(sys, frame, t_new, tab::STAGES)
    }

    /// The end stage becomes the next step's first.
    pub fn end_to_first(&mut self) {
        self.k[0] = self.k[tab::STAGES];
    }

    /// sum_j w_j k_j per component (`dot2`).
    fn combine(&self, row: &[(usize, DD)]) -> [f64; N] {
        let mut s = [0.0; N];
        dot2(self.k.as_flattened(), row, &mut s);
        s
    }

    /// arg = y + h sum_j a_ij k_j rounded to float64, y's low part added to
    /// the increment first.
    fn stage_arg(&mut self, y: &[DD; N], h: f64, row: &[(usize, DD)]) {
        let s = self.combine(row);
        for c in 0..N {
            self.arg[c] = y[c].hi + (y[c].lo + h * s[c]);
        }
    }

    /// Stages 2..16 from (t, y) with k[0] set; then y_new = y + h sum b_i k_i
    /// (the f64 increment times the double-double h, added in double-double)
    /// and err = h sum (b_i - bhat_i) k_i. False if a stage is not finite.
    pub fn trial<S: MixedSystem<N>>(&mut self, sys: &S, frame: &S::Frame, t: DD, y: &[DD; N], h: DD) -> bool {
        for i in 1..tab::STAGES {
            self.stage_arg(y, h.hi, tab::A[i]);
            if !self.eval(sys, frame, t + tab::C[i] * h, i) {
                return false;
            }
        }
        let g = self.combine(&tab::B);
        let e = self.combine(&tab::E);
        let mut e_abs = [0.0; N];
        for &(j, w) in tab::E.iter() {
            for (a, kc) in e_abs.iter_mut().zip(&self.k[j]) {
                *a += (w.hi * kc).abs();
            }
        }
        for c in 0..N {
            self.y_new[c] = y[c] + h * g[c];
            self.err[c] = h.hi * e[c];
            self.err_scale[c] = h.hi.abs() * e_abs[c];
        }
        self.y_new.iter().all(|v| v.is_finite()) && self.err.iter().all(|v| v.is_finite())
    }

    /// After `eval_end`: the extension stages and the coefficients d_1..d_9
    /// of y(t + theta h) = y + sum_k d_k theta^k (float64), appended to out.
    pub fn dense_coeffs<S: MixedSystem<N>>(
        &mut self,
        sys: &S,
        frame: &S::Frame,
        t: DD,
        y: &[DD; N],
        h: DD,
        out: &mut Vec<[f64; N]>,
    ) -> bool {
        for i in tab::STAGES + 1..K {
            self.stage_arg(y, h.hi, tab::A[i]);
            if !self.eval(sys, frame, t + tab::C[i] * h, i) {
                return false;
            }
        }
        for k in 0..tab::DEGREE {
            let mut row = [(0usize, DD::ZERO); tab::INTERP.len()];
            for (w, (&i, r)) in row.iter_mut().zip(tab::INTERP.iter().zip(tab::R.iter())) {
                *w = (i, r[k]);
            }
            out.push(self.combine(&row).map(|v| h.hi * v));
        }
        true
    }
}
