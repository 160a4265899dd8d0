"""What this installation is: versions, build profile, CPU features, threads."""

from __future__ import annotations

import os
import platform


def collect_info() -> dict:
    """Versions, build and run-time facts of this installation.

    Returns
    -------
    dict
        ``rps_rs``, ``numpy``, ``healpy`` and ``python`` versions; the Rust
        build profile; ``rust_fma``, whether the extension was *compiled*
        for FMA (false for the portable wheel); ``cpu_fma``, ``cpu_avx2`` and
        ``cpu_avx512f``, the features detected on this CPU at run time, which
        the kernels dispatch on (FMA copies of the double-double kernels,
        AVX2 lanes in the perturbed positions table, users in 8 AVX-512 or
        4 AVX2 lanes in XT and TX); ``simd_lanes``, the lane count XT and TX
        use now (1: the scalar code, e.g. with ``RPS_RS_SIMD=0``); rayon's
        thread count and ``RAYON_NUM_THREADS``.
    """
    import numpy

    from . import _core

    try:
        import healpy

        healpy_version = healpy.__version__
    except ImportError:  # pragma: no cover - healpy is a hard dependency
        healpy_version = "not installed"
    return {
        "rps_rs": _core.__version__,
        "numpy": numpy.__version__,
        "healpy": healpy_version,
        "python": platform.python_version(),
        "rust_build_profile": _core.build_profile,
        "rust_fma": bool(_core.target_has_fma),
        **{f"cpu_{name}": bool(on) for name, on in sorted(_core.cpu_features().items())},
        "simd_lanes": int(_core.simd_lanes()),
        "threads": int(_core.rayon_threads()),
        "RAYON_NUM_THREADS": os.environ.get("RAYON_NUM_THREADS", ""),
    }
