//! The single adapter between the Rust core and Python (`rps_rs._core`).
//! Core modules know nothing of Python; each submodule here adapts one.

use pyo3::prelude::*;
use pyo3::types::PyDict;

mod dd;
mod in_view;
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
    m.add_function(wrap_pyfunction!(simd_lanes, m)?)?;
    m.add_function(wrap_pyfunction!(set_simd, m)?)?;
    dd::register(m)?;
    worldlines::register(m)?;
    orbit::register(m)?;
    position::register(m)?;
    light::register(m)?;
    visibility::register(m)?;
    in_view::register(m)?;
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
///   runs, and XT and TX run users in 4 SIMD lanes (without AVX-512F);
/// - `"avx512f"`: AVX-512F; with `"fma"`, XT and TX run users in 8 SIMD
///   lanes (`crate::position::lanes`).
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

/// `simd_lanes() -> int`: users per SIMD group in XT and TX on this CPU
/// now: 8 (AVX-512F + AVX2 + FMA), 4 (AVX2 + FMA) or 1 (the scalar code: no such
/// CPU, `RPS_RS_SIMD=0` at start-up, or `set_simd(False)`).
#[pyfunction]
fn simd_lanes() -> usize {
    use crate::dd::cpu::{width, Width};
    match width() {
        Width::Avx512 => 8,
        Width::Avx2 => 4,
        Width::Scalar => 1,
    }
}

/// `set_simd(on: bool) -> None`: allow (the default) or forbid the SIMD
/// lanes of XT and TX for this process; the bits are the same either way
/// (tests compare the two), only the speed differs.
#[pyfunction]
fn set_simd(on: bool) {
    crate::dd::cpu::set_simd(on)
}
