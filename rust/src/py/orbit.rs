//! `rps_rs._core.orbit_integrate` and `OrbitSet`: perturbed satellite world
//! lines integrated in double-double (bodies once, satellites in parallel
//! with the GIL released), their measurements, and their geocentric world
//! lines as a `WorldLines` for the positioning kernels.

use super::worldlines::{eval_status, read_dd_column, write_dd_column, SharedLine, WorldLines, STATUS_OK};
use crate::constants::deg;
use crate::constants::MAX_ZONAL;
use crate::dd::DD;
use crate::dynamics::bodies::{state_from_spk_terms, BodiesSolution, Body, BODY_NAMES};
use crate::dynamics::gcrs::tidal;
use crate::dynamics::geodesic::{Case, CASE_NAMES};
use crate::dynamics::{Metric, METRIC_NAMES};
use crate::worldline::nominal::{CircularOrbit, Constellation};
use crate::worldline::perturbed::{
    bodies_t_end_m, check_integrator, check_orbit, check_rtol, integrate_satellites, Integrator, OrbitError, OrbitRun,
    PerturbedWorldLine, INTEGRATOR_NAMES,
};
use crate::worldline::radius::{radius_extrema, RadiusExtrema, DEFAULT_PER_STEP};
use crate::worldline::{EvalError, WorldLine};
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use std::time::Instant;

fn value_error(e: OrbitError) -> PyErr {
    match e {
        OrbitError::Integration(_) | OrbitError::BodiesTooShort { .. } => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// One integrated satellite with its radius extrema.
struct Run {
    run: OrbitRun,
    extrema: RadiusExtrema,
}

#[pyclass(module = "rps_rs._core", frozen)]
pub struct OrbitSet {
    bodies: Arc<BodiesSolution>,
    runs: Vec<Run>,
    labels: Vec<String>,
    case: String,
    metric: Metric,
    /// The bodies named beyond the case's (labels only).
    extra: Vec<String>,
    integrator: Integrator,
    bodies_wall_s: f64,
}

fn pair(d: DD) -> (f64, f64) {
    (d.hi, d.lo)
}

fn parse_orbits(
    constellation: &str,
    satellites: Option<Vec<usize>>,
    circular: Option<Vec<(f64, f64, f64, f64)>>,
    radius_m: Option<f64>,
    prograde: bool,
) -> PyResult<(Vec<CircularOrbit>, Vec<String>)> {
    let mut orbits = Vec::new();
    let mut labels = Vec::new();
    if let Some(list) = circular {
        for (i, (r, th, ps, a0)) in list.into_iter().enumerate() {
            orbits.push(CircularOrbit {
                radius_m: DD::from_f64(r),
                theta: deg(th),
                psi: deg(ps),
                a0: deg(a0),
                prograde,
            });
            labels.push(format!("circular-{}", i + 1));
        }
    }
    if let Some(nums) = satellites {
        let c = match constellation {
            "galileo" => Constellation::Galileo,
            "gps" => Constellation::Gps,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "unknown constellation {constellation:?}: valid 'galileo' or 'gps'"
                )))
            }
        };
        for n in nums {
            let mut o = c.orbit(n, prograde).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "unknown {constellation} satellite number {n}: valid 1..{}",
                    c.n_satellites()
                ))
            })?;
            if let Some(r) = radius_m {
                o.radius_m = DD::from_f64(r);
            }
            orbits.push(o);
            labels.push(format!("{constellation}-{n}"));
        }
    }
    if orbits.is_empty() {
        return Err(PyValueError::new_err("no satellites: give satellite numbers or circular orbits"));
    }
    Ok((orbits, labels))
}

/// The bodies beyond the Earth, in state order: the case's Moon and Sun and
/// those `extra` names (Moon, Sun, Venus, Mars, Jupiter; a name already in
/// the case adds nothing). ValueError for an unknown name.
fn bodies_on(case: Case, extra: &[String]) -> PyResult<Vec<Body>> {
    let mut want = Vec::new();
    for name in extra {
        let b = Body::parse(name)
            .ok_or_else(|| PyValueError::new_err(format!("unknown body '{name}': valid {}", BODY_NAMES.join(", "))))?;
        want.push(b);
    }
    let order = [(Body::Moon, case.moon), (Body::Sun, case.sun), (Body::Venus, false), (Body::Mars, false)];
    let order = order.into_iter().chain([(Body::Jupiter, false)]);
    Ok(order.filter(|(b, on)| *on || want.contains(b)).map(|(b, _)| b).collect())
}

/// Row of `bodies_terms_km` holding `body`: Moon 0, Sun 1, then the planets
/// in the order `extra` names them.
fn terms_row(body: Body, extra: &[String]) -> usize {
    match body {
        Body::Moon => 0,
        Body::Sun => 1,
        _ => {
            let planets = extra.iter().filter(|n| !matches!(n.as_str(), "moon" | "sun"));
            2 + planets.take_while(|n| Body::parse(n) != Some(body)).count()
        }
    }
}

fn body_initial_states(
    case: Case,
    extra: &[String],
    terms_km: &PyReadonlyArray3<'_, f64>,
) -> PyResult<Vec<(Body, [DD; 6])>> {
    let a = terms_km.as_array();
    let sh = a.shape();
    let n_planets = extra.iter().filter(|n| !matches!(n.as_str(), "moon" | "sun")).count();
    if sh[0] != 2 + n_planets || sh[2] != 6 {
        return Err(PyValueError::new_err(format!(
            "bodies_terms_km: expected shape ({}, K, 6) (rows Moon, Sun, then the planets of `bodies` in order; \
             K signed SPK terms; km and km/day), got {sh:?}",
            2 + n_planets
        )));
    }
    let mut out = Vec::new();
    for body in bodies_on(case, extra)? {
        let row = terms_row(body, extra);
        let mut terms = Vec::new();
        for j in 0..sh[1] {
            let mut t = [0.0; 6];
            for k in 0..6 {
                t[k] = a[[row, j, k]];
            }
            if t.iter().any(|v| !v.is_finite()) {
                return Err(PyValueError::new_err(format!("bodies_terms_km[{row}] ({body:?}) is not finite")));
            }
            terms.push(t);
        }
        out.push((body, state_from_spk_terms(&terms)));
    }
    Ok(out)
}

/// Integrate satellites under case `case` for `periods` nominal periods.
///
/// bodies_terms_km: (2, K, 6) float64, the signed SPK segment outputs whose
/// sums are the geocentric Moon and Sun at the epoch (km, km/day).
/// Satellites are `satellites` (1-based numbers of `constellation`, radius
/// optionally replaced by `radius_m`) and/or `circular` (radius_m, Theta,
/// psi, a0 in degrees). `metric`: 'paper' (the paper's g = eta + phi delta)
/// or 'gcrs' (IAU 2000 B1.3); `zonal` N in 2..=6 adds EGM2008's J3..JN to
/// the Earth of the GCRS metric (2: none); `bodies` names bodies added to
/// the case's (moon, sun, venus, mars, jupiter; the planets with metric
/// 'gcrs' only, their terms in the rows after the Sun's). `integrator`:
/// 'direct' (the full state in double-double) or 'encke' (the deviation from
/// the nominal circle with float64 stages; metric 'paper' only). Raises
/// ValueError for bad arguments, RuntimeError if an integration fails.
#[pyfunction]
#[pyo3(signature = (bodies_terms_km, case, periods, rtol, constellation="galileo", satellites=None, circular=None, radius_m=None, prograde=false, metric="paper", zonal=2, bodies=None, integrator="direct"))]
#[allow(clippy::too_many_arguments)] // one parameter per argument of the Python signature (pinned API)
fn orbit_integrate(
    py: Python<'_>,
    bodies_terms_km: PyReadonlyArray3<'_, f64>,
    case: &str,
    periods: f64,
    rtol: f64,
    constellation: &str,
    satellites: Option<Vec<usize>>,
    circular: Option<Vec<(f64, f64, f64, f64)>>,
    radius_m: Option<f64>,
    prograde: bool,
    metric: &str,
    zonal: i64,
    bodies: Option<Vec<String>>,
    integrator: &str,
) -> PyResult<OrbitSet> {
    let extra = bodies.unwrap_or_default();
    let mut m = Metric::parse(metric).ok_or_else(|| {
        PyValueError::new_err(format!("unknown metric '{metric}': valid {}", METRIC_NAMES.join(", ")))
    })?;
    if !(2..=i64::from(MAX_ZONAL)).contains(&zonal) {
        return Err(PyValueError::new_err(format!("zonal degree {zonal} invalid: valid 2..{MAX_ZONAL}")));
    }
    match m {
        Metric::Gcrs { .. } => m = Metric::Gcrs { zonal: zonal as u8 },
        Metric::Paper if zonal > 2 => {
            return Err(PyValueError::new_err(format!(
                "zonal degree {zonal}: the EGM2008 zonal terms are available with metric 'gcrs' only"
            )))
        }
        Metric::Paper => {}
    }
    let integ = Integrator::parse(integrator).ok_or_else(|| {
        PyValueError::new_err(format!("unknown integrator '{integrator}': valid {}", INTEGRATOR_NAMES.join(", ")))
    })?;
    check_integrator(integ, m).map_err(value_error)?;
    let c = Case::parse(case)
        .ok_or_else(|| PyValueError::new_err(format!("unknown case '{case}': valid {}", CASE_NAMES.join(", "))))?;
    check_rtol(rtol).map_err(value_error)?;
    let (orbits, labels) = parse_orbits(constellation, satellites, circular, radius_m, prograde)?;
    for o in &orbits {
        check_orbit(o, periods).map_err(value_error)?;
    }
    let init = body_initial_states(c, &extra, &bodies_terms_km)?;
    if m == Metric::Paper {
        if let Some((b, _)) = init.iter().find(|(b, _)| !matches!(b, Body::Moon | Body::Sun)) {
            return Err(value_error(OrbitError::PaperBody(format!("{b:?}").to_lowercase())));
        }
    }
    let t_end = bodies_t_end_m(&orbits, periods);
    let (bodies, bodies_wall_s, results) = py
        .allow_threads(|| {
            let start = Instant::now();
            let bodies = Arc::new(BodiesSolution::integrate(&init, t_end, rtol).map_err(OrbitError::Integration)?);
            let wall = start.elapsed().as_secs_f64();
            let runs = integrate_satellites(&bodies, m, integ, c, &orbits, periods, rtol);
            let results: Vec<Result<Run, String>> = {
                use rayon::prelude::*;
                runs.into_par_iter()
                    .map(|r| {
                        let run = r.map_err(|e| e.to_string())?;
                        let extrema = radius_extrema(&run.line, DEFAULT_PER_STEP)
                            .map_err(|e| format!("radius extrema: dense output evaluation failed ({e:?})"))?;
                        Ok(Run { run, extrema })
                    })
                    .collect()
            };
            Ok::<_, OrbitError>((bodies, wall, results))
        })
        .map_err(value_error)?;
    let runs = results.into_iter().collect::<Result<Vec<_>, _>>().map_err(PyRuntimeError::new_err)?;
    Ok(OrbitSet { bodies, runs, labels, case: case.to_string(), metric: m, extra, integrator: integ, bodies_wall_s })
}

type Evaluated<'py> = (Bound<'py, PyArray3<f64>>, Bound<'py, PyArray1<i8>>);
type LineEval = fn(&PerturbedWorldLine, DD, &mut [DD]) -> Result<(), EvalError>;

impl OrbitSet {
    /// k values per proper time from world line `index`, via `f`.
    fn per_line<'py>(
        &self,
        py: Python<'py>,
        index: i64,
        tau: &PyReadonlyArray2<'py, f64>,
        k: usize,
        f: LineEval,
    ) -> PyResult<Evaluated<'py>> {
        let line = self.get(index)?.run.line.clone();
        let taus = read_dd_column("tau", tau)?;
        Ok(eval_rows(py, &taus, k, move |t, out| f(&line, t, out).map_err(eval_status)))
    }

    fn get(&self, index: i64) -> PyResult<&Run> {
        usize::try_from(index).ok().and_then(|i| self.runs.get(i)).ok_or_else(|| {
            PyValueError::new_err(format!("satellite index {index} out of range: valid 0..{}", self.runs.len() - 1))
        })
    }
}

/// Evaluates `f` (k DD values per point) at each of `n` points with the GIL
/// released; rows that fail are NaN with their status code.
fn eval_rows<'py, F>(py: Python<'py>, points: &[DD], k: usize, f: F) -> Evaluated<'py>
where
    F: Fn(DD, &mut [DD]) -> Result<(), i8> + Send + Sync,
{
    let n = points.len();
    let (a, st) = py.allow_threads(|| {
        let mut a = Array3::<f64>::from_elem((n, k, 2), f64::NAN);
        let mut st = vec![STATUS_OK; n];
        let mut buf = vec![DD::ZERO; k];
        for (i, &p) in points.iter().enumerate() {
            match f(p, &mut buf) {
                Ok(()) => {
                    for j in 0..k {
                        a[[i, j, 0]] = buf[j].hi;
                        a[[i, j, 1]] = buf[j].lo;
                    }
                }
                Err(s) => st[i] = s,
            }
        }
        (a, st)
    });
    (a.into_pyarray(py), PyArray1::from_vec(py, st))
}

#[pymethods]
impl OrbitSet {
    fn __len__(&self) -> usize {
        self.runs.len()
    }

    #[getter]
    fn labels(&self) -> Vec<String> {
        self.labels.clone()
    }

    #[getter]
    fn case(&self) -> String {
        self.case.clone()
    }

    /// 'paper' or 'gcrs'.
    #[getter]
    fn metric(&self) -> &'static str {
        self.metric.name()
    }

    /// 'direct' or 'encke'.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.integrator.name()
    }

    /// Wall time of the shared bodies integration, seconds.
    #[getter]
    fn bodies_wall_s(&self) -> f64 {
        self.bodies_wall_s
    }

    /// Bodies integration (steps, rejected, rhs_evals), or None without Moon/Sun.
    #[getter]
    fn bodies_stats(&self) -> Option<(usize, usize, usize)> {
        self.bodies.stats().map(|s| (s.steps, s.rejected, s.rhs_evals))
    }

    /// Names of the propagated bodies, in state order.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.bodies.bodies().iter().map(|b| format!("{b:?}").to_lowercase()).collect()
    }

    /// Measurements of satellite `index`: a dict of double-double (hi, lo)
    /// pairs (lengths and times in metres, c = 1), floats and counts.
    fn summary<'py>(&self, py: Python<'py>, index: i64) -> PyResult<Bound<'py, PyDict>> {
        let r = self.get(index)?;
        let d = PyDict::new(py);
        let e = &r.extrema;
        d.set_item("label", &self.labels[index as usize])?;
        d.set_item("r_max_m", pair(e.r_max_m))?;
        d.set_item("r_min_m", pair(e.r_min_m))?;
        d.set_item("r_max_minus_r_min_m", pair(e.r_max_m - e.r_min_m))?;
        d.set_item("tau_r_max_m", pair(e.tau_r_max_m))?;
        d.set_item("tau_r_min_m", pair(e.tau_r_min_m))?;
        d.set_item("tau_end_m", pair(r.run.line.span().1))?;
        d.set_item("gamma", pair(r.run.gamma))?;
        d.set_item("u0_minus_gamma", pair(r.run.u0_minus_gamma))?;
        d.set_item("max_abs_constraint", r.run.max_abs_constraint)?;
        d.set_item("steps", r.run.stats.steps)?;
        d.set_item("rejected_steps", r.run.stats.rejected)?;
        d.set_item("rhs_evals", r.run.stats.rhs_evals)?;
        d.set_item("wall_s", r.run.wall_s)?;
        Ok(d)
    }

    /// Geocentric radius R (N, 1, 2) in metres at proper times tau (N, 2), and
    /// status (N,) int8 (0 ok, 3 outside span, 4 not finite; R NaN there).
    fn radius<'py>(&self, py: Python<'py>, index: i64, tau: PyReadonlyArray2<'py, f64>) -> PyResult<Evaluated<'py>> {
        self.per_line(py, index, &tau, 1, |line, t, out| line.radius_and_rate(t).map(|(r, _)| out[0] = r))
    }

    /// Raw satellite states (t, x, y, z, u0, u1, u2, u3) in the frame where
    /// the Earth started at rest at the origin, shape (N, 8, 2), and status.
    fn raw_state<'py>(&self, py: Python<'py>, index: i64, tau: PyReadonlyArray2<'py, f64>) -> PyResult<Evaluated<'py>> {
        self.per_line(py, index, &tau, 8, |line, t, out| line.raw_state(t).map(|y| out.copy_from_slice(&y)))
    }

    /// Accepted step end points of satellite `index` (tau = 0 first), (N, 2) metres.
    fn step_times<'py>(&self, py: Python<'py>, index: i64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t = self.get(index)?.run.line.step_times();
        Ok(write_dd_column(py, &t))
    }

    /// Bodies' states at coordinate times t (N, 2) metres: (N, 6 nb, 2) with
    /// 6 values per body (x, y, z in m; v/c) in `body_names` order, and status.
    fn bodies_state<'py>(&self, py: Python<'py>, t: PyReadonlyArray2<'py, f64>) -> PyResult<Evaluated<'py>> {
        let bodies = self.bodies.clone();
        let ts = read_dd_column("t", &t)?;
        let k = 6 * bodies.n_bodies();
        Ok(eval_rows(py, &ts, k, move |t, out| {
            bodies.state_into(t, out).map_err(|_| {
                if t.is_finite() {
                    super::worldlines::STATUS_OUTSIDE_SPAN
                } else {
                    super::worldlines::STATUS_NOT_FINITE
                }
            })
        }))
    }

    /// The geocentric perturbed world lines X_A(tau) = (t, x_sat - x_E(t)) as
    /// a `WorldLines` (finite spans: evaluation outside gives status 3).
    fn worldlines(&self) -> WorldLines {
        let lines: Vec<SharedLine> = self.runs.iter().map(|r| r.run.line.clone() as SharedLine).collect();
        let tail = match self.metric {
            Metric::Paper => String::new(),
            Metric::Gcrs { zonal: 2 } => ":gcrs".to_string(),
            Metric::Gcrs { zonal } => format!(":gcrs:zonal{zonal}"),
        };
        let tail = self.extra.iter().fold(tail, |t, b| format!("{t}+{b}"));
        WorldLines::from_lines(lines, self.labels.iter().map(|l| format!("{l}:{}{tail}", self.case)).collect())
    }
}

/// The GCRS tidal bracket per unit GM, 1/|x - d| - 1/|d| - x.d/|d|^3 (1/m),
/// at satellite position x and body position d (geocentric, metres), as a
/// double-double (hi, lo), from the cancellation-free form of
/// `dynamics::gcrs::tidal` (exposed for the mpmath test).
#[pyfunction]
fn gcrs_tidal(x_m: [f64; 3], d_m: [f64; 3]) -> (f64, f64) {
    pair(tidal(&x_m.map(DD::from_f64), &d_m.map(DD::from_f64)).0)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<OrbitSet>()?;
    m.add_function(wrap_pyfunction!(gcrs_tidal, m)?)?;
    m.add_function(wrap_pyfunction!(orbit_integrate, m)?)?;
    Ok(())
}
