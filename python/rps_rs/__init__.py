"""rps-rs: Relativistic Positioning Systems around Earth.

Double-double satellite world lines (nominal circular and perturbed
post-Newtonian geodesics), emission coordinates (XT), location from
emission coordinates (TX) and U-error maps.

Arrays cross the Rust boundary as float64 with points along axis 0:
events ``(N, 4)`` as (t, x, y, z) in metres (c = 1), double-double values as
``(..., 2)`` pairs (hi, lo).

Everything a user needs is importable from here (``from rps_rs import
locate``); the subpackages group it by concept: :mod:`rps_rs.worldlines`,
:mod:`rps_rs.positioning`, :mod:`rps_rs.receivers`, :mod:`rps_rs.maps`, :mod:`rps_rs.paper`,
:mod:`rps_rs.io` and :mod:`rps_rs.cli`. The map names (:func:`uerror_map`,
:class:`RealSolvers`, ...) are imported on first use, so ``import rps_rs``
loads neither matplotlib nor healpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from . import dd
from ._core import WorldLines, __version__
from .errors import ClusterError, EphemerisError, OutputError, RpsError
from .maps.users import HealpixUsers, healpix_users
from .positioning.all_in_view import AllInViewFix, DilutionOfPrecision, dilution_of_precision, locate_all_in_view
from .positioning.emission import EmissionCoordinates, EmissionGeometry, emission_coordinates, emission_geometry
from .positioning.in_view import InViewResult, position_in_view
from .positioning.light import Light, light_model
from .positioning.location import Location, locate, locate_events
from .positioning.selection import Selection, select_best
from .positioning.status import Status
from .positioning.u_error import UErrors, s_errors, u_errors
from .receivers import (
    GeodeticSites,
    ReceiverEvents,
    Visibility,
    coordinate_time_dd,
    geodetic_sites,
    occultation,
    receiver_events,
    visibility,
)
from .receivers.track import TrackRun, receiver_track
from .worldlines.constellations import (
    GALILEO_FS_METADATA,
    GalileoFsReference,
    SatelliteId,
    SatelliteWorldLines,
    circular_orbits,
    constellation_slots,
    nominal_worldlines,
    orbital_elements,
    parse_satellites,
    perturbed_worldlines_for,
    satellite_worldlines,
)
from .worldlines.evaluation import WorldLineSample, evaluate
from .worldlines.orbits import OrbitResult, integrate_orbits, perturbed_worldlines

if TYPE_CHECKING:
    from .maps.in_view import in_view_map
    from .maps.pipeline import MapRun, StatusCodes, uerror_map
    from .maps.solvers import MAP_STATUS_CODES, RealSolvers
    from .sweep.config import SweepConfig, load_config
    from .sweep.runner import SweepRun, run_sweep

__all__ = [
    "__version__",
    # world lines
    "WorldLines",
    "integrate_orbits",
    "perturbed_worldlines",
    "OrbitResult",
    "evaluate",
    "WorldLineSample",
    # constellations: satellites by name (galileo, gps, galileo-fs, gps-sps, walker:I/T/P/F/A_KM)
    "parse_satellites",
    "SatelliteId",
    "constellation_slots",
    "orbital_elements",
    "circular_orbits",
    "nominal_worldlines",
    "perturbed_worldlines_for",
    "satellite_worldlines",
    "SatelliteWorldLines",
    "GalileoFsReference",
    "GALILEO_FS_METADATA",
    # emission coordinates (XT) and the Jacobian geometry
    "emission_coordinates",
    "EmissionCoordinates",
    "emission_geometry",
    "EmissionGeometry",
    # location (TX)
    "locate",
    "locate_events",
    "Location",
    # all in view: least squares from N >= 4, DOPs
    "locate_all_in_view",
    "AllInViewFix",
    "dilution_of_precision",
    "DilutionOfPrecision",
    # U-errors and S-errors (Shapiro emission, Minkowski location)
    "u_errors",
    "s_errors",
    "UErrors",
    # light models (Minkowski, Shapiro)
    "Light",
    "light_model",
    # receivers on the rotating Earth and visibility
    "receiver_events",
    "ReceiverEvents",
    "geodetic_sites",
    "GeodeticSites",
    "coordinate_time_dd",
    "visibility",
    "occultation",
    "Visibility",
    # best 4-tuple selection among the satellites in view
    "select_best",
    "Selection",
    # positioning with the satellites in view (any rule), receiver tracks
    "position_in_view",
    "InViewResult",
    "receiver_track",
    "TrackRun",
    # per-element status codes
    "Status",
    # U-error maps
    "uerror_map",
    "MapRun",
    "StatusCodes",
    "RealSolvers",
    "MAP_STATUS_CODES",
    "healpix_users",
    "HealpixUsers",
    "in_view_map",
    # sweeps of maps on Dask into a Zarr store (the `sweep` extra)
    "load_config",
    "SweepConfig",
    "run_sweep",
    "SweepRun",
    # double-double arithmetic
    "dd",
    # errors
    "RpsError",
    "EphemerisError",
    "OutputError",
    "ClusterError",
]

#: Names imported on first use (their modules load matplotlib): name -> module.
_LAZY = {
    "in_view_map": "maps.in_view",
    "uerror_map": "maps.pipeline",
    "MapRun": "maps.pipeline",
    "StatusCodes": "maps.pipeline",
    "RealSolvers": "maps.solvers",
    "MAP_STATUS_CODES": "maps.solvers",
    "load_config": "sweep.config",
    "SweepConfig": "sweep.config",
    "run_sweep": "sweep.runner",
    "SweepRun": "sweep.runner",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'rps_rs' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
