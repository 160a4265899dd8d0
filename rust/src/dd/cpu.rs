//! Run-time CPU-feature detection for the kernels that are compiled more
//! than once and pick a copy when they run: the `fma_dispatch!` copies
//! (`fma_path.rs`, used by `rk::lincomb` and the world lines) need FMA, the
//! AVX2 lanes of `simd4.rs` need AVX2 and FMA, the users-in-lanes kernels
//! of `lanes.rs` AVX-512F and FMA (8 lanes) or AVX2 and FMA (4 lanes),
//! chosen by `width` (the least squares' centre pass, `position/centre.rs`,
//! takes 4 AVX2 lanes at either SIMD width). Every copy gives the same bits; only the speed
//! depends on what is detected here.
//!
//! Detection is `std::is_x86_feature_detected!`, which caches its answer
//! after the first query (one load and test per call afterwards). On other
//! architectures every feature reads as absent and the plain copies run.

/// The CPU features the kernels can use, as detected at run time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CpuFeatures {
    /// Fused multiply-add: the `fma_dispatch!` copies (TwoProd as one FMA).
    pub fma: bool,
    /// AVX2: with FMA, the four-lane kernels of `simd4.rs`.
    pub avx2: bool,
    /// AVX-512F: with FMA, the eight-lane kernels of `lanes.rs`.
    pub avx512f: bool,
}

/// The features the kernels dispatch on, detected on the running CPU
/// (what `rps_rs._core.cpu_features()` reports).
pub fn cpu_features() -> CpuFeatures {
    CpuFeatures { fma: has_fma(), avx2: has_avx2(), avx512f: has_avx512f() }
}

/// Whether this CPU has FMA (std caches the detection).
#[inline(always)]
pub fn has_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether this CPU has AVX2 (std caches the detection).
#[inline(always)]
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether this CPU has AVX-512F (std caches the detection).
#[inline(always)]
pub fn has_avx512f() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether this CPU has both AVX2 and FMA, as the `simd4.rs` lanes need.
#[inline(always)]
pub fn has_avx2_fma() -> bool {
    has_avx2() && has_fma()
}

/// Which lanes the running CPU has, best first: the SIMD kernels run with
/// 8 lanes where AVX-512F, AVX2 and FMA are present, 4 where AVX2 and FMA are,
/// and not at all otherwise (or when disabled, see `simd_enabled`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Width {
    Scalar,
    Avx2,
    Avx512,
}

/// The lane width the kernels use on this CPU (`Width::Scalar` when
/// `set_simd(false)` was called or `RPS_RS_SIMD=0` was set at start-up).
pub fn width() -> Width {
    if !simd_enabled() {
        Width::Scalar
    } else if has_avx512f() && has_avx2_fma() {
        Width::Avx512
    } else if has_avx2_fma() {
        Width::Avx2
    } else {
        Width::Scalar
    }
}

/// Whether the four-lane AVX2 kernels may run: the CPU has AVX2 and FMA
/// and SIMD is enabled (`RPS_RS_SIMD`, `set_simd`); the kernels that
/// choose no width (the positions' Horner chains, the differences of
/// events, max-j's scan) take this, the others `width`.
pub fn avx2_lanes() -> bool {
    simd_enabled() && has_avx2_fma()
}

use std::sync::atomic::{AtomicU8, Ordering};

/// 0: unset (read RPS_RS_SIMD on first use), 1: enabled, 2: disabled.
static SIMD: AtomicU8 = AtomicU8::new(0);

/// Whether the SIMD kernels may run: `RPS_RS_SIMD=0` (or `off`) in the
/// environment at first use disables them, `set_simd` overrides.
pub fn simd_enabled() -> bool {
    match SIMD.load(Ordering::Relaxed) {
        1 => true,
        2 => false,
        _ => {
            let off = matches!(std::env::var("RPS_RS_SIMD").as_deref(), Ok("0") | Ok("off"));
            SIMD.store(if off { 2 } else { 1 }, Ordering::Relaxed);
            !off
        }
    }
}

/// Enables or disables the SIMD kernels (the scalar fallback then runs:
/// the same bits, for tests and measurements).
pub fn set_simd(on: bool) {
    SIMD.store(if on { 1 } else { 2 }, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The summary agrees with the single queries.
    #[test]
    fn features_agree_with_the_single_queries() {
        let f = cpu_features();
        assert_eq!(f, CpuFeatures { fma: has_fma(), avx2: has_avx2(), avx512f: has_avx512f() });
        assert_eq!(has_avx2_fma(), f.avx2 && f.fma);
    }
}
