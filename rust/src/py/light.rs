//! `rps_rs._core.ShapiroLight`: the light model of the positioning kernels
//! on Shapiro light (`crate::position::shapiro`), built once in Python and
//! passed to `xt_emission`, `tx_locate`, `tx_from_events` and `u_errors`.

use super::worldlines::read_dd_column;
use crate::dd::DD;
use crate::position::shapiro;
use crate::spacetime::Vec4;
use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// ShapiroLight(bodies, sun_position_m=None, gm_earth_m3_s2=None, gm_sun_m3_s2=None):
/// the Earth's Shapiro delay and, with "sun" in `bodies`, the Sun's tidal
/// one (geocentric Sun at `sun_position_m`, metres); GM the preset's unless given.
#[pyclass(module = "rps_rs._core", frozen)]
pub struct ShapiroLight {
    pub light: shapiro::ShapiroLight,
    bodies: Vec<String>,
}

#[pymethods]
impl ShapiroLight {
    #[new]
    #[pyo3(signature = (bodies, sun_position_m=None, gm_earth_m3_s2=None, gm_sun_m3_s2=None))]
    fn new(
        bodies: Vec<String>,
        sun_position_m: Option<[f64; 3]>,
        gm_earth_m3_s2: Option<f64>,
        gm_sun_m3_s2: Option<f64>,
    ) -> PyResult<ShapiroLight> {
        let names: Vec<&str> = bodies.iter().map(|s| s.as_str()).collect();
        let light = shapiro::ShapiroLight::new(&names, sun_position_m, gm_earth_m3_s2, gm_sun_m3_s2)
            .map_err(PyValueError::new_err)?;
        Ok(ShapiroLight { light, bodies })
    }

    /// The bodies of the delay, as given.
    #[getter]
    fn bodies(&self) -> Vec<String> {
        self.bodies.clone()
    }

    /// Delta(x_A, x) in metres, double-double (N, 2), for emission events
    /// (N*4, 2) and reception events (N*4, 2) (t, x, y, z; t unused).
    fn delay<'py>(
        &self,
        py: Python<'py>,
        emitters: PyReadonlyArray2<'_, f64>,
        receivers: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let four = |name: &str, a: &PyReadonlyArray2<'_, f64>| -> PyResult<Vec<Vec4>> {
            let flat = read_dd_column(name, a)?;
            if flat.len() % 4 != 0 {
                return Err(PyValueError::new_err(format!("{name}: expected a multiple of 4 rows")));
            }
            Ok(flat.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
        };
        let (ea, eb) = (four("emitters", &emitters)?, four("receivers", &receivers)?);
        if ea.len() != eb.len() {
            return Err(PyValueError::new_err(format!("emitters and receivers: {} and {} events", ea.len(), eb.len())));
        }
        let out: Vec<DD> = ea.iter().zip(&eb).map(|(a, b)| self.light.delay(a, b)).collect();
        let rows: Vec<Vec<f64>> = out.iter().map(|d| vec![d.hi, d.lo]).collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }
}

/// The Rust light of an optional Python one (None: Minkowski).
pub fn rust_light(light: Option<&Bound<'_, ShapiroLight>>) -> Option<shapiro::ShapiroLight> {
    light.map(|l| l.get().light)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<ShapiroLight>()?;
    Ok(())
}
