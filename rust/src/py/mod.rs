//! The single adapter between the Rust core and Python (`rps_rs._core`).
//! Core modules know nothing of Python; each submodule here adapts one.

use pyo3::prelude::*;
use pyo3::types::PyDict;

mod dd;
mod light;
mod orbit;
mod position;
mod visibility;
pub mod worldlines;

/// Rust build profile, for `rps-rs info`.
fn build_profile() -> &'static str {
    if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("build_profile", build_profile())?;
    m.add("target_has_fma", cfg!(target_feature = "fma"))?;
    m.add_function(wrap_pyfunction!(rayon_threads, m)?)?;
    m.add_function(wrap_pyfunction!(cpu_features, m)?)?;
    dd::register(m)?;
    worldlines::register(m)?;
    orbit::register(m)?;
    position::register(m)?;
    light::register(m)?;
    visibility::register(m)?;
    Ok(())
}

/// Number of threads in rayon's global pool.
#[pyfunction]
fn rayon_threads() -> usize {
    rayon::current_num_threads()
}

/// `cpu_features() -> dict[str, bool]`: the CPU features detected at run
/// time on this machine (`crate::dd::cpu`), which pick the kernel copies
/// that run, with keys
///
/// - `"fma"`: fused multiply-add; the FMA copies of the double-double
///   kernels (orbit right-hand side, world lines, positioning) run;
/// - `"avx2"`: AVX2; with `"fma"`, the positions table's four-lane kernel
///   runs;
/// - `"avx512f"`: AVX-512F; reported only, no kernel uses it yet.
///
/// Every copy gives the same bits; only the speed depends on these. Unlike
/// `target_has_fma` (whether the build itself was compiled for FMA, false
/// for the default wheel) this reflects the running CPU.
#[pyfunction]
fn cpu_features(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let f = crate::dd::cpu::cpu_features();
    let d = PyDict::new(py);
    d.set_item("fma", f.fma)?;
    d.set_item("avx2", f.avx2)?;
    d.set_item("avx512f", f.avx512f)?;
    Ok(d)
}
