"""Type stubs of the compiled ``rps_rs._core`` (``rust/src/py/*.rs``).

Arrays cross as float64 with points along axis 0; double-double values are
(hi, lo) pairs, flattened to ``(M, 2)`` columns for the kernels; lengths and
times in metres (c = 1). The positioning kernels write into the output
arrays they are given (C-contiguous, writeable, of the documented dtype) and
return None. Private: use the Python API of :mod:`rps_rs`.
"""

from collections.abc import Sequence
from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "__version__",
    "build_profile",
    "target_has_fma",
    "rayon_threads",
    "cpu_features",
    "set_simd",
    "simd_lanes",
    "dd_add",
    "dd_sub",
    "dd_mul",
    "dd_div",
    "dd_atan2",
    "dd_sqrt",
    "dd_sin",
    "dd_cos",
    "dd_exp",
    "dd_log",
    "dd_limits",
    "dd_target_fma",
    "WorldLines",
    "OrbitSet",
    "orbit_integrate",
    "gcrs_tidal",
    "ShapiroLight",
    "xt_emission",
    "tx_locate",
    "tx_from_events",
    "emission_geometry",
    "u_errors",
    "lsq_locate",
    "all_in_view_pass",
    "emission_dop",
    "select_tuples",
    "position_status_codes",
    "visibility_kernel",
    "visibility_constants",
    "elevation_screen_kernel",
    "visible_kernel",
]

__version__: str
build_profile: str
target_has_fma: bool

_F64 = NDArray[np.float64]
_I8 = NDArray[np.int8]
#: TX outputs: chosen (N*4, 2), roots (N*8, 2), admissible (N*2,), chi_class (N,), status (N,).
_FixOut = tuple[_F64, _F64, NDArray[np.bool_], _I8, _I8]

def rayon_threads() -> int: ...
def cpu_features() -> dict[str, bool]: ...
def simd_lanes() -> int: ...
def set_simd(on: bool) -> None: ...

# double-double arithmetic over (N, 2) arrays (rust/src/py/dd.rs)
def dd_add(a: _F64, b: _F64) -> _F64: ...
def dd_sub(a: _F64, b: _F64) -> _F64: ...
def dd_mul(a: _F64, b: _F64) -> _F64: ...
def dd_div(a: _F64, b: _F64) -> _F64: ...
def dd_atan2(a: _F64, b: _F64) -> _F64: ...
def dd_sqrt(a: _F64) -> _F64: ...
def dd_sin(a: _F64) -> _F64: ...
def dd_cos(a: _F64) -> _F64: ...
def dd_exp(a: _F64) -> _F64: ...
def dd_log(a: _F64) -> _F64: ...
def dd_target_fma() -> bool: ...
def dd_limits() -> tuple[float, float, float]: ...

# world lines (rust/src/py/worldlines.rs)
@final
class WorldLines:
    @staticmethod
    def nominal(
        constellation: str, numbers: Sequence[int], prograde: bool = False, radius_m: float | None = None
    ) -> WorldLines: ...
    @staticmethod
    def circular(
        radius_m: Sequence[float],
        theta_deg: Sequence[float],
        psi_deg: Sequence[float],
        a0_deg: Sequence[float],
        prograde: bool = False,
    ) -> WorldLines: ...
    @staticmethod
    def concat(sets: Sequence[WorldLines]) -> WorldLines: ...
    def select(self, indices: Sequence[int], labels: Sequence[str] | None = None) -> WorldLines: ...
    def __reduce__(self) -> tuple[Any, tuple[list[str], bytes]]: ...
    @staticmethod
    def _from_state(labels: Sequence[str], state: bytes) -> WorldLines: ...
    def build_tables(self) -> None: ...
    def __len__(self) -> int: ...
    @property
    def labels(self) -> list[str]: ...
    def span(self, index: int) -> tuple[tuple[float, float], tuple[float, float]]: ...
    def evaluate(self, index: int, tau: _F64) -> tuple[_F64, _F64, _I8]: ...

# perturbed orbits (rust/src/py/orbit.rs)
@final
class OrbitSet:
    def __len__(self) -> int: ...
    @property
    def labels(self) -> list[str]: ...
    @property
    def case(self) -> str: ...
    @property
    def metric(self) -> str: ...
    @property
    def integrator(self) -> str: ...
    @property
    def bodies_wall_s(self) -> float: ...
    @property
    def bodies_stats(self) -> tuple[int, int, int] | None: ...
    @property
    def body_names(self) -> list[str]: ...
    def summary(self, index: int) -> dict[str, Any]: ...
    def radius(self, index: int, tau: _F64) -> tuple[_F64, _I8]: ...
    def raw_state(self, index: int, tau: _F64) -> tuple[_F64, _I8]: ...
    def step_times(self, index: int) -> _F64: ...
    def bodies_state(self, t: _F64) -> tuple[_F64, _I8]: ...
    def worldlines(self) -> WorldLines: ...

def orbit_integrate(
    bodies_terms_km: _F64,
    case: str,
    periods: float,
    rtol: float,
    constellation: str = "galileo",
    satellites: Sequence[int] | None = None,
    circular: Sequence[tuple[float, float, float, float]] | None = None,
    radius_m: float | None = None,
    prograde: bool = False,
    metric: str = "paper",
    zonal: int = 2,
    bodies: Sequence[str] | None = None,
    integrator: str = "direct",
) -> OrbitSet: ...
def gcrs_tidal(x_m: Sequence[float], d_m: Sequence[float]) -> tuple[float, float]: ...

# positioning kernels, in place (rust/src/py/position.rs)
@final
class ShapiroLight:
    def __new__(
        cls,
        bodies: Sequence[str],
        sun_position_m: tuple[float, float, float] | Sequence[float] | None = None,
        gm_earth_m3_s2: float | None = None,
        gm_sun_m3_s2: float | None = None,
    ) -> ShapiroLight: ...
    @property
    def bodies(self) -> list[str]: ...
    def delay(self, emitters: _F64, receivers: _F64) -> _F64: ...

def xt_emission(
    events: _F64,
    lines: WorldLines,
    tau: _F64,
    status: _I8,
    evals: NDArray[np.uint8],
    chunk: int = 64,
    threads: int | None = None,
    points: _F64 | None = None,
    only: NDArray[np.bool_] | None = None,
    light: ShapiroLight | None = None,
) -> None: ...
def tx_locate(
    tau: _F64,
    lines: WorldLines,
    out: _FixOut,
    orientation: _I8 | None = None,
    reference: _F64 | None = None,
    chunk: int = 64,
    threads: int | None = None,
    light: ShapiroLight | None = None,
) -> None: ...
def tx_from_events(
    g: _F64,
    out: _FixOut,
    orientation: _I8 | None = None,
    reference: _F64 | None = None,
    chunk: int = 64,
    threads: int | None = None,
    light: ShapiroLight | None = None,
) -> None: ...
def emission_geometry(
    events: _F64,
    tau: _F64,
    lines: WorldLines,
    jacobian: _F64,
    vt: _F64,
    status: _I8,
    chunk: int = 64,
    threads: int | None = None,
) -> None: ...
def u_errors(
    events: _F64,
    xt_lines: WorldLines,
    tx_lines: WorldLines,
    tau: _F64,
    out: _FixOut,
    delta_d: _F64,
    delta_t: _F64,
    jacobian: _F64,
    vt: _F64,
    chunk: int = 64,
    threads: int | None = None,
    xt_light: ShapiroLight | None = None,
    tx_light: ShapiroLight | None = None,
) -> None: ...
def lsq_locate(
    tau: _F64,
    lines: WorldLines,
    event: _F64,
    residuals: _F64,
    status: _I8,
    iterations: NDArray[np.uint8],
    orientation: _I8 | None = None,
    reference: _F64 | None = None,
    chunk: int = 64,
    threads: int | None = None,
    mask: NDArray[np.bool_] | None = None,
) -> None: ...
def all_in_view_pass(
    events: _F64,
    receivers: _F64,
    mask_deg: float,
    xt_lines: WorldLines,
    tx_lines: WorldLines,
    visible: NDArray[np.bool_],
    n_visible: NDArray[np.int32],
    delta_d: _F64,
    delta_t: _F64,
    status: _I8,
    gdop: _F64,
    screen: tuple[_F64, NDArray[np.int64], float] | None = None,
    chunk: int = 64,
    threads: int | None = None,
) -> None: ...
def emission_dop(
    events: _F64,
    tau: _F64,
    lines: WorldLines,
    gdop: _F64,
    pdop: _F64,
    tdop: _F64,
    status: _I8,
    chunk: int = 64,
    threads: int | None = None,
    mask: NDArray[np.bool_] | None = None,
    points: _F64 | None = None,
) -> None: ...
def select_tuples(
    events: _F64,
    tau: _F64,
    visible: NDArray[np.bool_],
    xt_lines: WorldLines,
    tx_lines: WorldLines,
    rule: str,
    chosen: NDArray[np.int32],
    n_visible: NDArray[np.uint8],
    event: _F64,
    jacobian: _F64,
    vt: _F64,
    gdop: _F64,
    delta_d: _F64,
    delta_t: _F64,
    status: _I8,
    chunk: int = 64,
    threads: int | None = None,
    light: ShapiroLight | None = None,
) -> None: ...
def position_status_codes() -> list[tuple[str, int]]: ...

# visibility of emission points from receivers, in place (rust/src/py/visibility.rs)
def visibility_kernel(
    receivers: _F64,
    geodetic: _F64,
    c2t: _F64,
    emission: _F64,
    elevation: _F64,
    azimuth: _F64,
    clears: NDArray[np.bool_],
    visible: NDArray[np.bool_],
    status: _I8,
    mask_deg: float | None = None,
    chunk: int = 64,
    threads: int | None = None,
) -> None: ...
def visibility_constants() -> tuple[float, float, float]: ...
def elevation_screen_kernel(
    receivers: _F64,
    emission: _F64,
    out: NDArray[np.bool_],
    min_deg: float,
    chunk: int = 64,
    threads: int | None = None,
) -> None: ...
def visible_kernel(
    receivers: _F64,
    emission: _F64,
    out: NDArray[np.bool_],
    mask_deg: float,
    chunk: int = 64,
    threads: int | None = None,
) -> None: ...
