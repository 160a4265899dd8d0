"""A receiver's track: one Earth-fixed receiver positioned at every epoch of a span.

:func:`receiver_track` places a WGS84 receiver on the rotating Earth
(:func:`~rps_rs.receivers.events.receiver_events`) at the UTC clock times
``start + k * step_s`` (k = 0, 1, ... while within ``hours``; a leap second
inside the span is not inserted), builds the world lines of the requested
constellations (nominal circles, and perturbed geodesics integrated over the
span they need), and positions the receiver at each epoch with the satellites
in view by a selection rule (:func:`~rps_rs.positioning.in_view.position_in_view`).
The world lines' t = 0 is :data:`LEAD_S` seconds before ``start``, so that the
first epoch's signals (emitted ~0.07 s earlier) lie inside the perturbed spans.

The output directory receives ``track.csv`` (one row per epoch), ``track.png``
(Delta_d, ``|J|`` and the number in view against time, tuple changes marked)
and, last, ``summary.json``; all written atomically and recorded in the stage
manifest, so an interrupted run leaves no partial result and a rerun with the
same parameters skips the work.
"""

from __future__ import annotations

import csv
import io
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from ..constants import C_M_S
from ..dd import to_float
from ..io import outputs, stages
from ..positioning.in_view import RULES, InViewResult, check_light_rule, position_in_view, validate_mask_deg
from ..positioning.light import event_time_s, light_model
from ..positioning.u_error import DIRECTIONS
from ..worldlines.constellations import candidate_satellites, orbital_elements, satellite_worldlines
from ..worldlines.metric import metric_choice
from ..worldlines.orbits import CASES as PERTURBATION_CASES
from .events import receiver_events
from .timescales import coordinate_time_dd, utc_after
from .visibility import visible

__all__ = ["TrackRun", "receiver_track", "LEAD_S", "MAX_EPOCHS", "CSV_COLUMNS", "SUMMARY_KEYS"]

#: Seconds between the world lines' t = 0 and the track's first epoch.
LEAD_S = 60.0
#: Largest number of epochs of one track.
MAX_EPOCHS = 1_000_000
#: Epochs per positioning call (progress granularity; no result depends on it).
EPOCHS_PER_CALL = 256
#: Columns of track.csv, in order.
CSV_COLUMNS = ("utc", "t_s", "n_visible", "satellites", "j", "gdop", "delta_d_m", "delta_t_m", "status")
#: Keys of summary.json.
SUMMARY_KEYS = (
    "n_epochs",
    "delta_d_m_min",
    "delta_d_m_median",
    "delta_d_m_max",
    "j_abs_min",
    "j_abs_median",
    "n_visible_min",
    "n_visible_max",
    "select",
    "constellations",
    "mask_deg",
    "case",
    "wall_s",
)
STAGE_NAME = "receiver-track"
CASES = ("nominal", *PERTURBATION_CASES)


@dataclass(frozen=True)
class TrackRun:
    """Where a track was written, its summary, and whether it was skipped as already complete.

    Attributes
    ----------
    out_dir : pathlib.Path
        The track directory.
    summary : dict
        The content of ``summary.json`` (:data:`SUMMARY_KEYS` and a few more).
    skipped : bool
        True if a complete, intact track with the same parameters was reused.
    """

    out_dir: Path
    summary: dict
    skipped: bool


def _positive(name: str, value, upper: float, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number of {unit}, got {value!r}") from None
    if not (math.isfinite(v) and 0 < v <= upper):
        raise ValueError(f"{name}: {value!r} is outside the accepted range (0 < {name} <= {upper:g} {unit})")
    return v


def track_instants(start: str, hours: float, step_s: float) -> list[str]:
    """UTC clock times ``start + k * step_s`` within ``hours`` (ISO 8601, microseconds at most)."""
    n = math.floor(hours * 3600.0 / step_s + 1e-9) + 1
    if n > MAX_EPOCHS:
        raise ValueError(f"hours / step_s: {n} epochs exceed the limit of {MAX_EPOCHS}")
    return [utc_after(start, k * step_s) for k in range(n)]


def _summary(res: InViewResult, select: str, constellations, mask: float, case: str, wall_s: float) -> dict:
    d = res.delta_d_m[np.isfinite(res.delta_d_m)]
    j = np.abs(res.jacobian[np.isfinite(res.jacobian)])

    def stat(a, f):
        return float(f(a)) if a.size else None

    return {
        "n_epochs": len(res.status),
        "delta_d_m_min": stat(d, np.min),
        "delta_d_m_median": stat(d, np.median),
        "delta_d_m_max": stat(d, np.max),
        "j_abs_min": stat(j, np.min),
        "j_abs_median": stat(j, np.median),
        "n_visible_min": int(res.n_visible.min()),
        "n_visible_max": int(res.n_visible.max()),
        "select": select,
        "constellations": list(constellations),
        "mask_deg": mask,
        "case": case,
        "wall_s": wall_s,
    }


def _csv_text(utc, t_s, res: InViewResult, labels) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for k, instant in enumerate(utc):
        used = " ".join(labels[a] for a in np.nonzero(res.used[k])[0])
        w.writerow(
            [
                instant,
                repr(float(t_s[k])),
                int(res.n_visible[k]),
                used,
                repr(float(res.jacobian[k])),
                repr(float(res.gdop[k])),
                repr(float(res.delta_d_m[k])),
                repr(float(res.delta_t_m[k])),
                int(res.status[k]),
            ]
        )
    return buf.getvalue()


def _figure(t_s, res: InViewResult, title: str):
    from ..paper import style

    plt = style.pyplot()
    hours = np.asarray(t_s) / 3600.0
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(hours, res.delta_d_m, color="darkviolet", lw=1)
    axes[0].set_ylabel("Δ_d (m)")
    if np.isfinite(res.delta_d_m).any() and np.nanmin(res.delta_d_m) > 0:
        axes[0].set_yscale("log")
    axes[1].plot(hours, np.abs(res.jacobian), color="green", lw=1)
    axes[1].set_ylabel("|J|")
    axes[2].step(hours, res.n_visible, where="post", color="black", lw=1)
    axes[2].set_ylabel("in view")
    axes[2].set_xlabel("hours after start (TT)")
    changes = np.nonzero(np.any(res.used[1:] != res.used[:-1], axis=1))[0] + 1
    for ax in axes:
        for k in changes:
            ax.axvline(hours[k], color="grey", lw=0.5, alpha=0.5)
    axes[0].set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


@outputs.signals_as_keyboard_interrupt()
def receiver_track(
    latitude_deg,
    longitude_deg,
    height_m,
    start: str,
    hours,
    step_s,
    constellations,
    select: str,
    case: str,
    out_dir,
    *,
    mask_deg=10.0,
    direction: str = "paper",
    satellites=None,
    on_progress: Optional[Callable[[int, int], None]] = None,
    light=None,
    metric: str = "paper",
    zonal: int = 2,
    bodies=(),
) -> TrackRun:
    """Position one Earth-fixed receiver at every epoch of a span and write the track.

    Parameters
    ----------
    latitude_deg, longitude_deg : float
        WGS84 geodetic latitude in [-90, 90] and longitude, degrees.
    height_m : float
        Ellipsoidal height, m, from -1000 up to below the lowest satellite orbit.
    start : str
        ISO 8601 UTC instant of the first epoch.
    hours : float
        Span, hours (0 < hours <= 240).
    step_s : float
        Epoch spacing, s (0 < step_s <= 86400).
    constellations : str or sequence of str
        Candidate constellations (``galileo``, ``gps``, ``galileo-fs``, ``gps-sps``,
        ``walker:I/T/P/F/A_KM``), every slot of each.
    select : str
        One of :data:`~rps_rs.positioning.in_view.RULES`.
    case : str
        Perturbation case of the perturbed world lines (``nominal`` makes Delta_d the
        XT -> TX round trip).
    out_dir : str or pathlib.Path
        Track directory (created if missing).
    mask_deg : float, optional
        Elevation mask, degrees in [0, 90) (default 10).
    direction : {"paper", "receiver"}, optional
        ``paper``: emission coordinates from the nominal lines, location on the perturbed
        ones; ``receiver``: the reverse.
    satellites : str or None, optional
        With ``select="fixed"``: the four satellites (e.g. ``"gps-sps:A1,gps-sps:B2,..."``),
        which are then the only candidates.
    on_progress : callable or None, optional
        ``on_progress(done, total)`` after each block of epochs.
    light : str or rps_rs.positioning.light.Light or None, optional
        The light of XT and TX (default ``"minkowski"``); ``"shapiro"`` or a Light with
        ``bodies=("earth", "sun")`` (the Sun read from DE421 at every epoch) with the rules
        fixed, max-j and min-gdop. The summary then adds ``light`` and ``shapiro_bodies``.
    metric, zonal, bodies : optional
        The metric of the perturbed world lines, as :func:`~rps_rs.worldlines.metric.metric_choice`
        takes them (default the paper's, nothing added).

    Returns
    -------
    TrackRun

    Raises
    ------
    ValueError
        Before any work, for every bad argument (naming it and its valid range), a date
        outside the Earth orientation table, or a span the integrator cannot cover.
    rps_rs.OutputError
        If ``out_dir`` cannot be created or written.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; no partial file is left.
    """
    t_wall = time.perf_counter()
    span_h = _positive("hours", hours, 240.0, "hours")
    step = _positive("step_s", step_s, 86400.0, "s")
    mask = validate_mask_deg(mask_deg)
    if select not in RULES:
        raise ValueError(f"select: unknown rule {select!r}; valid: {', '.join(RULES)}")
    if case not in CASES:
        raise ValueError(f"case: unknown case {case!r}; valid cases: {', '.join(CASES)}")
    choice = metric_choice(metric, zonal, bodies)
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: unknown {direction!r}; valid: {', '.join(DIRECTIONS)}")
    lt = check_light_rule(select, light)
    extras = {} if lt.is_minkowski else lt.describe()
    ids, names, fixed = candidate_satellites(constellations, satellites, fixed=select == "fixed")
    instants = track_instants(start, span_h, step)
    lead = utc_after(instants[0], -LEAD_S)
    # validates the site and every instant against the Earth orientation table before any work
    first = receiver_events(latitude_deg, longitude_deg, height_m, utc=[instants[0], instants[-1]], epoch=lead)
    radii = orbital_elements(ids, lead).radius_m
    site_r = float(np.linalg.norm(first.sites.itrs_m))
    if site_r >= float(np.min(radii)):
        raise ValueError(
            f"height_m: {height_m!r} puts the receiver at {site_r / 1e3:.1f} km from the geocentre, beyond the "
            f"lowest satellite orbit ({float(np.min(radii)) / 1e3:.1f} km): valid heights are -1000 m up to below it"
        )
    params = {
        "latitude_deg": float(latitude_deg),
        "longitude_deg": float(longitude_deg),
        "height_m": float(height_m),
        "start": instants[0],
        "hours": span_h,
        "step_s": step,
        "constellations": names,
        "satellites": [s.name for s in ids] if select == "fixed" else None,
        "select": select,
        "case": case,
        "mask_deg": mask,
        "direction": direction,
        **extras,
        **choice.summary_items(),
    }
    job = stages.JobDir(out_dir, min_free_bytes=len(instants) * 400 + 16 * 2**20)
    if job.is_complete(STAGE_NAME, params):
        import json

        return TrackRun(job.path, json.loads((job.path / "summary.json").read_text()), True)

    tau_end_m = (span_h * 3600.0 + LEAD_S + 1.0) * C_M_S
    lines = satellite_worldlines(ids, lead, case, None if case == "nominal" else tau_end_m, metric=choice)
    labels = [s.name for s in ids]
    parts: list[InViewResult] = []
    t_parts: list[np.ndarray] = []
    # with the Sun's tidal delay and no given position, one epoch per call: the Sun is read at each epoch
    per_sun = not lt.is_minkowski and "sun" in lt.bodies and lt.sun_position_m is None
    per_call = 1 if per_sun else EPOCHS_PER_CALL
    for lo in range(0, len(instants), per_call):
        chunk_utc = instants[lo : lo + per_call]
        rx = receiver_events(latitude_deg, longitude_deg, height_m, utc=chunk_utc, epoch=lead)
        at = lt if not per_sun else light_model(lt.model, lt.bodies, t_s=event_time_s(rx.events_dd), epoch=lead)

        def visible_of(emission: np.ndarray, rx=rx) -> np.ndarray:
            return visible(rx, emission, mask_deg=mask)

        res = position_in_view(
            rx.events_dd, lines, select=select, direction=direction, fixed=fixed, visible_of=visible_of, light=at
        )
        parts.append(res)
        t_parts.append(to_float(coordinate_time_dd(chunk_utc, instants[0])) / C_M_S)
        if on_progress is not None:
            on_progress(min(lo + per_call, len(instants)), len(instants))
    res = InViewResult.concatenate(parts)
    t_s = np.concatenate(t_parts)
    summary = _summary(res, select, names, mask, case, time.perf_counter() - t_wall)
    summary.update(
        latitude_deg=float(latitude_deg),
        longitude_deg=float(longitude_deg),
        height_m=float(height_m),
        start=instants[0],
        hours=span_h,
        step_s=step,
        direction=direction,
        satellites=labels,
        **extras,
        metric=choice.metric,
        zonal=choice.zonal,
        bodies=list(choice.bodies),
    )
    title = (
        f"{float(latitude_deg):.4f}°, {float(longitude_deg):.4f}°, {float(height_m):g} m; "
        f"{', '.join(names)}; {select}; case {case}; mask {mask:g}°"
    ) + choice.title_suffix().replace("   ", "; ")

    def write(st: stages.Stage) -> None:
        from ..paper import style

        st.write_text("track.csv", _csv_text(instants, t_s, res, labels))
        with style.figure_style():
            fig = _figure(t_s, res, title)
            try:
                st.write("track.png", lambda tmp: style.save_png(fig, tmp))
            finally:
                style.pyplot().close(fig)
        st.write_json("summary.json", summary)

    job.run_stage(STAGE_NAME, params, write)
    return TrackRun(job.path, summary, False)
