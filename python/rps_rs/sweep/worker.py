"""One map of a sweep, computed exactly as ``rps-rs map`` computes it (the map pipeline, no files).

:func:`plan_map` validates a map the way ``rps-rs map`` does, before any work;
:func:`compute_map` runs on a Dask worker (or in this process) and returns the
per-pixel arrays. Sphere maps with four fixed satellites go through
:func:`rps_rs.maps.pipeline.position_users` with the real solvers
(:class:`rps_rs.maps.solvers.RealSolvers`, same chunking); in-view maps through
:class:`rps_rs.maps.in_view.InViewPlan`. So ``ds.delta_d_m.sel(...)`` of the
store equals ``delta_d_m.npy`` of the matching ``rps-rs map`` run bit for bit.

World lines are integrated once per key (:func:`worldlines_of`) and handed to
every map with that key (on Dask as a shared task result, pickled once per
worker that needs it; serially from a cache, see :data:`INTEGRATIONS`):

* sphere maps: (epoch, case, satellites, span), the span being the preset's two
  periods for every time inside them, so one integration serves a whole day;
* in-view maps: (epoch, case, candidates, users' time + 1 s), as
  ``rps-rs map --surface/--select`` integrates to the users' time.
"""

from __future__ import annotations

from collections import Counter, OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..maps import users
from ..maps.in_view import InViewPlan, plan_in_view_map
from ..maps.pipeline import CHUNK_USERS, position_users, validate_direction, validate_radius_km
from ..maps.solvers import MAP_STATUS_CODES, RealSolvers
from ..worldlines.metric import metric_choice
from .config import SweepConfig
from .grid import MapSpec

__all__ = ["SpherePlan", "plan_map", "worldlines_of", "compute_map", "INTEGRATIONS", "VARIABLES", "IN_VIEW_VARIABLES"]

#: Per-pixel variables of every map, with their dtypes.
VARIABLES = {
    "delta_d_m": np.float64,
    "delta_t_m": np.float64,
    "jacobian": np.float64,
    "tetra_volume": np.float64,
    "status": np.int32,
}
#: Further variables of in-view maps (``chosen`` has a trailing axis of the four slots).
IN_VIEW_VARIABLES = {"n_visible": np.int16, "chosen": np.int32}
#: World-line sets integrated in this process, by key (a test and the benchmark read it).
INTEGRATIONS: Counter = Counter()
_LINES: OrderedDict = OrderedDict()
_MAX_CACHED = 8


@dataclass(frozen=True)
class SpherePlan:
    """A sphere map with four fixed Galileo satellites (the default ``rps-rs map`` path)."""

    solvers: RealSolvers
    satellites: tuple
    case: str
    t_hours: float
    radius_km: float
    nside: int
    direction: str

    def worldlines_key(self) -> tuple:
        """What the world lines depend on (the solvers carry epoch, rtol and the span)."""
        return ("sphere", self.solvers, self.satellites, self.case)

    def worldlines(self) -> Any:
        """The nominal and perturbed pair (the span is checked against ``t_hours``)."""
        return self.solvers.build_worldlines(satellites=self.satellites, case=self.case, t_hours=self.t_hours)

    def arrays(self, lines) -> dict:
        """The per-pixel arrays, through the map pipeline's positioning step."""
        crowd = users.healpix_users(self.nside, self.radius_km * 1000.0, self.t_hours)
        arrays, _ = position_users(
            crowd.events_dd,
            lines,
            self.direction,
            self.solvers.compute,
            codes=MAP_STATUS_CODES,
            chunk_size=CHUNK_USERS,
        )
        return arrays


def plan_map(config: SweepConfig, spec: MapSpec):
    """Validate one map as ``rps-rs map`` would (before any work).

    Returns
    -------
    SpherePlan or rps_rs.maps.in_view.InViewPlan

    Raises
    ------
    ValueError
        Naming the map's coordinates and the bad value.
    """
    try:
        return _plan(config, spec)
    except ValueError as exc:
        raise ValueError(f"map {spec.label()}: {exc}") from None


def _plan(config: SweepConfig, spec: MapSpec):
    epoch, t_hours, case = spec.value("epoch"), spec.value("t_hours"), spec.value("case")
    if not config.in_view:
        solvers = RealSolvers(epoch=epoch, metric=metric_choice(config.metric, config.zonal, config.bodies)).covering(
            t_hours, case
        )  # the span follows the request, as the CLI
        solvers.validate_t_hours(t_hours, case)
        return SpherePlan(
            solvers=solvers,
            satellites=tuple(config.satellites or ()),
            case=case,
            t_hours=float(t_hours),
            radius_km=validate_radius_km(spec.value("radius_km")),
            nside=users.validate_nside(config.nside),
            direction=validate_direction(config.direction),
        )
    select = spec.value("select") or "fixed"
    fixed = select == "fixed"
    surface = config.height_m is not None
    return plan_in_view_map(
        config.nside,
        t_hours,
        spec.value("constellation"),
        select,
        case,
        config.direction,
        config.cutoff_km,
        surface="wgs84" if surface else None,
        height_m=spec.value("height_m") if surface else 0.0,
        radius_km=spec.value("radius_km"),
        mask_deg=config.mask_deg,
        visibility_on=False,  # as `rps-rs map` without --visibility
        satellites=",".join(str(s) for s in config.satellites or ()) if fixed else None,
        epoch=epoch,
        metric=config.metric,
        zonal=config.zonal,
        bodies=config.bodies,
    )


def worldlines_of(plan):
    """The world lines of a map's plan, integrated now (a Dask task; its result is shared by the maps).

    Their lookup tables are built here too, so that the pickled result carries them and a worker that
    receives it does not build them again for its first map of this key (~20 ms for four satellites).
    """
    lines = plan.worldlines()
    lines.perturbed.build_tables()
    return lines


def _worldlines(plan):
    key = plan.worldlines_key()
    lines = _LINES.get(key)
    if lines is None:
        lines = plan.worldlines()
        INTEGRATIONS[repr(key)] += 1
        _LINES[key] = lines
        while len(_LINES) > _MAX_CACHED:
            _LINES.popitem(last=False)
    else:
        _LINES.move_to_end(key)
        if isinstance(plan, SpherePlan):
            plan.worldlines()  # the span check of this map's time (the pair itself is cached)
    return lines


def compute_map(config: SweepConfig, spec: MapSpec, lines=None) -> dict:
    """The per-pixel arrays of one map (RING order), as ``rps-rs map`` computes them.

    ``lines``: the map's world lines from :func:`worldlines_of` (None: integrated here, once per
    process and key).

    Returns
    -------
    dict
        :data:`VARIABLES` and, for in-view maps, :data:`IN_VIEW_VARIABLES`, each with the dtype listed.
    """
    plan = plan_map(config, spec)
    arrays = plan.arrays(_worldlines(plan) if lines is None else lines)
    names = {**VARIABLES, **(IN_VIEW_VARIABLES if isinstance(plan, InViewPlan) else {})}
    return {k: np.ascontiguousarray(arrays[k], dtype=dtype) for k, dtype in names.items()}
