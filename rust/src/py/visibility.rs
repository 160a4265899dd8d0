//! Binding of the visibility kernel (`crate::visibility`): M receivers,
//! each with N emission points. Inputs are C-contiguous float64 arrays
//! (receivers (M, 3) ITRS m, geodetic (M, 2) latitude and longitude in
//! radians, c2t (M, 9) row-major matrices, emission (M * N, 3) GCRS m);
//! results are written into preallocated flat (M * N,) outputs.

use super::position::{fill, fill_batched};
use crate::position::fill::{Cols, Widths};
use crate::visibility::{may_rise_above, sight, visible, Mask, Receiver, RECEIVER_TOL_M, WGS84_A_M, WGS84_B_M};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2, PyReadwriteArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub(super) fn rows<const K: usize>(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; K]>> {
    let shape = a.shape();
    if shape[1] != K {
        return Err(PyValueError::new_err(format!("{name}: expected {K} columns, got shape {shape:?}")));
    }
    let flat = a.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: must be C-contiguous")))?;
    Ok(flat.chunks_exact(K).map(|c| std::array::from_fn(|i| c[i])).collect())
}

/// The emission points of a kernel read in place: C-contiguous rows (x, y, z)
/// or events (t, x, y, z) (no copy of the M * N rows).
struct Points<'a> {
    flat: &'a [f64],
    width: usize,
}

impl Points<'_> {
    fn len(&self) -> usize {
        self.flat.len() / self.width
    }

    /// Point k's (x, y, z).
    fn get(&self, k: usize) -> [f64; 3] {
        let r = &self.flat[(k + 1) * self.width - 3..(k + 1) * self.width];
        [r[0], r[1], r[2]]
    }
}

fn points<'a>(name: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<Points<'a>> {
    let width = a.shape()[1];
    if width != 3 && width != 4 {
        return Err(PyValueError::new_err(format!("{name}: expected 3 or 4 columns, got shape {:?}", a.shape())));
    }
    let flat = a.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: must be C-contiguous")))?;
    Ok(Points { flat, width })
}

fn rw<'py, T: numpy::Element>(name: &str, a: &Bound<'py, PyArray1<T>>) -> PyResult<PyReadwriteArray1<'py, T>> {
    a.try_readwrite().map_err(|e| {
        PyValueError::new_err(format!("{name}: cannot write into this array ({e}); pass a separate, writeable output"))
    })
}

fn slice_mut<'a, T: numpy::Element>(name: &str, a: &'a mut PyReadwriteArray1<'_, T>) -> PyResult<&'a mut [T]> {
    a.as_slice_mut().map_err(|_| PyValueError::new_err(format!("{name}: the output array must be C-contiguous")))
}

/// Receivers from rows of 14 (ITRS position m, geodetic latitude and
/// longitude rad, row-major C2T), the (M * N, 3) emission points and N.
fn receiver_rows<'a>(
    receivers: &PyReadonlyArray2<'_, f64>,
    emission: &'a PyReadonlyArray2<'_, f64>,
) -> PyResult<(Vec<Receiver>, Points<'a>, usize)> {
    let rows14: Vec<[f64; 14]> = rows("receivers", receivers)?;
    let em = points("emission", emission)?;
    let m = rows14.len();
    if (m == 0 && em.len() > 0) || (m > 0 && !em.len().is_multiple_of(m)) {
        return Err(PyValueError::new_err(format!("emission: {} rows, not a multiple of {m} receivers", em.len())));
    }
    let n = em.len().checked_div(m).unwrap_or(0);
    Ok((receivers_of(&rows14), em, n))
}

/// Receivers from rows of 14: ITRS position (m), geodetic latitude and
/// longitude (rad), row-major C2T.
pub(super) fn receivers_of(rows14: &[[f64; 14]]) -> Vec<Receiver> {
    rows14
        .iter()
        .map(|r| {
            Receiver::new(
                [r[0], r[1], r[2]],
                r[3],
                r[4],
                [[r[5], r[6], r[7]], [r[8], r[9], r[10]], [r[11], r[12], r[13]]],
            )
        })
        .collect()
}

/// The elevation pre-screen (`may_rise_above`) of M receivers given as
/// rows of 14: ITRS position (m), geodetic latitude and longitude (rad) and
/// the row-major C2T matrix; `out[k]` for every (receiver, point) pair of
/// `emission` (M * N, 3) points or (M * N, 4) events, receiver-major: whether the point's elevation may
/// be at least `min_deg` (non-finite points: true).
#[pyfunction]
#[pyo3(signature = (receivers, emission, out, min_deg, chunk=64, threads=None))]
fn elevation_screen_kernel(
    py: Python<'_>,
    receivers: PyReadonlyArray2<'_, f64>,
    emission: PyReadonlyArray2<'_, f64>,
    out: Bound<'_, PyArray1<bool>>,
    min_deg: f64,
    chunk: usize,
    threads: Option<usize>,
) -> PyResult<()> {
    let sin_min = min_deg.to_radians().sin();
    per_pair(py, (&receivers, &emission, &out), (chunk, threads), |rx, s| may_rise_above(rx, s, sin_min))
}

/// `out[k] = test(receiver, point)` for every (receiver, point) pair of
/// `receiver_rows`, receiver-major; each batch is one receiver's points.
fn per_pair(
    py: Python<'_>,
    (receivers, emission, out): (&PyReadonlyArray2<'_, f64>, &PyReadonlyArray2<'_, f64>, &Bound<'_, PyArray1<bool>>),
    (chunk, threads): (usize, Option<usize>),
    test: impl Fn(&Receiver, [f64; 3]) -> bool + Sync + Send,
) -> PyResult<()> {
    let (rxs, em, n) = receiver_rows(receivers, emission)?;
    let m = rxs.len();
    let mut o = rw("out", out)?;
    let cols = Cols { bools: vec![slice_mut("out", &mut o)?], ..Default::default() };
    let widths = Widths { bools: vec![1], ..Default::default() };
    // batches of n pairs from multiples of n: one receiver each
    let per_receiver = |r: std::ops::Range<usize>, out: &mut Vec<bool>| {
        let rx = &rxs[r.start / n];
        out.extend(r.map(|k| test(rx, em.get(k))));
    };
    let sizes = (m * n, chunk.saturating_mul(n.max(1)), n);
    fill_batched(py, threads, sizes, (cols, &widths), per_receiver, |v, r, j| r.bools(0, j, [*v]))
}

/// `visible` (the `visible` of `visibility_kernel` alone) of every
/// (receiver, point) pair, receivers as in `elevation_screen_kernel`.
#[pyfunction]
#[pyo3(signature = (receivers, emission, out, mask_deg, chunk=64, threads=None))]
fn visible_kernel(
    py: Python<'_>,
    receivers: PyReadonlyArray2<'_, f64>,
    emission: PyReadonlyArray2<'_, f64>,
    out: Bound<'_, PyArray1<bool>>,
    mask_deg: f64,
    chunk: usize,
    threads: Option<usize>,
) -> PyResult<()> {
    let mask = Mask::new(mask_deg);
    per_pair(py, (&receivers, &emission, &out), (chunk, threads), |rx, s| visible(rx, s, &mask))
}

/// Elevation (deg), azimuth (deg), clears, visible and status of every
/// (receiver, emission point) pair, receiver-major, written into the five
/// (M * N,) outputs. `mask_deg` None: occultation only (visible = clears).
#[pyfunction]
#[pyo3(signature = (receivers, geodetic, c2t, emission, elevation, azimuth, clears, visible, status, mask_deg=None, chunk=64, threads=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature
fn visibility_kernel(
    py: Python<'_>,
    receivers: PyReadonlyArray2<'_, f64>,
    geodetic: PyReadonlyArray2<'_, f64>,
    c2t: PyReadonlyArray2<'_, f64>,
    emission: PyReadonlyArray2<'_, f64>,
    elevation: Bound<'_, PyArray1<f64>>,
    azimuth: Bound<'_, PyArray1<f64>>,
    clears: Bound<'_, PyArray1<bool>>,
    visible: Bound<'_, PyArray1<bool>>,
    status: Bound<'_, PyArray1<i8>>,
    mask_deg: Option<f64>,
    chunk: usize,
    threads: Option<usize>,
) -> PyResult<()> {
    let rx_pos: Vec<[f64; 3]> = rows("receivers", &receivers)?;
    let geo: Vec<[f64; 2]> = rows("geodetic", &geodetic)?;
    let mats: Vec<[f64; 9]> = rows("c2t", &c2t)?;
    let em: Vec<[f64; 3]> = rows("emission", &emission)?;
    let m = rx_pos.len();
    if geo.len() != m || mats.len() != m {
        return Err(PyValueError::new_err(format!(
            "receivers, geodetic, c2t: {m}, {} and {} rows, expected one per receiver",
            geo.len(),
            mats.len()
        )));
    }
    if (m == 0 && !em.is_empty()) || (m > 0 && !em.len().is_multiple_of(m)) {
        return Err(PyValueError::new_err(format!("emission: {} rows, not a multiple of {m} receivers", em.len())));
    }
    let n = em.len().checked_div(m).unwrap_or(0);
    let rxs: Vec<Receiver> = (0..m)
        .map(|i| {
            let c = mats[i];
            Receiver::new(rx_pos[i], geo[i][0], geo[i][1], [[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]])
        })
        .collect();
    let (mut el, mut az, mut cl, mut vi, mut st) = (
        rw("elevation", &elevation)?,
        rw("azimuth", &azimuth)?,
        rw("clears", &clears)?,
        rw("visible", &visible)?,
        rw("status", &status)?,
    );
    let cols = Cols {
        f64s: vec![slice_mut("elevation", &mut el)?, slice_mut("azimuth", &mut az)?],
        i8s: vec![slice_mut("status", &mut st)?],
        bools: vec![slice_mut("clears", &mut cl)?, slice_mut("visible", &mut vi)?],
        ..Default::default()
    };
    let widths = Widths { f64s: vec![1, 1], i8s: vec![1], bools: vec![1, 1], ..Default::default() };
    let of_pair = |k: usize| sight(&rxs[k / n], em[k], mask_deg);
    fill(py, threads, m * n, chunk.saturating_mul(n.max(1)), cols, &widths, of_pair, |s, r, j| {
        r.f64(0, j, s.elevation_deg);
        r.f64(1, j, s.azimuth_deg);
        r.i8(0, j, [s.status.code()]);
        r.bools(0, j, [s.clears]);
        r.bools(1, j, [s.visible]);
    })
}

/// `(a, b, tol)`: the WGS84 semi-axes and the receiver neighbourhood the
/// occultation test ignores, metres.
#[pyfunction]
fn visibility_constants() -> (f64, f64, f64) {
    (WGS84_A_M, WGS84_B_M, RECEIVER_TOL_M)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(visibility_kernel, m)?)?;
    m.add_function(wrap_pyfunction!(visibility_constants, m)?)?;
    m.add_function(wrap_pyfunction!(elevation_screen_kernel, m)?)?;
    m.add_function(wrap_pyfunction!(visible_kernel, m)?)?;
    Ok(())
}
