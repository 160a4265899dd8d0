//! Bindings of the positioning kernels (`crate::position`). Arrays cross as
//! flat double-double columns (M, 2) that Python reshapes: events and
//! proper times (N * 4, 2), roots (N * 8, 2); statuses int8. Results are
//! written into output arrays that Python preallocates (C-contiguous views
//! of the whole result), so no per-user result is collected on the way.

use super::light::{rust_light, ShapiroLight};
use super::worldlines::{dd_rows, WorldLines};
use crate::dd::DD;
use crate::position::batch::{
    emission_events, emission_positions, fix_from, fix_on, u_error_on, with_threads, Fix, Lights, UError,
};
use crate::position::dop::{dop_from, dop_from_events, Dop};
use crate::position::fill::{par_fill, par_fill_batched, Cols, Rows, Widths};
use crate::position::jacobian::geometry;
use crate::position::lanes::{emission_times_of, fixes, u_errors as lanes_u_errors, GROUP};
use crate::position::least_squares::locate_lsq_from;
use crate::position::select::{select_on, Rule, MAX_VISIBLE};
use crate::position::status::Status;
use crate::position::tx::RootRule;
use crate::position::xt::{emission_time_on, Emission};
use crate::spacetime::Vec4;
use crate::worldline::WorldLine;
use numpy::{
    PyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;

pub(super) fn quads<'a, T, const K: usize>(name: &str, flat: &'a [T]) -> PyResult<&'a [[T; K]]> {
    match flat.as_chunks::<K>() {
        (groups, []) => Ok(groups),
        _ => Err(PyValueError::new_err(format!("{name}: expected a multiple of {K} rows, got {}", flat.len()))),
    }
}

fn four_lines(name: &str, wl: &WorldLines) -> PyResult<Vec<Arc<dyn WorldLine>>> {
    if wl.lines.len() != 4 {
        return Err(PyValueError::new_err(format!(
            "{name}: location needs exactly 4 world lines, got {}",
            wl.lines.len()
        )));
    }
    Ok(wl.lines.clone())
}

/// `par_fill` over n elements with the GIL released, in a pool of
/// `threads` threads (None: rayon's global pool); a pool that cannot be
/// built or a column of the wrong length is a ValueError.
#[allow(clippy::too_many_arguments)] // par_fill's six inputs plus the GIL token and the pool size
pub(super) fn fill<T, C, W>(
    py: Python<'_>,
    threads: Option<usize>,
    n: usize,
    chunk: usize,
    cols: Cols<'_>,
    widths: &Widths,
    compute: C,
    write: W,
) -> PyResult<()>
where
    C: Fn(usize) -> T + Sync + Send,
    W: Fn(&T, &mut Rows<'_>, usize) + Sync + Send,
{
    py.allow_threads(|| with_threads(threads, || par_fill(n, chunk, cols, widths, compute, write)))
        .map_err(|e| PyValueError::new_err(format!("threads: cannot build a pool: {e}")))?
        .map_err(PyValueError::new_err)
}

/// `fill` for the kernels that compute consecutive elements together
/// (`par_fill_batched`): sizes = (elements, chunk, batch), out = the
/// columns and their widths.
pub(super) fn fill_batched<T, C, W>(
    py: Python<'_>,
    threads: Option<usize>,
    sizes: (usize, usize, usize),
    out: (Cols<'_>, &Widths),
    compute: C,
    write: W,
) -> PyResult<()>
where
    C: Fn(std::ops::Range<usize>, &mut Vec<T>) + Sync + Send,
    W: Fn(&T, &mut Rows<'_>, usize) + Sync + Send,
{
    let pool = |e: String| PyValueError::new_err(format!("threads: cannot build a pool: {e}"));
    let run = || par_fill_batched(sizes, out, compute, write);
    py.allow_threads(|| with_threads(threads, run)).map_err(pool)?.map_err(PyValueError::new_err)
}

/// A U-error element to overwrite (a failed XT).
fn u_error_placeholder() -> UError {
    let ems = [Emission::skipped(Status::NotFinite); 4];
    crate::position::batch::u_error_from(&[crate::dd::DD::NAN; 4], &ems, |_| {
        fix_from(Err(Status::NotFinite), &RootRule::Orientation(0))
    })
}

/// The world lines of an all-in-view kernel: at least 4.
pub(super) fn all_in_view_lines(name: &str, wl: &WorldLines) -> PyResult<Vec<Arc<dyn WorldLine>>> {
    if wl.lines.len() < 4 {
        return Err(PyValueError::new_err(format!(
            "{name}: all-in-view location needs at least 4 world lines, got {}",
            wl.lines.len()
        )));
    }
    Ok(wl.lines.clone())
}

/// Proper times (M*N, 2) of M users and N satellites, user-major.
fn user_taus<'a>(name: &str, flat: &'a [DD], k: usize) -> PyResult<UserTaus<'a>> {
    if !flat.len().is_multiple_of(k) {
        return Err(PyValueError::new_err(format!(
            "{name}: expected a multiple of {k} rows (one per world line), got {}",
            flat.len()
        )));
    }
    Ok(UserTaus { flat, k })
}

/// Users' proper times, k per user, user-major: `taus[i]` is user i's
/// (slices of the input, not one allocation per user).
struct UserTaus<'a> {
    flat: &'a [DD],
    k: usize,
}

impl UserTaus<'_> {
    fn len(&self) -> usize {
        self.flat.len() / self.k
    }

    /// Each user's proper times, in user order.
    fn iter(&self) -> std::slice::ChunksExact<'_, DD> {
        self.flat.chunks_exact(self.k)
    }
}

impl std::ops::Index<usize> for UserTaus<'_> {
    type Output = [DD];
    fn index(&self, i: usize) -> &[DD] {
        &self.flat[i * self.k..(i + 1) * self.k]
    }
}

/// The per-user satellite mask (M*N,) bool of the all-in-view kernels, checked.
fn user_mask<'a>(mask: Option<&'a PyReadonlyArray1<'_, bool>>, n: usize, k: usize) -> PyResult<Option<&'a [bool]>> {
    let Some(m) = mask else { return Ok(None) };
    let s = m.as_slice().map_err(|_| PyValueError::new_err("mask: expected a C-contiguous array"))?;
    if s.len() != n * k {
        return Err(PyValueError::new_err(format!(
            "mask: expected {n} users x {k} satellites = {} flags, got {}",
            n * k,
            s.len()
        )));
    }
    Ok(Some(s))
}

/// The lines and proper times a user's mask keeps, in line order.
fn masked<'l>(lines: &[&'l dyn WorldLine], tau: &[DD], use_: &[bool]) -> (Vec<&'l dyn WorldLine>, Vec<DD>) {
    lines.iter().zip(tau).zip(use_).filter(|(_, &u)| u).map(|((&l, &t), _)| (l, t)).unzip()
}

pub(super) fn refs(lines: &[Arc<dyn WorldLine>]) -> Vec<&dyn WorldLine> {
    lines.iter().map(|l| l.as_ref()).collect()
}

pub(super) type Out1<'py, T> = Bound<'py, PyArray1<T>>;
pub(super) type Out2<'py> = Bound<'py, PyArray2<f64>>;

/// A writeable borrow of an output array; ValueError when the array is
/// read-only or already borrowed (the same array given twice, or an output
/// that is also an input).
pub(super) fn rw<'py, T: numpy::Element, D: numpy::ndarray::Dimension>(
    name: &str,
    a: &Bound<'py, PyArray<T, D>>,
) -> PyResult<PyReadwriteArray<'py, T, D>> {
    a.try_readwrite().map_err(|e| {
        PyValueError::new_err(format!("{name}: cannot write into this array ({e}); pass a separate, writeable output"))
    })
}

/// The contiguous memory of an output array (a C-contiguous view).
pub(super) fn slice_mut<'a, T: numpy::Element, D: numpy::ndarray::Dimension>(
    name: &str,
    a: &'a mut PyReadwriteArray<'_, T, D>,
) -> PyResult<&'a mut [T]> {
    a.as_slice_mut().map_err(|_| PyValueError::new_err(format!("{name}: the output array must be C-contiguous")))
}

/// XT: emission proper times of every event for every world line, written
/// into tau (N*k, 2), status (N*k,) int8 and evals (N*k,) uint8; with
/// `points` (N*k, 4) f64, also the emission events X_A(tau^A) rounded to
/// float64 (hi + lo): XT's last evaluated iterate carried to tau by one
/// first-order step (`Emission::last`), within ~1e-15 relative of the
/// double-double evaluation at tau (for float64 uses such as visibility);
/// NaN where the solve failed. `only` (N*k,) bool: solve just the marked
/// pairs; the others are not solved (status TOO_FEW_IN_VIEW: screened out
/// as not in view, NaN, 0 evaluations). The solved ones have the bits of
/// a call without `only`. `light`: Shapiro light (None: Minkowski).
#[pyfunction]
#[pyo3(signature = (events, lines, tau, status, evals, chunk=64, threads=None, points=None, only=None, light=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature (pinned API)
fn xt_emission(
    py: Python<'_>,
    events: PyReadonlyArray2<'_, f64>,
    lines: &WorldLines,
    tau: Out2<'_>,
    status: Out1<'_, i8>,
    evals: Out1<'_, u8>,
    chunk: usize,
    threads: Option<usize>,
    points: Option<Out2<'_>>,
    only: Option<PyReadonlyArray1<'_, bool>>,
    light: Option<Bound<'_, ShapiroLight>>,
) -> PyResult<()> {
    let light = rust_light(light.as_ref());
    let ev_rows = dd_rows("events", &events)?;
    let ev: &[Vec4] = quads("events", &ev_rows)?;
    let only = user_mask(only.as_ref(), ev.len(), lines.lines.len()).map_err(|_| {
        PyValueError::new_err(format!("only: expected {} C-contiguous bool flags", ev.len() * lines.lines.len()))
    })?;
    let (mut tau, mut status, mut evals) = (rw("tau", &tau)?, rw("status", &status)?, rw("evals", &evals)?);
    let mut points = points.as_ref().map(|p| rw("points", p)).transpose()?;
    let ls = lines.lines.clone();
    let k = ls.len();
    let mut f64s = vec![slice_mut("tau", &mut tau)?];
    let mut f64_widths = vec![2];
    let with_points = points.is_some();
    if let Some(p) = points.as_mut() {
        f64s.push(slice_mut("points", p)?);
        f64_widths.push(4);
    }
    let cols = Cols {
        f64s,
        i8s: vec![slice_mut("status", &mut status)?],
        u8s: vec![slice_mut("evals", &mut evals)?],
        bools: vec![],
        i32s: vec![],
    };
    // one element per (event, line) pair, event-major
    let widths = Widths { f64s: f64_widths, i8s: vec![1], u8s: vec![1], bools: vec![], i32s: vec![] };
    let lr = refs(&ls);
    fill_batched(
        py,
        threads,
        (ev.len() * k, chunk.saturating_mul(k), GROUP * k),
        (cols, &widths),
        // a batch is GROUP users x k lines (event-major): each line's
        // events go through XT together, in SIMD lanes where they can
        |range, out: &mut Vec<XtRow>| {
            let users = range.start / k..range.end / k;
            out.resize(range.len(), XtRow::SKIPPED);
            if let Some(l) = &light {
                // Shapiro light: one scalar solve per (event, line) pair
                for (j, i) in range.clone().enumerate() {
                    if only.is_none_or(|o| o[i]) {
                        out[j] = XtRow::of(&emission_time_on(lr[i % k], &ev[i / k], l), with_points);
                    }
                }
                return;
            }
            for (a, line) in lr.iter().enumerate() {
                let wanted = |u: usize| only.is_none_or(|o| o[u * k + a]);
                emission_times_of(*line, users.clone(), ev, wanted, |u, e| {
                    out[(u - users.start) * k + a] = XtRow::of(e, with_points);
                });
            }
        },
        |e, r, j| {
            r.dd(0, j, [e.tau]);
            r.i8(0, j, [e.status.code()]);
            r.u8(0, j, [e.evals]);
            if with_points {
                r.f64s(1, j, e.point);
            }
        },
    )
}

/// One (event, line) element of `xt_emission` as it is written: a third
/// of an `Emission`'s size, so that the skipped pairs (satellites below
/// the pre-screen, most of them with 48 candidates) cost little.
#[derive(Clone, Copy)]
struct XtRow {
    tau: DD,
    status: Status,
    evals: u8,
    /// The emission point (float64; NaN unless solved, or not asked for).
    point: [f64; 4],
}

impl XtRow {
    const SKIPPED: XtRow = XtRow { tau: DD::NAN, status: Status::TooFewInView, evals: 0, point: [f64::NAN; 4] };

    fn of(e: &Emission, with_point: bool) -> XtRow {
        let point = e.point().filter(|_| with_point).unwrap_or([f64::NAN; 4]);
        XtRow { tau: e.tau, status: e.status, evals: e.evals, point }
    }
}

/// Output arrays of TX: chosen (N*4, 2), roots (N*8, 2), admissible (N*2,),
/// chi_class (N,), status (N,).
type FixOut<'py> = (Out2<'py>, Out2<'py>, Out1<'py, bool>, Out1<'py, i8>, Out1<'py, i8>);
type FixRw<'py> = (
    PyReadwriteArray<'py, f64, numpy::Ix2>,
    PyReadwriteArray<'py, f64, numpy::Ix2>,
    PyReadwriteArray<'py, bool, numpy::Ix1>,
    PyReadwriteArray<'py, i8, numpy::Ix1>,
    PyReadwriteArray<'py, i8, numpy::Ix1>,
);

fn fix_rw<'py>(out: &FixOut<'py>) -> PyResult<FixRw<'py>> {
    Ok((
        rw("chosen", &out.0)?,
        rw("roots", &out.1)?,
        rw("admissible", &out.2)?,
        rw("chi_class", &out.3)?,
        rw("status", &out.4)?,
    ))
}

/// The TX columns (f64: chosen, roots; i8: chi_class, status; bool:
/// admissible), after `extra_f64` f64 columns of the caller's.
fn fix_cols<'a>(out: &'a mut FixRw<'_>, mut extra_f64: Vec<&'a mut [f64]>) -> PyResult<Cols<'a>> {
    let (chosen, roots, adm, chi, st) = out;
    extra_f64.push(slice_mut("chosen", chosen)?);
    extra_f64.push(slice_mut("roots", roots)?);
    Ok(Cols {
        f64s: extra_f64,
        i8s: vec![slice_mut("chi_class", chi)?, slice_mut("status", st)?],
        u8s: vec![],
        bools: vec![slice_mut("admissible", adm)?],
        i32s: vec![],
    })
}

fn fix_widths(mut extra_f64: Vec<usize>) -> Widths {
    extra_f64.extend([8, 16]);
    Widths { f64s: extra_f64, i8s: vec![1, 1], u8s: vec![], bools: vec![2], i32s: vec![] }
}

/// Writes one Fix into the TX columns, f64 columns from `c0` on.
#[inline]
fn put_fix(f: &Fix, r: &mut Rows<'_>, j: usize, c0: usize) {
    r.dd(c0, j, f.event);
    r.dd(c0 + 1, j, f.location.roots.into_iter().flatten());
    r.i8(0, j, [f.location.chi_class]);
    r.i8(1, j, [f.status.code()]);
    r.bools(0, j, f.location.admissible);
}

/// The per-user root rule from the optional orientation or reference arrays.
fn rules(
    n: usize,
    orientation: Option<PyReadonlyArray1<'_, i8>>,
    reference: Option<PyReadonlyArray2<'_, f64>>,
) -> PyResult<impl Fn(usize) -> RootRule + Sync + Send> {
    let orient: Option<Vec<i8>> = orientation.map(|o| o.as_array().to_vec());
    let refs_ev: Option<Vec<Vec4>> = match reference {
        Some(r) => Some(quads::<DD, 4>("reference", &dd_rows("reference", &r)?)?.to_vec()),
        None => None,
    };
    if orient.as_ref().is_some_and(|o| o.len() != n) || refs_ev.as_ref().is_some_and(|r| r.len() != n) {
        return Err(PyValueError::new_err(format!("orientation/reference: expected {n} rows, one per user")));
    }
    Ok(move |i: usize| match (&refs_ev, &orient) {
        (Some(r), _) => RootRule::Nearest(r[i]),
        (None, Some(o)) => RootRule::Orientation(o[i]),
        (None, None) => RootRule::Orientation(0),
    })
}

/// TX: events from four proper times each. tau (N*4, 2); orientation (N,)
/// int8 in {-1, 0, 1} or reference events (N*4, 2) select the root; the
/// result is written into `out` (see `FixOut`). `light`: Shapiro light,
/// the CFM10 roots corrected by Newton (None: Minkowski, the closed roots).
#[pyfunction]
#[pyo3(signature = (tau, lines, out, orientation=None, reference=None, chunk=64, threads=None, light=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature (pinned API)
fn tx_locate(
    py: Python<'_>,
    tau: PyReadonlyArray2<'_, f64>,
    lines: &WorldLines,
    out: FixOut<'_>,
    orientation: Option<PyReadonlyArray1<'_, i8>>,
    reference: Option<PyReadonlyArray2<'_, f64>>,
    chunk: usize,
    threads: Option<usize>,
    light: Option<Bound<'_, ShapiroLight>>,
) -> PyResult<()> {
    let light = rust_light(light.as_ref());
    let tau_rows = dd_rows("tau", &tau)?;
    let taus: &[[DD; 4]] = quads("tau", &tau_rows)?;
    let n = taus.len();
    let ls = four_lines("lines", lines)?;
    let rule = rules(n, orientation, reference)?;
    let lr = refs(&ls);
    if let Some(l) = light.as_ref() {
        return fill_fixes(py, threads, n, chunk, &out, |i| {
            fix_on(emission_positions(&lr, &taus[i]), &rule(i), Some(l))
        });
    }
    let mut out = fix_rw(&out)?;
    let cols = fix_cols(&mut out, vec![])?;
    let widths = fix_widths(vec![]);
    fill_batched(
        py,
        threads,
        (n, chunk, GROUP),
        (cols, &widths),
        |range, out: &mut Vec<Fix>| {
            let start = range.start;
            let placeholder = fix_from(Err(Status::NotFinite), &RootRule::Orientation(0));
            out.resize(range.len(), placeholder);
            fixes(&lr, &taus[range], &|j| rule(start + j), out);
        },
        |f, r, j| put_fix(f, r, j, 0),
    )
}

/// One TX `Fix` per element, written into `out` (see `FixOut`).
fn fill_fixes(
    py: Python<'_>,
    threads: Option<usize>,
    n: usize,
    chunk: usize,
    out: &FixOut<'_>,
    compute: impl Fn(usize) -> Fix + Sync + Send,
) -> PyResult<()> {
    let mut out = fix_rw(out)?;
    let cols = fix_cols(&mut out, vec![])?;
    let widths = fix_widths(vec![]);
    fill(py, threads, n, chunk, cols, &widths, compute, |f, r, j| put_fix(f, r, j, 0))
}

/// TX from the four emission events themselves: g (N*16, 2) as (N, 4, 4, 2)
/// rows (t, x, y, z) per satellite; rules, `out` and `light` as in `tx_locate`.
#[pyfunction]
#[pyo3(signature = (g, out, orientation=None, reference=None, chunk=64, threads=None, light=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature
fn tx_from_events(
    py: Python<'_>,
    g: PyReadonlyArray2<'_, f64>,
    out: FixOut<'_>,
    orientation: Option<PyReadonlyArray1<'_, i8>>,
    reference: Option<PyReadonlyArray2<'_, f64>>,
    chunk: usize,
    threads: Option<usize>,
    light: Option<Bound<'_, ShapiroLight>>,
) -> PyResult<()> {
    let light = rust_light(light.as_ref());
    let flat = dd_rows("g", &g)?;
    let ev: &[Vec4] = quads("g", &flat)?;
    let groups: &[[Vec4; 4]] = quads("g", ev)?;
    let n = groups.len();
    let rule = rules(n, orientation, reference)?;
    fill_fixes(py, threads, n, chunk, &out, |i| fix_on(Ok(groups[i]), &rule(i), light.as_ref()))
}

/// J = det(d tau^A / d x^alpha) and V_T at events (N*4, 2) with their four
/// proper times tau (N*4, 2), written into J (N,), V_T (N,), status (N,).
#[pyfunction]
#[pyo3(signature = (events, tau, lines, jacobian, vt, status, chunk=64, threads=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature (pinned API)
fn emission_geometry(
    py: Python<'_>,
    events: PyReadonlyArray2<'_, f64>,
    tau: PyReadonlyArray2<'_, f64>,
    lines: &WorldLines,
    jacobian: Out1<'_, f64>,
    vt: Out1<'_, f64>,
    status: Out1<'_, i8>,
    chunk: usize,
    threads: Option<usize>,
) -> PyResult<()> {
    let ev_rows = dd_rows("events", &events)?;
    let ev: &[Vec4] = quads("events", &ev_rows)?;
    let tau_rows = dd_rows("tau", &tau)?;
    let taus: &[[DD; 4]] = quads("tau", &tau_rows)?;
    let (mut jacobian, mut vt, mut status) = (rw("jacobian", &jacobian)?, rw("vt", &vt)?, rw("status", &status)?);
    if ev.len() != taus.len() {
        return Err(PyValueError::new_err(format!("events and tau: {} and {} users", ev.len(), taus.len())));
    }
    let ls = four_lines("lines", lines)?;
    let cols = Cols {
        f64s: vec![slice_mut("jacobian", &mut jacobian)?, slice_mut("vt", &mut vt)?],
        i8s: vec![slice_mut("status", &mut status)?],
        ..Default::default()
    };
    let widths = Widths { f64s: vec![1, 1], i8s: vec![1], ..Default::default() };
    let lr = refs(&ls);
    fill(
        py,
        threads,
        ev.len(),
        chunk,
        cols,
        &widths,
        |i| emission_events(&lr, &taus[i]).map(|em| geometry(&ev[i], &em)),
        |g, r, j| {
            r.f64(0, j, g.map_or(f64::NAN, |g| g.jacobian));
            r.f64(1, j, g.map_or(f64::NAN, |g| g.vt));
            r.i8(0, j, [g.map_or_else(|s| s, |_| Status::Ok).code()]);
        },
    )
}

/// U-errors: XT on `xt_lines`, TX on `tx_lines`, nearest root to the true
/// event. Written into tau (N*4, 2), `out` (the TX columns, status the
/// U-error status) and delta_d_m, delta_t_m, jacobian_xt, vt_xt (N,) f64.
/// `xt_light`, `tx_light`: the light of XT and of TX (None: Minkowski);
/// Shapiro XT with Minkowski TX on the same lines is the S-error.
#[pyfunction]
#[pyo3(signature = (events, xt_lines, tx_lines, tau, out, delta_d, delta_t, jacobian, vt, chunk=64, threads=None, xt_light=None, tx_light=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature (pinned API)
fn u_errors(
    py: Python<'_>,
    events: PyReadonlyArray2<'_, f64>,
    xt_lines: &WorldLines,
    tx_lines: &WorldLines,
    tau: Out2<'_>,
    out: FixOut<'_>,
    delta_d: Out1<'_, f64>,
    delta_t: Out1<'_, f64>,
    jacobian: Out1<'_, f64>,
    vt: Out1<'_, f64>,
    chunk: usize,
    threads: Option<usize>,
    xt_light: Option<Bound<'_, ShapiroLight>>,
    tx_light: Option<Bound<'_, ShapiroLight>>,
) -> PyResult<()> {
    let (xt_light, tx_light) = (rust_light(xt_light.as_ref()), rust_light(tx_light.as_ref()));
    let ev_rows = dd_rows("events", &events)?;
    let ev: &[Vec4] = quads("events", &ev_rows)?;
    let (mut tau, mut out) = (rw("tau", &tau)?, fix_rw(&out)?);
    let (mut delta_d, mut delta_t) = (rw("delta_d", &delta_d)?, rw("delta_t", &delta_t)?);
    let (mut jacobian, mut vt) = (rw("jacobian", &jacobian)?, rw("vt", &vt)?);
    let xl = four_lines("xt_lines", xt_lines)?;
    let tl = four_lines("tx_lines", tx_lines)?;
    let extra = vec![
        slice_mut("tau", &mut tau)?,
        slice_mut("delta_d", &mut delta_d)?,
        slice_mut("delta_t", &mut delta_t)?,
        slice_mut("jacobian", &mut jacobian)?,
        slice_mut("vt", &mut vt)?,
    ];
    let cols = fix_cols(&mut out, extra)?;
    let widths = fix_widths(vec![8, 1, 1, 1, 1]);
    let (xr, tr) = (refs(&xl), refs(&tl));
    fill_batched(
        py,
        threads,
        (ev.len(), chunk, GROUP),
        (cols, &widths),
        |range, out: &mut Vec<UError>| {
            out.resize(range.len(), u_error_placeholder());
            if xt_light.is_none() && tx_light.is_none() {
                lanes_u_errors(&ev[range], &xr, &tr, out);
            } else {
                let lights = Lights { xt: xt_light.as_ref(), tx: tx_light.as_ref() };
                for (o, e) in out.iter_mut().zip(&ev[range]) {
                    *o = u_error_on(e, &xr, &tr, lights);
                }
            }
        },
        |u, r, j| {
            r.dd(0, j, u.tau);
            r.f64(1, j, u.delta_d.hi);
            r.f64(2, j, u.delta_t.hi);
            r.f64(3, j, u.jacobian_xt);
            r.f64(4, j, u.vt_xt);
            put_fix(&Fix { status: u.status, ..u.fix }, r, j, 5);
        },
    )
}

/// All-in-view least squares: events from N >= 4 proper times each.
/// tau (M*N, 2) user-major with N = len(lines); orientation (M,) or
/// reference (M*4, 2) pick the TX start as in `tx_locate` (they decide only
/// for N = 4; see position::least_squares). Written into event (M*4, 2),
/// residuals (M*N,) f64 metres, status (M,) int8, iterations (M,) uint8.
/// `mask` (M*N,) bool, user-major: each user solves with its own satellites
/// only (those marked, in line order: the bits of a call on just those
/// lines), residuals NaN for the others; None: all.
#[pyfunction]
#[pyo3(signature = (tau, lines, event, residuals, status, iterations, orientation=None, reference=None, chunk=64, threads=None, mask=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature
fn lsq_locate(
    py: Python<'_>,
    tau: PyReadonlyArray2<'_, f64>,
    lines: &WorldLines,
    event: Out2<'_>,
    residuals: Out1<'_, f64>,
    status: Out1<'_, i8>,
    iterations: Out1<'_, u8>,
    orientation: Option<PyReadonlyArray1<'_, i8>>,
    reference: Option<PyReadonlyArray2<'_, f64>>,
    chunk: usize,
    threads: Option<usize>,
    mask: Option<PyReadonlyArray1<'_, bool>>,
) -> PyResult<()> {
    let ls = all_in_view_lines("lines", lines)?;
    let k = ls.len();
    let tau_rows = dd_rows("tau", &tau)?;
    let taus = user_taus("tau", &tau_rows, k)?;
    let n = taus.len();
    let rule = rules(n, orientation, reference)?;
    let mask = user_mask(mask.as_ref(), n, k)?;
    let (mut event, mut residuals) = (rw("event", &event)?, rw("residuals", &residuals)?);
    let (mut status, mut iterations) = (rw("status", &status)?, rw("iterations", &iterations)?);
    let cols = Cols {
        f64s: vec![slice_mut("event", &mut event)?, slice_mut("residuals", &mut residuals)?],
        i8s: vec![slice_mut("status", &mut status)?],
        u8s: vec![slice_mut("iterations", &mut iterations)?],
        bools: vec![],
        i32s: vec![],
    };
    let widths = Widths { f64s: vec![8, k], i8s: vec![1], u8s: vec![1], bools: vec![], i32s: vec![] };
    let lr = refs(&ls);
    fill(
        py,
        threads,
        n,
        chunk,
        cols,
        &widths,
        |i| match mask {
            None => locate_lsq_from(&lr, &taus[i], &rule(i)),
            Some(m) => {
                let use_i = &m[i * k..(i + 1) * k];
                let (sl, st) = masked(&lr, &taus[i], use_i);
                let mut f = locate_lsq_from(&sl, &st, &rule(i));
                let mut res = f.residuals.iter().copied();
                f.residuals =
                    use_i.iter().map(|&u| if u { res.next().unwrap_or(f64::NAN) } else { f64::NAN }).collect();
                f
            }
        },
        |f, r, j| {
            r.dd(0, j, f.event);
            r.f64s(1, j, f.residuals.iter().copied());
            r.i8(0, j, [f.status.code()]);
            r.u8(0, j, [f.iterations]);
        },
    )
}

/// GDOP, PDOP, TDOP (float64, GNSS convention, position::dop) at events
/// (M*4, 2) from their N >= 4 proper times tau (M*N, 2) on `lines`,
/// written into gdop, pdop, tdop (M,) f64 and status (M,) int8; `mask`
/// (M*N,) bool as in `lsq_locate` (each user's own satellites; None: all).
#[pyfunction]
#[pyo3(signature = (events, tau, lines, gdop, pdop, tdop, status, chunk=64, threads=None, mask=None, points=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature
fn emission_dop(
    py: Python<'_>,
    events: PyReadonlyArray2<'_, f64>,
    tau: PyReadonlyArray2<'_, f64>,
    lines: &WorldLines,
    gdop: Out1<'_, f64>,
    pdop: Out1<'_, f64>,
    tdop: Out1<'_, f64>,
    status: Out1<'_, i8>,
    chunk: usize,
    threads: Option<usize>,
    mask: Option<PyReadonlyArray1<'_, bool>>,
    points: Option<PyReadonlyArray2<'_, f64>>,
) -> PyResult<()> {
    let ls = all_in_view_lines("lines", lines)?;
    let k = ls.len();
    let ev_rows = dd_rows("events", &events)?;
    let ev: &[Vec4] = quads("events", &ev_rows)?;
    let pts = match points.as_ref() {
        None => None,
        Some(p) => {
            let flat = p.as_slice().map_err(|_| PyValueError::new_err("points: expected a C-contiguous array"))?;
            if p.shape()[1] != 4 || flat.len() != ev.len() * k * 4 {
                return Err(PyValueError::new_err(format!(
                    "points: expected ({} x {k}, 4) values, got {:?}",
                    ev.len(),
                    p.shape()
                )));
            }
            Some(flat)
        }
    };
    let tau_rows = dd_rows("tau", &tau)?;
    let taus = user_taus("tau", &tau_rows, k)?;
    if ev.len() != taus.len() {
        return Err(PyValueError::new_err(format!("events and tau: {} and {} users", ev.len(), taus.len())));
    }
    let mask = user_mask(mask.as_ref(), ev.len(), k)?;
    let (mut gdop, mut pdop, mut tdop) = (rw("gdop", &gdop)?, rw("pdop", &pdop)?, rw("tdop", &tdop)?);
    let mut status = rw("status", &status)?;
    let cols = Cols {
        f64s: vec![slice_mut("gdop", &mut gdop)?, slice_mut("pdop", &mut pdop)?, slice_mut("tdop", &mut tdop)?],
        i8s: vec![slice_mut("status", &mut status)?],
        ..Default::default()
    };
    let widths = Widths { f64s: vec![1, 1, 1], i8s: vec![1], ..Default::default() };
    let lr = refs(&ls);
    fill(
        py,
        threads,
        ev.len(),
        chunk,
        cols,
        &widths,
        |i| match (pts, mask) {
            (Some(p), _) => {
                // the given emission events of the user's satellites, read in place
                let g = (0..k)
                    .filter(move |&a| mask.is_none_or(|u| u[i * k + a]))
                    .map(move |a| std::array::from_fn(|c| DD::from_f64(p[(i * k + a) * 4 + c])));
                dop_from_events(&ev[i], g)
            }
            (None, None) => dop_from(&ev[i], &lr, &taus[i]),
            (None, Some(m)) => {
                let (sl, st) = masked(&lr, &taus[i], &m[i * k..(i + 1) * k]);
                dop_from(&ev[i], &sl, &st)
            }
        },
        |d, r, j| {
            let v = d.unwrap_or(Dop::NAN);
            r.f64(0, j, v.gdop);
            r.f64(1, j, v.pdop);
            r.f64(2, j, v.tdop);
            r.i8(0, j, [d.map_or_else(|s| s, |_| Status::Ok).code()]);
        },
    )
}

/// Best-tuple selection (position::select): per user m of M, the 4-tuple of
/// the N satellites (N = len(xt_lines) = len(tx_lines), same order) that
/// `rule` prefers among those in view with a usable tau, and its U-error.
/// events (M*4, 2); tau (M*N, 2) XT proper times on xt_lines, user-major
/// (NaN: unusable); visible (M*N,) bool. Written into chosen (M*4,) int32
/// (-1 when none), n_visible (M,) uint8, event (M*4, 2), jacobian, vt, gdop,
/// delta_d, delta_t (M,) f64 (metres) and status (M,) int8. More than
/// MAX_VISIBLE visible satellites with a finite tau for one user is a
/// ValueError (bounded work: C(64, 4) = 635376 tuples). `light`: the TX
/// light (None: Minkowski).
#[pyfunction]
#[pyo3(signature = (events, tau, visible, xt_lines, tx_lines, rule, chosen, n_visible, event, jacobian, vt, gdop, delta_d, delta_t, status, chunk=64, threads=None, light=None))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature
fn select_tuples(
    py: Python<'_>,
    events: PyReadonlyArray2<'_, f64>,
    tau: PyReadonlyArray2<'_, f64>,
    visible: PyReadonlyArray1<'_, bool>,
    xt_lines: &WorldLines,
    tx_lines: &WorldLines,
    rule: &str,
    chosen: Out1<'_, i32>,
    n_visible: Out1<'_, u8>,
    event: Out2<'_>,
    jacobian: Out1<'_, f64>,
    vt: Out1<'_, f64>,
    gdop: Out1<'_, f64>,
    delta_d: Out1<'_, f64>,
    delta_t: Out1<'_, f64>,
    status: Out1<'_, i8>,
    chunk: usize,
    threads: Option<usize>,
    light: Option<Bound<'_, ShapiroLight>>,
) -> PyResult<()> {
    let light = rust_light(light.as_ref());
    let rule = Rule::parse(rule)
        .ok_or_else(|| PyValueError::new_err(format!("rule: expected one of {:?}, got {rule:?}", Rule::NAMES)))?;
    let (xl, tl) = (xt_lines.lines.clone(), tx_lines.lines.clone());
    let k = xl.len();
    if k == 0 || tl.len() != k {
        return Err(PyValueError::new_err(format!(
            "tx_lines: expected as many world lines as xt_lines ({k} >= 1), got {}",
            tl.len()
        )));
    }
    let ev_rows = dd_rows("events", &events)?;
    let ev: &[Vec4] = quads("events", &ev_rows)?;
    let tau_rows = dd_rows("tau", &tau)?;
    let taus = user_taus("tau", &tau_rows, k)?;
    let vis = visible.as_slice().map_err(|_| PyValueError::new_err("visible: expected a C-contiguous array"))?;
    if taus.len() != ev.len() || vis.len() != ev.len() * k {
        return Err(PyValueError::new_err(format!(
            "events, tau and visible: {} users, {} tau rows and {} visibility flags, expected {} x {k} of both",
            ev.len(),
            taus.len() * k,
            vis.len(),
            ev.len()
        )));
    }
    for (m, t) in taus.iter().enumerate() {
        let v = t.iter().zip(&vis[m * k..(m + 1) * k]).filter(|(t, &s)| s && t.is_finite()).count();
        if v > MAX_VISIBLE {
            return Err(PyValueError::new_err(format!(
                "visible: user {m} has {v} satellites in view with a finite tau; at most {MAX_VISIBLE} are supported"
            )));
        }
    }
    let (mut chosen, mut n_visible, mut event) =
        (rw("chosen", &chosen)?, rw("n_visible", &n_visible)?, rw("event", &event)?);
    let (mut jacobian, mut vt, mut gdop) = (rw("jacobian", &jacobian)?, rw("vt", &vt)?, rw("gdop", &gdop)?);
    let (mut delta_d, mut delta_t, mut status) =
        (rw("delta_d", &delta_d)?, rw("delta_t", &delta_t)?, rw("status", &status)?);
    let cols = Cols {
        f64s: vec![
            slice_mut("event", &mut event)?,
            slice_mut("jacobian", &mut jacobian)?,
            slice_mut("vt", &mut vt)?,
            slice_mut("gdop", &mut gdop)?,
            slice_mut("delta_d", &mut delta_d)?,
            slice_mut("delta_t", &mut delta_t)?,
        ],
        i8s: vec![slice_mut("status", &mut status)?],
        u8s: vec![slice_mut("n_visible", &mut n_visible)?],
        bools: vec![],
        i32s: vec![slice_mut("chosen", &mut chosen)?],
    };
    let widths = Widths { f64s: vec![8, 1, 1, 1, 1, 1], i8s: vec![1], u8s: vec![1], bools: vec![], i32s: vec![4] };
    let (xr, tr) = (refs(&xl), refs(&tl));
    fill(
        py,
        threads,
        ev.len(),
        chunk,
        cols,
        &widths,
        |i| select_on(&ev[i], &taus[i], &vis[i * k..(i + 1) * k], &xr, &tr, rule, light.as_ref()),
        |s, r, j| {
            r.dd(0, j, s.event);
            r.f64(1, j, s.jacobian);
            r.f64(2, j, s.vt);
            r.f64(3, j, s.gdop);
            r.f64(4, j, s.delta_d);
            r.f64(5, j, s.delta_t);
            r.i8(0, j, [s.status.code()]);
            r.u8(0, j, [s.n_visible]);
            r.i32(0, j, s.chosen);
        },
    )
}

/// (name, code) of every positioning status, from the Rust definition.
#[pyfunction]
fn position_status_codes() -> Vec<(&'static str, i8)> {
    Status::ALL.iter().map(|s| (s.name(), s.code())).collect()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(xt_emission, m)?)?;
    m.add_function(wrap_pyfunction!(tx_locate, m)?)?;
    m.add_function(wrap_pyfunction!(tx_from_events, m)?)?;
    m.add_function(wrap_pyfunction!(emission_geometry, m)?)?;
    m.add_function(wrap_pyfunction!(u_errors, m)?)?;
    m.add_function(wrap_pyfunction!(lsq_locate, m)?)?;
    m.add_function(wrap_pyfunction!(emission_dop, m)?)?;
    m.add_function(wrap_pyfunction!(select_tuples, m)?)?;
    m.add_function(wrap_pyfunction!(position_status_codes, m)?)?;
    Ok(())
}
