//! rps-rs: Relativistic Positioning Systems around Earth.
//!
//! The pure-Rust core (no Python needed to build or test it), in layers;
//! each module uses only the ones above it:
//!
//! - `dd`: double-double arithmetic, its FMA and AVX2 kernel copies and the
//!   run-time CPU-feature detection that picks them (`dd::cpu`).
//! - `rk`: the adaptive Runge–Kutta engine (Verner 9(8)) with dense output
//!   and its linear-combination kernels.
//! - `spacetime`: the four-vector `Vec4` and the Minkowski algebra.
//! - `dynamics`: the Earth–Moon–Sun bodies, their positions table, the
//!   potential and the satellites' geodesic right-hand side.
//! - `worldline`: the `WorldLine` trait and the world lines: nominal circles,
//!   perturbed (integrated) satellites with their positions and guess
//!   tables, and radius extrema.
//! - `position`: positioning in Minkowski space-time: XT (emission
//!   coordinates), TX (location), the Jacobian, statuses and the batch
//!   kernels over users.
//! - `visibility`: elevation and Earth occultation of emission points seen
//!   from receivers (float64, nalgebra); uses only `position::status` and
//!   `position::fill`.
//! - `py` (behind the `python` feature): the single pyo3 adapter,
//!   `rps_rs._core`.
//!
//! `constants` (the preset's physical constants) sits beside them, used from
//! `dynamics` on. Test-only drivers that span several modules live in
//! `tests` (compiled for `cargo test` only).

pub mod constants;
pub mod dd;
pub mod dynamics;
pub mod position;
pub mod rk;
pub mod spacetime;
pub mod visibility;
pub mod worldline;

#[cfg(feature = "python")]
mod py;

#[cfg(feature = "python")]
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;
#[cfg(test)]
mod tests;
