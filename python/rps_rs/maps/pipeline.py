"""U-error maps: users on a HEALPix sphere, positioned with injected solvers, written to a directory.

:func:`uerror_map` validates everything first, then builds the world lines
and runs the positioning step through two callables it is given (so the
pipeline does not depend on which solver fills the arrays):

``build_worldlines(satellites=(a, b, c, d), case=str, t_hours=float) -> object``
    The world lines the positioning needs (nominal and, unless ``case`` is
    ``"nominal"``, perturbed). Raise ValueError if ``t_hours`` is outside
    their span. Timed as ``worldlines_wall_s``. When the object has a ``metric``
    attribute (a :class:`~rps_rs.worldlines.metric.MetricChoice`) other than the
    paper's, the summary records ``metric``, ``zonal`` and ``bodies`` and the title says it.
``compute(events_dd, worldlines, direction) -> mapping``
    ``events_dd``: (N, 4, 2) user events (t, x, y, z) in metres as (hi, lo)
    pairs. For a map other than the default (U-error on Minkowski light) it
    is called with the keywords ``quantity`` and ``light`` too. Returns
    arrays of length N in the same order: ``delta_d_m``,
    ``delta_t_m``, ``jacobian``, ``tetra_volume`` (float64, NaN where there
    is no value) and ``status`` (integers, see :class:`StatusCodes`). Timed,
    summed over chunks, as ``wall_s``.

The output directory receives ``delta_d_m.npy`` (float64, metres, RING),
``delta_t_m.npy``, ``jacobian.npy``, ``tetra_volume.npy``, ``status.npy``
(int32), ``delta_d_km.fits``, ``map.png`` (``map.pdf`` if asked) and, last,
``summary.json``; all atomically, recorded in the stage manifest, so a rerun
with the same parameters and solver skips the work.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from .._core import __version__
from ..constants import GALILEO_SATELLITES
from ..errors import RpsError
from ..io import outputs, stages
from ..paper import style
from ..positioning.light import Light, as_light
from ..positioning.u_error import DIRECTIONS
from ..worldlines.metric import MetricChoice
from ..worldlines.orbits import CASES as PERTURBATION_CASES
from . import files, users

__all__ = [
    "CASES",
    "DIRECTIONS",
    "StatusCodes",
    "MapRun",
    "parse_satellites",
    "validate_satellites",
    "validate_case",
    "validate_direction",
    "validate_cutoff_km",
    "validate_radius_km",
    "validate_quantity",
    "QUANTITIES",
    "summarise",
    "uerror_map",
    "write_map_files",
    "position_users",
    "STAGE_NAME",
    "CHUNK_USERS",
]

#: Perturbation cases of the paper preset; "nominal" gives the XT -> TX round-trip error.
CASES = ("nominal", *PERTURBATION_CASES)
#: Users per ``compute`` call of ``rps-rs map`` and of a sweep (progress granularity; no result depends on it).
CHUNK_USERS = 1024
#: Map quantities: the U-error (world lines) and the S-error (Shapiro emission, Minkowski location).
QUANTITIES = ("u-error", "s-error")
#: Stage name of a map in its directory's manifest.
STAGE_NAME = "uerror-map"
_FLOAT_ARRAYS = ("delta_d_m", "delta_t_m", "jacobian", "tetra_volume")


@dataclass(frozen=True)
class StatusCodes:
    """Meaning of the per-user status integers returned by ``compute``.

    Any value other than these three counts as failed.

    Attributes
    ----------
    ok : int
        One admissible root (default 0).
    other_root_admissible : int
        Solved (nearest root kept) but the other root is admissible too (default 1).
    no_real_solution : int
        Negative discriminant (default 2).
    """

    ok: int = 0
    other_root_admissible: int = 1
    no_real_solution: int = 2


@dataclass(frozen=True)
class MapRun:
    """Where a map was written, its summary, and whether it was skipped as already complete.

    Attributes
    ----------
    out_dir : pathlib.Path
        The map directory.
    summary : dict
        The content of ``summary.json`` (statistics in km, counts, wall times in s).
    skipped : bool
        True if a complete, intact map with the same parameters was found and reused.
    """

    out_dir: Path
    summary: dict
    skipped: bool


def validate_satellites(satellites) -> tuple:
    """Four distinct Galileo satellite numbers (1..27) as a tuple of ints; ValueError otherwise."""
    try:
        sats = list(satellites)
    except TypeError:
        raise ValueError(f"satellites must be four distinct numbers in 1..27, got {satellites!r}") from None
    for s in sats:
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or int(s) not in GALILEO_SATELLITES:
            raise ValueError(f"unknown satellite {s!r}: Galileo satellites are numbered 1..27")
    if len(sats) != 4:
        raise ValueError(f"a map needs exactly four satellites, got {len(sats)}: {sats}")
    if len(set(int(s) for s in sats)) != 4:
        raise ValueError(f"the four satellites must be distinct, got {sats}")
    return tuple(int(s) for s in sats)


def parse_satellites(text: str) -> tuple:
    """``"2,5,20,23"`` -> (2, 5, 20, 23), validated as by :func:`validate_satellites`; ValueError otherwise."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        numbers = [int(p) for p in parts]
    except ValueError:
        raise ValueError(
            f"satellites must be four comma-separated numbers in 1..27, e.g. 2,5,20,23; got {text!r}"
        ) from None
    return validate_satellites(numbers)


def validate_radius_km(radius_km) -> float:
    """The sphere radius in km as float; ValueError unless 0 < radius_km <= 1e12 and finite."""
    r = users.finite_float("radius_km", radius_km)
    if not 0 < r <= users.MAX_RADIUS_M / 1000.0:
        raise ValueError(
            f"radius_km must be positive and finite, 0 < radius_km <= "
            f"{users.MAX_RADIUS_M / 1000.0:g} km, got {radius_km!r}"
        )
    return r


def validate_case(case) -> str:
    """The perturbation case; ValueError unless one of :data:`CASES`."""
    if case not in CASES:
        raise ValueError(f"unknown case {case!r}; valid cases: {', '.join(CASES)}")
    return case


def validate_direction(direction) -> str:
    """The direction convention; ValueError unless one of :data:`DIRECTIONS`."""
    if direction not in DIRECTIONS:
        raise ValueError(f"unknown direction {direction!r}; valid: {', '.join(DIRECTIONS)}")
    return direction


def validate_quantity(quantity, light=None) -> tuple[str, Light]:
    """The map quantity and its light; ValueError for an unknown quantity or light, or an S-error on Minkowski light.

    The S-error's light defaults to ``"shapiro"`` (the Earth's delay); the U-error's to ``"minkowski"``.
    """
    if quantity not in QUANTITIES:
        raise ValueError(f"unknown quantity {quantity!r}; valid: {', '.join(QUANTITIES)}")
    lt = as_light("shapiro" if light is None and quantity == "s-error" else light)
    if quantity == "s-error" and lt.is_minkowski:
        raise ValueError(
            "quantity s-error locates with Minkowski light the emission coordinates of Shapiro light: "
            "light must be shapiro, got minkowski"
        )
    return quantity, lt


def _light_extras(quantity: str, light: Light) -> dict:
    """Summary and manifest keys of a non-default map (none for the U-error on Minkowski light)."""
    if quantity == "u-error" and light.is_minkowski:
        return {}
    return {"quantity": quantity, **light.describe()}


def validate_cutoff_km(cutoff_km) -> float | None:
    """None or a positive finite cut-off in km; ValueError otherwise."""
    if cutoff_km is None:
        return None
    if isinstance(cutoff_km, bool) or not isinstance(cutoff_km, (int, float, np.number)):
        raise ValueError(f"cutoff_km must be a positive finite number of km or None, got {cutoff_km!r}")
    c = float(cutoff_km)
    if not (math.isfinite(c) and c > 0):
        raise ValueError(f"cutoff_km must be positive and finite (0 < cutoff_km < inf), got {cutoff_km!r}")
    return c


def _check_result(result, n: int, codes: StatusCodes) -> dict:
    if not isinstance(result, Mapping):
        raise RpsError(f"compute must return a mapping of arrays, got {type(result).__name__}")
    missing = [k for k in (*_FLOAT_ARRAYS, "status") if k not in result]
    if missing:
        raise RpsError(f"compute result lacks {', '.join(missing)}")
    out = {}
    for key in _FLOAT_ARRAYS:
        a = np.asarray(result[key])
        if a.shape != (n,) or a.dtype.kind != "f":
            raise RpsError(f"compute result {key} must be float of shape ({n},), got {a.dtype} {a.shape}")
        out[key] = a.astype(np.float64)
    status = np.asarray(result["status"])
    if status.shape != (n,) or status.dtype.kind not in "iu":
        raise RpsError(f"compute result status must be integers of shape ({n},), got {status.dtype} {status.shape}")
    out["status"] = status.astype(np.int32)
    solved = np.isin(out["status"], (codes.ok, codes.other_root_admissible))
    bad = solved & ~np.isfinite(out["delta_d_m"])
    if bad.any():
        raise RpsError(f"compute returned a non-finite delta_d_m for {int(bad.sum())} users marked solved")
    return out


def summarise(arrays: Mapping, codes: StatusCodes = StatusCodes()) -> dict:
    """Delta_d statistics and status counts of a map.

    Parameters
    ----------
    arrays : mapping
        ``delta_d_m`` (N,) metres and ``status`` (N,) integers.
    codes : StatusCodes, optional
        Meaning of the status integers.

    Returns
    -------
    dict
        ``delta_d_km_min``, ``delta_d_km_median``, ``delta_d_km_max`` (km, over finite values;
        None if there are none), ``n_other_root_admissible``, ``n_no_real_solution``, ``n_failed``.
    """
    d = np.asarray(arrays["delta_d_m"], dtype=np.float64)
    status = np.asarray(arrays["status"])
    finite = d[np.isfinite(d)] / 1000.0
    known = (codes.ok, codes.other_root_admissible, codes.no_real_solution)
    return {
        "delta_d_km_min": float(finite.min()) if finite.size else None,
        "delta_d_km_median": float(np.median(finite)) if finite.size else None,
        "delta_d_km_max": float(finite.max()) if finite.size else None,
        "n_other_root_admissible": int(np.sum(status == codes.other_root_admissible)),
        "n_no_real_solution": int(np.sum(status == codes.no_real_solution)),
        "n_failed": int(np.sum(~np.isin(status, known))),
    }


def _solver_tag(compute, build_worldlines) -> str:
    names = [
        f"{getattr(f, '__module__', '?')}.{getattr(f, '__qualname__', type(f).__name__)}"
        for f in (build_worldlines, compute)
    ]
    return f"rps_rs {__version__}: " + " + ".join(names)


@outputs.signals_as_keyboard_interrupt()  # the whole call runs with SIGTERM mapped to KeyboardInterrupt
def uerror_map(
    nside,
    radius_km,
    t_hours,
    satellites,
    case,
    direction,
    cutoff_km,
    out_dir,
    compute: Callable,
    *,
    build_worldlines: Callable,
    codes: StatusCodes = StatusCodes(),
    chunk_size: int | None = None,
    on_chunk: Callable[[int, int], None] | None = None,
    pdf: bool = False,
    solver_tag: str | None = None,
    epoch: str | None = None,
    quantity: str = "u-error",
    light=None,
) -> MapRun:
    """Compute and write one U-error (or S-error) map (see the module docstring for the callables and files).

    Parameters
    ----------
    nside : int
        HEALPix Nside, a power of two in 1..1024 (12 nside^2 users).
    radius_km : float
        Radius of the users' sphere, km.
    t_hours : float
        Users' coordinate time after the epoch, hours.
    satellites : sequence of int
        Four distinct Galileo satellite numbers 1..27.
    case : str
        Perturbation case (one of :data:`CASES`).
    direction : {"paper", "receiver"}
        Passed through to ``compute``.
    cutoff_km : float or None
        Pixels above it are grey in the image, km (None: no cut-off).
    out_dir : str or pathlib.Path
        Map directory (created if missing).
    compute : callable
        ``compute(events_dd, worldlines, direction) -> mapping`` of (N,) arrays.
    build_worldlines : callable
        ``build_worldlines(satellites=..., case=..., t_hours=...) -> object``.
    codes : StatusCodes, optional
        Meaning of the status integers ``compute`` returns.
    chunk_size : int or None, optional
        Users per ``compute`` call (None: all at once).
    on_chunk : callable or None, optional
        ``on_chunk(done, total)``, called after each chunk.
    pdf : bool, optional
        Also write ``map.pdf``.
    solver_tag : str or None, optional
        Identifies the solver in the manifest (default: the callables' qualified names),
        so another solver never reuses a map.
    epoch : str or None, optional
        The world lines' epoch when it is not the preset's (recorded in ``summary.json`` and the
        image title; the solvers themselves carry it). None: the preset's, recorded nowhere.
    quantity : {"u-error", "s-error"}, optional
        The U-error (default), or the S-error: Delta_d of a receiver that locates itself with
        Minkowski light (TX) from emission coordinates made with Shapiro light (XT), both on the
        case's world lines. Files as for the U-error; the summary adds ``quantity``, ``light``
        and ``shapiro_bodies``.
    light : str or rps_rs.positioning.light.Light or None, optional
        The light of the positioning: ``"minkowski"`` (default for the U-error) or
        ``"shapiro"`` (default for the S-error), or a Light with its bodies.

    Returns
    -------
    MapRun

    Raises
    ------
    ValueError
        Before any work: unknown or duplicate satellites or not exactly four, an Nside that is
        not a power of two, a radius that is not positive and finite, a non-finite time, an
        unknown case, direction, quantity or light, a bad cut-off or chunk size.
    rps_rs.OutputError
        If ``out_dir`` cannot be created or written or lacks space (before any work).
    rps_rs.RpsError
        If ``compute`` breaks its contract.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; no partial file is left.
    """
    sats = validate_satellites(satellites)
    n_side = users.validate_nside(nside)
    r_km = validate_radius_km(radius_km)
    hours = users.validate_t_hours(t_hours)
    case = validate_case(case)
    direction = validate_direction(direction)
    cutoff = validate_cutoff_km(cutoff_km)
    quantity, light_ = validate_quantity(quantity, light)
    extras = _light_extras(quantity, light_)
    if chunk_size is not None and (isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1):
        raise ValueError(f"chunk_size must be a positive integer or None, got {chunk_size!r}")
    if not callable(compute) or not callable(build_worldlines):
        raise TypeError("compute and build_worldlines must be callables")
    npix = 12 * n_side * n_side
    job = stages.JobDir(out_dir, min_free_bytes=npix * 8 * 8 + 16 * 2**20)
    params = {
        "nside": n_side,
        "radius_km": r_km,
        "t_hours": hours,
        "satellites": list(sats),
        "case": case,
        "direction": direction,
        "cutoff_km": cutoff,
        "pdf": bool(pdf),
        "codes": asdict(codes),
        "solver": solver_tag or _solver_tag(compute, build_worldlines),
        **extras,
    }
    if job.is_complete(STAGE_NAME, params):
        return MapRun(job.path, json.loads((job.path / "summary.json").read_text()), True)

    crowd = users.healpix_users(n_side, r_km * 1000.0, hours)
    t0 = time.perf_counter()
    worldlines = build_worldlines(satellites=sats, case=case, t_hours=hours)
    worldlines_wall_s = time.perf_counter() - t0
    arrays, wall_s = position_users(
        crowd.events_dd,
        worldlines,
        direction,
        compute,
        codes=codes,
        chunk_size=chunk_size,
        on_chunk=on_chunk,
        quantity=quantity if extras else None,
        light=light_,
    )

    summary = summarise(arrays, codes)
    summary.update(
        nside=n_side,
        radius_km=r_km,
        t_hours=hours,
        satellites=list(sats),
        case=case,
        wall_s=wall_s,
        worldlines_wall_s=worldlines_wall_s,
        direction=direction,
        cutoff_km=cutoff,
        n_users=npix,
        status_codes=asdict(codes),
        **extras,
    )
    label = "S-error Δ_d (km)" if quantity == "s-error" else "Δ_d (km)"
    title = files.map_title(label, t_hours=hours, radius_km=r_km, satellites=sats, case=case)
    if epoch is not None:  # only a non-preset epoch is recorded, so the preset's files keep their bytes
        summary["epoch"] = epoch
        title += f"   epoch {epoch}"
    # world lines of another metric than the paper's say so (the paper's maps keep their files)
    choice = getattr(worldlines, "metric", None)
    if isinstance(choice, MetricChoice):
        summary.update(choice.summary_items())
        title += choice.title_suffix()
    job.run_stage(STAGE_NAME, params, lambda st: write_map_files(st, arrays, summary, title, cutoff, pdf))
    return MapRun(job.path, summary, False)


def position_users(
    events_dd,
    worldlines,
    direction: str,
    compute: Callable,
    *,
    codes: StatusCodes = StatusCodes(),
    chunk_size: int | None = None,
    on_chunk: Callable[[int, int], None] | None = None,
    quantity: str | None = None,
    light=None,
) -> tuple[dict, float]:
    """The positioning step of :func:`uerror_map`: ``compute`` over blocks of users, checked and joined.

    Parameters
    ----------
    events_dd : numpy.ndarray, shape (N, 4, 2)
        User events, metres, double-double.
    worldlines : object
        From ``build_worldlines``.
    direction : {"paper", "receiver"}
        Passed through to ``compute``.
    compute : callable
        ``compute(events_dd, worldlines, direction) -> mapping`` of (n,) arrays.
    codes : StatusCodes, optional
        Meaning of the status integers.
    chunk_size : int or None, optional
        Users per ``compute`` call (None: all at once).
    on_chunk : callable or None, optional
        ``on_chunk(done, total)`` after each block.
    quantity : str or None, optional
        A validated quantity of a non-default map, passed on as ``compute(..., quantity=, light=)``;
        None (the U-error on Minkowski light): ``compute`` gets the three arguments alone.
    light : rps_rs.positioning.light.Light or None, optional
        The validated light passed on with ``quantity``.

    Returns
    -------
    arrays : dict
        ``delta_d_m``, ``delta_t_m``, ``jacobian``, ``tetra_volume`` (float64) and ``status`` (int32), (N,).
    wall_s : float
        Time spent in ``compute``, s.

    Raises
    ------
    rps_rs.RpsError
        If ``compute`` breaks its contract.
    """
    npix = len(events_dd)
    step = npix if chunk_size is None else chunk_size
    parts, wall_s = [], 0.0
    for start in range(0, npix, step):
        stop = min(npix, start + step)
        t0 = time.perf_counter()
        if quantity is None:
            part = compute(events_dd[start:stop], worldlines, direction)
        else:
            part = compute(events_dd[start:stop], worldlines, direction, quantity=quantity, light=light)
        wall_s += time.perf_counter() - t0
        parts.append(_check_result(part, stop - start, codes))
        if on_chunk is not None:
            on_chunk(stop, npix)
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}, wall_s


def write_map_files(st: stages.Stage, arrays: Mapping, summary: dict, title: str, cutoff, pdf: bool) -> None:
    """Write one map's files into its stage: the arrays, FITS, Mollweide image(s) and, last, the summary.

    Parameters
    ----------
    st : rps_rs.io.stages.Stage
        The map's stage.
    arrays : mapping
        ``delta_d_m``, ``delta_t_m``, ``jacobian``, ``tetra_volume``, ``status`` and any further
        per-pixel arrays, each written as ``<key>.npy`` (RING order).
    summary : dict
        Written as ``summary.json``, with ``n_above_cutoff`` added.
    title : str
        Image title.
    cutoff : float or None
        Grey above it, km.
    pdf : bool
        Also write ``map.pdf``.
    """
    for key, values in arrays.items():
        st.save_npy(f"{key}.npy", values)
    d_km = np.asarray(arrays["delta_d_m"]) / 1000.0
    st.write("delta_d_km.fits", lambda tmp: files.write_fits_map(tmp, d_km, unit="km", column_name="DELTA_D"))
    with style.figure_style():
        fig, shown = files.mollweide_figure(d_km, title=title, unit="km", cutoff=cutoff)
        try:
            st.write("map.png", lambda tmp: style.save_png(fig, tmp))
            if pdf:
                st.write("map.pdf", lambda tmp: style.save_pdf(fig, tmp))
        finally:
            style.pyplot().close(fig)
    summary["n_above_cutoff"] = shown["n_above_cutoff"]
    st.write_json("summary.json", summary)
