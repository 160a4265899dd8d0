"""U-error maps with the satellites in view: users on the WGS84 surface or on a sphere, a selection rule.

:func:`in_view_map` places one user at each HEALPix pixel centre (RING):

* ``surface="wgs84"``: the pixel centre (theta, phi) read as geodetic latitude
  90° − theta and longitude phi on the ellipsoid at ``height_m``, fixed to the
  rotating Earth (:func:`~rps_rs.receivers.events.receiver_events`) at the UTC
  instant ``epoch + t_hours``; a satellite is in view above ``mask_deg`` and
  when the WGS84 ellipsoid does not hide it;
* ``surface=None``: the geocentric sphere of ``radius_km`` as in
  :func:`~rps_rs.maps.pipeline.uerror_map`; with ``visibility=True`` only the
  Earth's occultation hides satellites, otherwise every satellite is in view
  (the paper's assumption).

The users are positioned by :func:`~rps_rs.positioning.in_view.position_in_view`
with the candidate satellites of ``constellations`` (or the four of
``satellites`` with ``select="fixed"``). The directory receives the files of
:func:`~rps_rs.maps.pipeline.write_map_files` plus ``n_visible.npy`` (int16)
and ``chosen.npy`` ((N, 4) int32 indices into ``summary["satellites"]``, -1
where no 4-tuple was used), atomically, recorded in the stage manifest.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from typing import Callable, Optional

import healpy as hp
import numpy as np

from ..constants import C_M_S
from ..io import outputs, stages
from ..positioning.in_view import RULES, InViewResult, position_in_view, validate_mask_deg
from ..positioning.status import Status
from ..receivers.events import receiver_events
from ..receivers.timescales import utc_after
from ..receivers.visibility import VisibleFrom, elevation_screen, occultation
from ..worldlines.constellations import candidate_satellites, orbital_elements, satellite_worldlines
from ..worldlines.ephemeris import PRESET_EPOCH_UTC
from ..worldlines.metric import PAPER, MetricChoice, metric_choice
from . import users
from .pipeline import MapRun, summarise, validate_case, validate_cutoff_km, validate_direction, write_map_files
from .solvers import MAP_STATUS_CODES

__all__ = ["SURFACES", "InViewPlan", "plan_in_view_map", "in_view_map", "STAGE_NAME"]

#: Surfaces users can stand on.
SURFACES = ("wgs84",)
STAGE_NAME = "in-view-map"
#: Users per positioning call (progress granularity; no result depends on it).
USERS_PER_CALL = 4096


@dataclass(frozen=True)
class InViewPlan:
    """One in-view map's validated parameters, its world lines and its per-pixel arrays (no files).

    Made by :func:`plan_in_view_map`; :func:`in_view_map` writes what it computes, and a sweep
    (:mod:`rps_rs.sweep`) stores the same arrays.
    """

    nside: int
    t_hours: float
    select: str
    case: str
    direction: str
    cutoff: Optional[float]
    surface: Optional[str]
    height_m: Optional[float]
    radius_km: Optional[float]
    mask_deg: Optional[float]
    visibility: bool
    epoch: str
    utc: str
    names: list
    ids: tuple
    fixed: object
    metric: MetricChoice = PAPER

    def params(self, pdf: bool) -> dict:
        """The stage-manifest parameters (another value never reuses a map)."""
        return {
            "nside": self.nside,
            "t_hours": self.t_hours,
            "utc": self.utc,
            "epoch": self.epoch,
            "surface": self.surface,
            "height_m": self.height_m,
            "radius_km": self.radius_km,
            "constellations": self.names,
            "satellites": [s.name for s in self.ids],
            "select": self.select,
            "case": self.case,
            "direction": self.direction,
            "cutoff_km": self.cutoff,
            "mask_deg": self.mask_deg,
            "visibility": self.visibility,
            "pdf": bool(pdf),
            "codes": asdict(MAP_STATUS_CODES),
            **self.metric.summary_items(),
        }

    def worldlines_key(self) -> tuple:
        """What the world lines depend on: satellites, epoch, case, the span (users' time + 1 s) and the metric."""
        span = None if self.case == "nominal" else (self.t_hours * 3600.0 + 1.0) * C_M_S
        return (tuple(self.ids), self.epoch, self.case, span, self.metric)

    def worldlines(self):
        """The candidates' nominal and perturbed world lines, integrated to the users' time plus 1 s."""
        ids, epoch, case, span, metric = self.worldlines_key()
        return satellite_worldlines(list(ids), epoch, case, span, metric=metric)

    def title(self) -> str:
        """The image title: quantity, time, surface or sphere, rule, constellations, case (and a non-paper metric)."""
        where = f"WGS84 h = {self.height_m:g} m" if self.surface else f"R = {self.radius_km:g} km"
        return (
            f"Δ_d (km)   t = {self.t_hours:g} h   {where}   {self.select} of {', '.join(self.names)}   case {self.case}"
            + self.metric.title_suffix()
        )

    def arrays(self, lines, on_chunk: Optional[Callable[[int, int], None]] = None) -> dict:
        """Position every user with ``lines`` (from :meth:`worldlines`).

        Returns
        -------
        dict
            ``delta_d_m``, ``delta_t_m``, ``jacobian``, ``tetra_volume`` (float64, (N,)), ``status``
            (int32), ``n_visible`` (int16) and ``chosen`` ((N, 4) int32), RING order.
        """
        n_side, hours, mask = self.nside, self.t_hours, float(self.mask_deg or 0.0)  # the mask: surfaces only
        npix = 12 * n_side * n_side
        theta, phi = hp.pix2ang(n_side, np.arange(npix))
        lat, lon = 90.0 - np.degrees(theta), np.degrees(phi)
        r_km = self.radius_km
        sphere = None if r_km is None else users.healpix_users(n_side, r_km * 1000.0, hours).events_dd
        parts = []
        visible_of: Callable[[np.ndarray], np.ndarray]
        candidates_of: Optional[Callable[[np.ndarray], np.ndarray]]
        for lo in range(0, npix, USERS_PER_CALL):
            hi = min(npix, lo + USERS_PER_CALL)
            if sphere is None:
                rx = receiver_events(lat[lo:hi], lon[lo:hi], self.height_m, utc=self.utc, epoch=self.epoch)
                events = rx.events_dd
                visible_of = VisibleFrom(rx, mask)
                # XT only for the satellites above the mask less a margin (results unchanged)
                candidates_of = elevation_screen(rx, mask)
            else:
                events = sphere[lo:hi]

                def occulted(emission, events=events):
                    return occultation(events[:, :, 0] + events[:, :, 1], emission).visible

                visible_of = occulted

                candidates_of = None

            parts.append(
                position_in_view(
                    events,
                    lines,
                    select=self.select,
                    direction=self.direction,
                    fixed=self.fixed,
                    visible_of=visible_of if self.visibility else None,
                    candidates_of=candidates_of,
                )
            )
            if on_chunk is not None:
                on_chunk(hi, npix)
        res = InViewResult.concatenate(parts)
        return {
            "delta_d_m": res.delta_d_m,
            "delta_t_m": res.delta_t_m,
            "jacobian": res.jacobian,
            "tetra_volume": res.tetra_volume,
            "status": res.status.astype(np.int32),
            "n_visible": res.n_visible,
            "chosen": res.chosen,
        }


def plan_in_view_map(
    nside,
    t_hours,
    constellations,
    select: str,
    case: str,
    direction: str,
    cutoff_km,
    *,
    surface: Optional[str] = None,
    height_m: float = 0.0,
    radius_km: Optional[float] = None,
    mask_deg: float = 10.0,
    visibility_on: bool = True,
    satellites=None,
    epoch: str = PRESET_EPOCH_UTC,
    metric: str = "paper",
    zonal: int = 2,
    bodies=(),
) -> InViewPlan:
    """Validate the parameters of :func:`in_view_map` (same names and meaning) before any work.

    Returns
    -------
    InViewPlan

    Raises
    ------
    ValueError
        For every bad argument, naming it and its valid range.
    """
    n_side = users.validate_nside(nside)
    hours = users.validate_t_hours(t_hours)
    if hours <= 0:
        raise ValueError(f"t_hours: {t_hours!r} must be positive (after the epoch)")
    if select not in RULES:
        raise ValueError(f"select: unknown rule {select!r}; valid: {', '.join(RULES)}")
    case = validate_case(case)
    choice = metric_choice(metric, zonal, bodies)
    direction = validate_direction(direction)
    cutoff = validate_cutoff_km(cutoff_km)
    if surface is not None and surface not in SURFACES:
        raise ValueError(f"surface: unknown {surface!r}; valid: {', '.join(SURFACES)}")
    if surface is None and radius_km is None:
        raise ValueError("radius_km: a sphere map needs a radius (or surface='wgs84')")
    mask = validate_mask_deg(mask_deg)
    ids, names, fixed = candidate_satellites(constellations, satellites, fixed=select == "fixed")
    instant = utc_after(epoch, hours * 3600.0, "epoch")
    theta, phi = hp.pix2ang(n_side, [0])
    lat, lon = 90.0 - np.degrees(theta), np.degrees(phi)
    radii = orbital_elements(ids, epoch).radius_m
    if surface is not None:
        probe = receiver_events(lat[:1], lon[:1], height_m, utc=instant, epoch=epoch)  # validates before any work
        if float(np.linalg.norm(probe.sites.itrs_m[0])) >= float(np.min(radii)):
            raise ValueError(f"height_m: {height_m!r} is beyond the lowest satellite orbit")
        r_km: Optional[float] = None
    else:
        assert radius_km is not None  # checked above
        r_km = users.validate_radius_m(float(radius_km) * 1000.0) / 1000.0
    return InViewPlan(
        nside=n_side,
        t_hours=hours,
        select=select,
        case=case,
        direction=direction,
        cutoff=cutoff,
        surface=surface,
        height_m=float(height_m) if surface else None,
        radius_km=r_km,
        mask_deg=mask if surface else None,
        visibility=True if surface else bool(visibility_on),
        epoch=epoch,
        utc=instant,
        names=names,
        ids=tuple(ids),
        fixed=fixed,
        metric=choice,
    )


@outputs.signals_as_keyboard_interrupt()
def in_view_map(
    nside,
    t_hours,
    constellations,
    select: str,
    case: str,
    direction: str,
    cutoff_km,
    out_dir,
    *,
    pdf: bool = False,
    on_chunk: Optional[Callable[[int, int], None]] = None,
    **where,
) -> MapRun:
    """Compute and write one U-error map of users who choose among the satellites in view.

    Parameters
    ----------
    nside : int
        HEALPix Nside, a power of two in 1..1024.
    t_hours : float
        Users' time after ``epoch``, hours (> 0).
    constellations : str or sequence of str
        Candidate constellations (every slot of each); ignored with ``select="fixed"``.
    select : str
        One of :data:`~rps_rs.positioning.in_view.RULES`.
    case : str
        Perturbation case (``nominal`` ... ``all``).
    direction : {"paper", "receiver"}
        Which world lines give the emission coordinates.
    cutoff_km : float or None
        Grey above it in the image, km.
    out_dir : str or pathlib.Path
        Map directory (created if missing).

    The keyword arguments below go on to :func:`plan_in_view_map`, which checks them.

    surface : {"wgs84"} or None, optional
        Users on the ellipsoid (at ``height_m``) instead of a sphere.
    height_m : float, optional
        Ellipsoidal height of the surface users, m (>= -1000).
    radius_km : float or None, optional
        Sphere radius when ``surface`` is None, km.
    mask_deg : float, optional
        Elevation mask of surface users, degrees in [0, 90) (default 10).
    visibility_on : bool, optional
        Sphere users: True hides satellites occulted by the Earth; False sees every one.
    satellites : str or None, optional
        With ``select="fixed"``: the four satellites.
    epoch : str, optional
        ISO UTC epoch of the world lines' t = 0 (default the preset's).
    pdf : bool, optional
        Also write ``map.pdf``.
    on_chunk : callable or None, optional
        ``on_chunk(done, total)`` after each block of users.
    metric, zonal, bodies : optional
        The metric of the perturbed world lines, as :func:`~rps_rs.worldlines.metric.metric_choice`
        takes them (default the paper's, nothing added).

    Returns
    -------
    MapRun

    Raises
    ------
    ValueError
        Before any work, for every bad argument (naming it and its valid range).
    rps_rs.OutputError
        If ``out_dir`` cannot be created or written.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; no partial file is left.
    """
    plan = plan_in_view_map(nside, t_hours, constellations, select, case, direction, cutoff_km, **where)
    n_side, hours, r_km, cutoff = plan.nside, plan.t_hours, plan.radius_km, plan.cutoff
    names, ids = plan.names, plan.ids
    npix = 12 * n_side * n_side
    params = plan.params(pdf)
    job = stages.JobDir(out_dir, min_free_bytes=npix * 8 * 16 + 16 * 2**20)
    if job.is_complete(STAGE_NAME, params):
        return MapRun(job.path, json.loads((job.path / "summary.json").read_text()), True)

    t0 = time.perf_counter()
    lines = plan.worldlines()
    worldlines_wall_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    arrays = plan.arrays(lines, on_chunk=on_chunk)
    wall_s = time.perf_counter() - t0
    status, n_visible = arrays["status"], arrays["n_visible"]
    summary = summarise(arrays, MAP_STATUS_CODES)
    summary.update(
        nside=n_side,
        radius_km=r_km,
        t_hours=hours,
        satellites=[s.name for s in ids],
        case=plan.case,
        wall_s=wall_s,
        worldlines_wall_s=worldlines_wall_s,
        direction=plan.direction,
        cutoff_km=cutoff,
        n_users=npix,
        status_codes=asdict(MAP_STATUS_CODES),
        select=plan.select,
        constellations=names,
        surface=plan.surface,
        height_m=plan.height_m,
        mask_deg=plan.mask_deg,
        utc=plan.utc,
        n_too_few_in_view=int(np.sum(status == Status.TOO_FEW_IN_VIEW)),
        n_visible_min=int(n_visible.min()),
        n_visible_max=int(n_visible.max()),
        **plan.metric.summary_items(),
    )
    title = plan.title()
    job.run_stage(STAGE_NAME, params, lambda st: write_map_files(st, arrays, summary, title, cutoff, pdf))
    return MapRun(job.path, summary, False)
