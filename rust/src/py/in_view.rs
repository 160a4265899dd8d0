//! Binding of the one-pass all-in-view kernel (`crate::position::in_view`):
//! M Earth-fixed receivers (rows of 14 as `visible_kernel` takes them),
//! their double-double events (M * 4, 2), N candidate satellites on two
//! sets of world lines; results written into preallocated outputs.

use super::position::{all_in_view_lines, fill_batched, quads, refs, rw, slice_mut, Out1};
use super::visibility::{receivers_of, rows};
use super::worldlines::{dd_rows, WorldLines};
use crate::dd::DD;
use crate::position::fill::{Cols, Widths};
use crate::position::in_view::{all_in_view_batch, InViewFix, Screen, Sky, BATCH};
use crate::spacetime::Vec4;
use crate::visibility::Mask;
use crate::worldline::WorldLine;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// All in view for M receivers: visible (M * N,) bool, n_visible (M,)
/// int32, delta_d and delta_t (M,) f64 (metres), status (M,) int8, gdop
/// (M,) f64. XT on `xt_lines`, the least squares on `tx_lines` (N each,
/// the same satellites). `screen`: the pre-screen's T distinct instants
/// (float64 proper times tau = t, metres: the satellites' approximate
/// positions are `xt_lines`' events there, rounded to float64, NaN where
/// the evaluation fails), each receiver's instant (M,) int64 in 0..T, and
/// the lowest elevation kept, degrees; None: XT on every satellite.
#[pyfunction]
#[pyo3(signature = (events, receivers, mask_deg, xt_lines, tx_lines, visible, n_visible, delta_d, delta_t, status, gdop, screen=None, chunk=64, threads=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature
fn all_in_view_pass(
    py: Python<'_>,
    events: PyReadonlyArray2<'_, f64>,
    receivers: PyReadonlyArray2<'_, f64>,
    mask_deg: f64,
    xt_lines: &WorldLines,
    tx_lines: &WorldLines,
    visible: Out1<'_, bool>,
    n_visible: Out1<'_, i32>,
    delta_d: Out1<'_, f64>,
    delta_t: Out1<'_, f64>,
    status: Out1<'_, i8>,
    gdop: Out1<'_, f64>,
    screen: Option<(PyReadonlyArray1<'_, f64>, PyReadonlyArray1<'_, i64>, f64)>,
    chunk: usize,
    threads: Option<usize>,
) -> PyResult<()> {
    let (xl, tl) = (all_in_view_lines("xt_lines", xt_lines)?, all_in_view_lines("tx_lines", tx_lines)?);
    let n = xl.len();
    if tl.len() != n {
        return Err(PyValueError::new_err(format!("xt_lines and tx_lines: {n} and {} satellites", tl.len())));
    }
    let ev_rows = dd_rows("events", &events)?;
    let ev: &[Vec4] = quads("events", &ev_rows)?;
    let rxs = receivers_of(&rows::<14>("receivers", &receivers)?);
    let m = ev.len();
    let (xr, tr) = (refs(&xl), refs(&tl));
    if rxs.len() != m {
        return Err(PyValueError::new_err(format!("receivers: {} rows for {m} events", rxs.len())));
    }
    let screen_in = match &screen {
        None => None,
        Some((times, inst, min_deg)) => {
            let times = times.as_slice().map_err(|_| PyValueError::new_err("screen times: must be C-contiguous"))?;
            let t = times.len();
            let inst = inst.as_slice().map_err(|_| PyValueError::new_err("screen instants: must be C-contiguous"))?;
            if inst.len() != m || inst.iter().any(|&i| i < 0 || i as usize >= t) {
                return Err(PyValueError::new_err(format!("screen instants: expected {m} indices in 0..{t}")));
            }
            let pts = py.allow_threads(|| instant_points(times, &xr));
            Some((pts, inst.iter().map(|&i| i as usize).collect::<Vec<_>>(), min_deg.to_radians().sin()))
        }
    };
    let sky = Sky {
        receivers: &rxs,
        mask: Mask::new(mask_deg),
        screen: screen_in.as_ref().map(|(p, i, s)| Screen { points: p, instant: i, sin_min: *s }),
    };
    let (mut vis, mut nv) = (rw("visible", &visible)?, rw("n_visible", &n_visible)?);
    let (mut dd, mut dt) = (rw("delta_d", &delta_d)?, rw("delta_t", &delta_t)?);
    let (mut st, mut gd) = (rw("status", &status)?, rw("gdop", &gdop)?);
    let cols = Cols {
        f64s: vec![slice_mut("delta_d", &mut dd)?, slice_mut("delta_t", &mut dt)?, slice_mut("gdop", &mut gd)?],
        i8s: vec![slice_mut("status", &mut st)?],
        bools: vec![slice_mut("visible", &mut vis)?],
        i32s: vec![slice_mut("n_visible", &mut nv)?],
        ..Default::default()
    };
    let widths = Widths { f64s: vec![1, 1, 1], i8s: vec![1], bools: vec![n], i32s: vec![1], ..Default::default() };
    fill_batched(
        py,
        threads,
        (m, chunk, BATCH),
        (cols, &widths),
        |users, out: &mut Vec<InViewFix>| all_in_view_batch(users, ev, &sky, (&xr, &tr), out),
        |f, r, j| {
            r.f64(0, j, f.delta_d_m);
            r.f64(1, j, f.delta_t_m);
            r.f64(2, j, f.gdop);
            r.i8(0, j, [f.status.code()]);
            r.bools(0, j, f.visible.iter().copied());
            r.i32(0, j, [f.n_visible as i32]);
        },
    )
}

/// Each line's event at each proper time tau = t (instant-major), rounded
/// to float64 (hi + lo): NaN where the evaluation fails.
fn instant_points(times: &[f64], lines: &[&dyn WorldLine]) -> Vec<[f64; 4]> {
    let at =
        |t: f64, l: &&dyn WorldLine| l.event(DD::from_f64(t)).map_or([f64::NAN; 4], |(x, _)| x.map(|c| c.hi + c.lo));
    times.iter().flat_map(|&t| lines.iter().map(move |l| at(t, l))).collect()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(all_in_view_pass, m)?)?;
    Ok(())
}
