"""Receivers on the rotating Earth: WGS84 sites, their events in the world lines' frame, visibility.

- :mod:`~rps_rs.receivers.geodetic`: WGS84 latitude, longitude, height -> ITRS (``erfa.gd2gc``).
- :mod:`~rps_rs.receivers.timescales`: ISO 8601 UTC -> TT, and the exact coordinate time t.
- :mod:`~rps_rs.receivers.earth_orientation`: UT1−UTC and polar motion from the IERS
  ``finals2000A.all`` of ``astropy-iers-data`` (offline), linear interpolation.
- :mod:`~rps_rs.receivers.events`: ITRS -> GCRS by IAU 2006/2000A (``erfa.c2t06a``).
- :mod:`~rps_rs.receivers.visibility`: elevation mask and Earth occultation (Rust kernel).
"""

from .earth_orientation import EopTable, eop_table
from .events import ReceiverEvents, receiver_events
from .geodetic import GeodeticSites, geodetic_sites
from .timescales import coordinate_time_dd, parse_utc
from .visibility import ElevationScreen, Visibility, VisibleFrom, elevation_screen, occultation, visibility, visible

__all__ = [
    "receiver_events",
    "ReceiverEvents",
    "geodetic_sites",
    "GeodeticSites",
    "coordinate_time_dd",
    "parse_utc",
    "eop_table",
    "EopTable",
    "visibility",
    "visible",
    "occultation",
    "Visibility",
    "VisibleFrom",
    "elevation_screen",
    "ElevationScreen",
]
