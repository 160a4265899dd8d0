//! `rps_rs._core.WorldLines`: an ordered set of satellite world lines that
//! Python hands to the positioning kernels. Nominal circles are built here;
//! integrated (perturbed) world lines are added by their own binding module
//! through `WorldLines::from_lines`.

use crate::constants::{deg, R_EARTH_M};
use crate::dd::DD;
use crate::worldline::nominal::{CircularOrbit, Constellation, NominalWorldLine};
use crate::worldline::{state, EvalError, WorldLine};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::sync::Arc;

/// Status codes of world-line evaluation (also used by the batch kernels).
pub const STATUS_OK: i8 = 0;
pub const STATUS_OUTSIDE_SPAN: i8 = 3;
pub const STATUS_NOT_FINITE: i8 = 4;

pub fn eval_status(e: EvalError) -> i8 {
    match e {
        EvalError::OutsideSpan => STATUS_OUTSIDE_SPAN,
        EvalError::NotFinite => STATUS_NOT_FINITE,
    }
}

pub type SharedLine = Arc<dyn WorldLine>;

/// `WorldLines.__reduce__`'s result: the rebuilding function and its arguments (labels, state bytes).
type Reduced<'py> = (Bound<'py, PyAny>, (Vec<String>, Bound<'py, PyBytes>));

/// `WorldLines.evaluate`'s result: X (N, 4, 2), U (N, 4, 2) and status (N,).
type Evaluated<'py> = (Bound<'py, PyArray3<f64>>, Bound<'py, PyArray3<f64>>, Bound<'py, PyArray1<i8>>);

/// An ordered set of satellite world lines X_A(tau), U_A(tau) in double-double.
///
/// Made by `WorldLines.nominal` or `WorldLines.circular` (circular
/// Schwarzschild orbits, unbounded proper-time span) or by
/// `rps_rs.perturbed_worldlines` (perturbed geodesics, finite span). The
/// positioning functions (`rps_rs.emission_coordinates`, `rps_rs.locate`,
/// `rps_rs.u_errors`) take one as their `lines`; `len(lines)` is the number
/// of satellites and `lines.labels` names them. Immutable and shareable
/// between threads.
#[pyclass(module = "rps_rs._core", frozen)]
pub struct WorldLines {
    pub lines: Vec<SharedLine>,
    pub labels: Vec<String>,
}

impl WorldLines {
    pub fn from_lines(lines: Vec<SharedLine>, labels: Vec<String>) -> WorldLines {
        WorldLines { lines, labels }
    }

    /// `index` is signed so that a negative one is a ValueError naming the
    /// range, not an OverflowError from the integer conversion.
    fn line(&self, index: i64) -> PyResult<&SharedLine> {
        usize::try_from(index).ok().and_then(|i| self.lines.get(i)).ok_or_else(|| {
            PyValueError::new_err(format!(
                "world line index {index} out of range: valid 0..{}",
                self.lines.len().saturating_sub(1)
            ))
        })
    }
}

/// A satellite orbit radius must be finite and above the Earth's surface.
fn check_radius(r: f64) -> PyResult<DD> {
    if r.is_finite() && r > R_EARTH_M {
        Ok(DD::from_f64(r))
    } else {
        Err(PyValueError::new_err(format!("orbit radius {r} m invalid: valid finite radius > R_earth = {R_EARTH_M} m")))
    }
}

/// An orbit angle (degrees) must be finite.
fn check_angle(name: &str, a: f64) -> PyResult<DD> {
    if a.is_finite() {
        Ok(deg(a))
    } else {
        Err(PyValueError::new_err(format!("{name} = {a} invalid: valid any finite angle in degrees")))
    }
}

fn parse_constellation(name: &str) -> PyResult<Constellation> {
    match name {
        "galileo" => Ok(Constellation::Galileo),
        "gps" => Ok(Constellation::Gps),
        _ => Err(PyValueError::new_err(format!("unknown constellation {name:?}: valid 'galileo' or 'gps'"))),
    }
}

#[pymethods]
impl WorldLines {
    /// Nominal circular world lines of satellites of a Walker constellation.
    ///
    /// Parameters
    /// ----------
    /// constellation : {"galileo", "gps"}
    ///     The paper preset's constellation (Galileo 27 slots, GPS 24).
    /// numbers : sequence of int
    ///     1-based satellite numbers, in the order wanted.
    /// prograde : bool, optional
    ///     Prograde motion instead of the preset's literal (retrograde) formulas.
    /// radius_m : float or None, optional
    ///     Replaces the constellation's orbit radius, metres (finite, above the
    ///     Earth's surface).
    ///
    /// Returns
    /// -------
    /// WorldLines
    ///     Labelled ``"<constellation>-<number>"``.
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     For an unknown constellation, a satellite number outside its range
    ///     or a bad radius.
    #[staticmethod]
    #[pyo3(signature = (constellation, numbers, prograde=false, radius_m=None))]
    fn nominal(constellation: &str, numbers: Vec<i64>, prograde: bool, radius_m: Option<f64>) -> PyResult<WorldLines> {
        let c = parse_constellation(constellation)?;
        let radius = radius_m.map(check_radius).transpose()?;
        let mut lines: Vec<SharedLine> = Vec::new();
        let mut labels = Vec::new();
        for &n in &numbers {
            let orbit = usize::try_from(n).ok().and_then(|k| c.orbit(k, prograde));
            let mut orbit = orbit.ok_or_else(|| {
                PyValueError::new_err(format!(
                    "unknown {constellation} satellite number {n}: valid 1..{}",
                    c.n_satellites()
                ))
            })?;
            if let Some(r) = radius {
                orbit.radius_m = r;
            }
            lines.push(Arc::new(NominalWorldLine::new(orbit)));
            labels.push(format!("{constellation}-{n}"));
        }
        Ok(WorldLines { lines, labels })
    }

    /// Nominal circular world lines of a user-given constellation.
    ///
    /// One entry per satellite in each list; the plane angles Theta, psi and
    /// the phase a0 are those of the paper's Appendix B.
    ///
    /// Parameters
    /// ----------
    /// radius_m : sequence of float
    ///     Orbit radii, metres (finite, above the Earth's surface).
    /// theta_deg, psi_deg, a0_deg : sequence of float
    ///     Plane angles and initial phase, degrees (finite).
    /// prograde : bool, optional
    ///     Prograde motion instead of the preset's literal (retrograde) formulas.
    ///
    /// Returns
    /// -------
    /// WorldLines
    ///     Labelled ``"circular-<i>"``, 1-based.
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     For lists of different lengths or a bad radius or angle.
    #[staticmethod]
    #[pyo3(signature = (radius_m, theta_deg, psi_deg, a0_deg, prograde=false))]
    fn circular(
        radius_m: Vec<f64>,
        theta_deg: Vec<f64>,
        psi_deg: Vec<f64>,
        a0_deg: Vec<f64>,
        prograde: bool,
    ) -> PyResult<WorldLines> {
        let n = radius_m.len();
        if theta_deg.len() != n || psi_deg.len() != n || a0_deg.len() != n {
            return Err(PyValueError::new_err("radius_m, theta_deg, psi_deg and a0_deg must have the same length"));
        }
        let mut lines: Vec<SharedLine> = Vec::new();
        for i in 0..n {
            let orbit = CircularOrbit {
                radius_m: check_radius(radius_m[i])?,
                theta: check_angle("theta_deg", theta_deg[i])?,
                psi: check_angle("psi_deg", psi_deg[i])?,
                a0: check_angle("a0_deg", a0_deg[i])?,
                prograde,
            };
            lines.push(Arc::new(NominalWorldLine::new(orbit)));
        }
        Ok(WorldLines { lines, labels: (1..=n).map(|i| format!("circular-{i}")).collect() })
    }

    /// The world lines of several sets, one after the other.
    ///
    /// Parameters
    /// ----------
    /// sets : sequence of WorldLines
    ///     The sets, in order; their lines are shared, not copied.
    ///
    /// Returns
    /// -------
    /// WorldLines
    ///     ``sum(len(s) for s in sets)`` lines with their labels.
    #[staticmethod]
    fn concat(sets: Vec<PyRef<'_, WorldLines>>) -> WorldLines {
        let mut lines: Vec<SharedLine> = Vec::new();
        let mut labels = Vec::new();
        for s in &sets {
            lines.extend(s.lines.iter().cloned());
            labels.extend(s.labels.iter().cloned());
        }
        WorldLines { lines, labels }
    }

    /// Some of the world lines, in a given order, optionally renamed.
    ///
    /// Parameters
    /// ----------
    /// indices : sequence of int
    ///     Which lines, each in ``0 .. len(self) - 1`` (repeats allowed).
    /// labels : sequence of str or None, optional
    ///     New names, one per index (default: the lines' own).
    ///
    /// Returns
    /// -------
    /// WorldLines
    ///     The selected lines (shared, not copied).
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     For an index out of range or a number of labels other than ``len(indices)``.
    #[pyo3(signature = (indices, labels=None))]
    fn select(&self, indices: Vec<i64>, labels: Option<Vec<String>>) -> PyResult<WorldLines> {
        if let Some(l) = &labels {
            if l.len() != indices.len() {
                return Err(PyValueError::new_err(format!(
                    "{} labels for {} indices: give one label per index",
                    l.len(),
                    indices.len()
                )));
            }
        }
        let mut lines: Vec<SharedLine> = Vec::new();
        let mut own = Vec::new();
        for &i in &indices {
            lines.push(self.line(i)?.clone());
            own.push(self.labels[i as usize].clone());
        }
        Ok(WorldLines { lines, labels: labels.unwrap_or(own) })
    }

    /// Pickling: the labels and the lines' float64 state (see
    /// `worldline::state`), read back by `WorldLines._from_state`. A set read
    /// back evaluates bit for bit like the original, so integrated world lines
    /// can be shipped to other processes instead of integrated again there.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        let (this, py) = (slf.get(), slf.py());
        // encoded without the GIL (a Dask worker pickles a key's ~4 MB for another worker in its event
        // loop while its task thread computes), then written into the bytes object in one pass
        let words = py.allow_threads(|| state::encode(&this.lines)).map_err(PyValueError::new_err)?;
        let bytes = PyBytes::new_with(py, words.len() * 8, |buf| {
            for (b, w) in buf.chunks_exact_mut(8).zip(&words) {
                b.copy_from_slice(&w.to_le_bytes());
            }
            Ok(())
        })?;
        let rebuild = slf.get_type().getattr("_from_state")?;
        Ok((rebuild, (this.labels.clone(), bytes)))
    }

    /// The set `__reduce__` wrote out (labels, state bytes); ValueError for bytes it cannot have written.
    #[staticmethod]
    fn _from_state(py: Python<'_>, labels: Vec<String>, state: &[u8]) -> PyResult<WorldLines> {
        if !state.len().is_multiple_of(8) {
            return Err(PyValueError::new_err(format!(
                "world-line state of {} bytes: not whole float64 words",
                state.len()
            )));
        }
        let words: Vec<f64> = state
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect();
        let lines = py.allow_threads(|| state::decode(&words)).map_err(PyValueError::new_err)?;
        if lines.len() != labels.len() {
            return Err(PyValueError::new_err(format!(
                "world-line state holds {} lines but {} labels",
                lines.len(),
                labels.len()
            )));
        }
        Ok(WorldLines::from_lines(lines, labels))
    }

    /// Builds the lookup tables of every perturbed line now (XT's float64
    /// first guesses and TX's positions, otherwise built on first use), so
    /// that pickling ships them and a process reading the set back does not
    /// build them again (~5 ms per Galileo line over two periods). The
    /// values are those a first use would build; a no-op for tables already
    /// built and for analytic lines. Returns None.
    fn build_tables(&self, py: Python<'_>) {
        py.allow_threads(|| {
            use rayon::prelude::*;
            self.lines.par_iter().for_each(|line| line.build_tables())
        })
    }

    fn __len__(&self) -> usize {
        self.lines.len()
    }

    /// Names of the world lines, in order (for example ``"galileo-2"``).
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.labels.clone()
    }

    /// Proper-time span of one world line.
    ///
    /// Parameters
    /// ----------
    /// index : int
    ///     Which line, ``0 .. len(self) - 1``.
    ///
    /// Returns
    /// -------
    /// tuple
    ///     ``((start_hi, start_lo), (end_hi, end_lo))``, double-double metres
    ///     of proper time; infinite for nominal lines.
    fn span(&self, index: i64) -> PyResult<((f64, f64), (f64, f64))> {
        let (a, b) = self.line(index)?.span();
        Ok(((a.hi, a.lo), (b.hi, b.lo)))
    }

    /// Evaluate one world line at proper times.
    ///
    /// Parameters
    /// ----------
    /// index : int
    ///     Which line, ``0 .. len(self) - 1``.
    /// tau : numpy.ndarray, shape (N, 2)
    ///     Double-double proper times, metres.
    ///
    /// Returns
    /// -------
    /// X, U : numpy.ndarray, shape (N, 4, 2)
    ///     Events (t, x, y, z) in metres and four-velocities (dimensionless),
    ///     double-double; NaN where the status is not 0.
    /// status : numpy.ndarray of int8, shape (N,)
    ///     0 ok, 3 outside the span, 4 not finite.
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     For an index out of range or a ``tau`` that is not (N, 2) float64.
    fn evaluate<'py>(&self, py: Python<'py>, index: i64, tau: PyReadonlyArray2<'py, f64>) -> PyResult<Evaluated<'py>> {
        let line = self.line(index)?.clone();
        let taus = read_dd_column("tau", &tau)?;
        let n = taus.len();
        let (xs, us, st) = py.allow_threads(|| {
            let mut xs = Array3::<f64>::from_elem((n, 4, 2), f64::NAN);
            let mut us = Array3::<f64>::from_elem((n, 4, 2), f64::NAN);
            let mut st = vec![STATUS_OK; n];
            for (i, &tau) in taus.iter().enumerate() {
                match line.event(tau) {
                    Ok((x, u)) => {
                        for k in 0..4 {
                            xs[[i, k, 0]] = x[k].hi;
                            xs[[i, k, 1]] = x[k].lo;
                            us[[i, k, 0]] = u[k].hi;
                            us[[i, k, 1]] = u[k].lo;
                        }
                    }
                    Err(e) => st[i] = eval_status(e),
                }
            }
            (xs, us, st)
        });
        Ok((xs.into_pyarray(py), us.into_pyarray(py), numpy::PyArray1::from_vec(py, st)))
    }
}

/// (N, 2) (hi, lo) rows as `DD`s, checked: the array's own memory when it is
/// C-contiguous (no copy), else a copy (`read_dd_column`).
pub fn dd_rows<'a>(name: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<std::borrow::Cow<'a, [DD]>> {
    const _: () = assert!(std::mem::size_of::<DD>() == 16 && std::mem::align_of::<DD>() == 8);
    if a.as_array().ncols() != 2 {
        return read_dd_column(name, a).map(std::borrow::Cow::Owned); // its shape error
    }
    match a.as_slice() {
        // SAFETY: DD is #[repr(C)] { hi: f64, lo: f64 } (size 16, align 8, no padding, asserted
        // above) and `DD::from_parts` is the identity on the pair, so the C-order rows (hi, lo) of
        // the array are the `DD`s `read_dd_column` would build; the slice's length is even (2 columns)
        Ok(s) => {
            Ok(std::borrow::Cow::Borrowed(unsafe { std::slice::from_raw_parts(s.as_ptr().cast::<DD>(), s.len() / 2) }))
        }
        Err(_) => read_dd_column(name, a).map(std::borrow::Cow::Owned),
    }
}

/// Helper for other binding modules: (N, 2) array -> Vec<DD> with a shape check.
pub fn read_dd_column(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<DD>> {
    let v = a.as_array();
    if v.ncols() != 2 {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape (N, 2) of (hi, lo) pairs, got ({}, {})",
            v.nrows(),
            v.ncols()
        )));
    }
    Ok(v.rows().into_iter().map(|r| DD::from_parts(r[0], r[1])).collect())
}

/// Helper: Vec<DD> -> (N, 2) array.
pub fn write_dd_column<'py>(py: Python<'py>, v: &[DD]) -> Bound<'py, PyArray2<f64>> {
    let mut a = Array2::<f64>::zeros((v.len(), 2));
    for (i, d) in v.iter().enumerate() {
        a[[i, 0]] = d.hi;
        a[[i, 1]] = d.lo;
    }
    a.into_pyarray(py)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<WorldLines>()?;
    Ok(())
}
