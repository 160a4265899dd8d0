"""Geocentric Moon and Sun states from a JPL SPK kernel (DE421 by default).

The default kernel is ``de421.bsp`` shipped inside the ``skyfield-data``
package, read with ``jplephem``; nothing is downloaded at run time. A user may
pass any other SPK kernel with the same segments (for example ``de440s.bsp``).

Time scales. The epoch is given in UTC. UTC -> TT uses the leap-second table
of ERFA (``pyerfa``, maintained with the IERS bulletins): TT = TAI + 32.184 s,
TAI - UTC from ``erfa.dat``. TDB is taken equal to TT: ``|TDB - TT| < 2 ms``, as
the paper preset fixes (for 2018-12-13 this gives TDB = UTC + 69.184 s). The
kernel is evaluated at a two-part Julian date (whole day + fraction) so that
no precision is lost to a single float64 Julian date (~0.4 us resolution).

Segments (NAIF ids): Moon = (3,301) - (3,399); Sun = (0,10) - (0,3) - (3,399);
for ``bodies=`` of the GCRS metric, Venus = (0,2) - (0,3) - (3,399) (the Venus
barycentre: Venus has no moons), the Mars system = (0,4) - (0,3) - (3,399) and
the Jupiter system = (0,5) - (0,3) - (3,399) (barycentres, with the systems' GM).
Frame: ICRF axes, as stored in the kernel.

Units returned: position in metres and velocity in m/s (SI) by
:func:`geocentric_states`; the Rust integrator converts them to c = 1 units
(metres; velocity as v/c) in double-double.
"""

from __future__ import annotations

import datetime as _dt
import os
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import EphemerisError

__all__ = [
    "PRESET_EPOCH_UTC",
    "default_spk_path",
    "utc_to_tdb_jd",
    "tt_minus_utc_s",
    "Ephemeris",
    "BodyStates",
    "geocentric_states",
    "validate_epoch",
    "planet_terms",
]

#: The paper preset's epoch (tau = 0 <-> t = 0).
PRESET_EPOCH_UTC = "2018-12-13T17:00:00"

_KM = 1000.0
_DAY_S = 86400.0
_MOON_PAIRS = [((3, 301), 1.0), ((3, 399), -1.0)]
_SUN_PAIRS = [((0, 10), 1.0), ((0, 3), -1.0), ((3, 399), -1.0)]
#: Geocentric planets (barycentres of their systems) of ``bodies=``, by name.
_PLANET_PAIRS = {
    name: [((0, bary), 1.0), ((0, 3), -1.0), ((3, 399), -1.0)]
    for name, bary in (("venus", 2), ("mars", 4), ("jupiter", 5))
}


def default_spk_path() -> str:
    """Path of the ``de421.bsp`` shipped by the ``skyfield-data`` package."""
    with warnings.catch_warnings():
        # skyfield-data warns on import when its Earth-orientation file (unused here) is old
        warnings.simplefilter("ignore", RuntimeWarning)
        import skyfield_data

        return os.path.join(skyfield_data.get_skyfield_data_path(), "de421.bsp")


def _parse_utc(epoch) -> _dt.datetime:
    if isinstance(epoch, _dt.datetime):
        d = epoch
    elif isinstance(epoch, str):
        try:
            d = _dt.datetime.fromisoformat(epoch.strip().replace("Z", "+00:00"))
        except ValueError:
            raise ValueError(
                f"epoch {epoch!r} is not an ISO-8601 UTC date-time: expected e.g. '2018-12-13T17:00:00'"
            ) from None
    else:
        raise TypeError(f"epoch must be an ISO-8601 string or a datetime, got {type(epoch).__name__}")
    if d.tzinfo is not None:
        off = d.utcoffset()
        if off != _dt.timedelta(0):
            raise ValueError(f"epoch {epoch!r} has UTC offset {off}: give the epoch in UTC")
        d = d.replace(tzinfo=None)
    return d


def _erfa():
    import erfa

    return erfa


def tt_minus_utc_s(epoch) -> float:
    """TT - UTC in seconds at a UTC epoch (ISO string or datetime): 32.184 s + leap seconds."""
    d = _parse_utc(epoch)
    erfa = _erfa()
    frac = (d.hour * 3600 + d.minute * 60 + d.second + d.microsecond * 1e-6) / _DAY_S
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ERFA's "dubious year" warning for dates near its table's end
        dat = float(erfa.dat(d.year, d.month, d.day, frac))
    return dat + 32.184


def utc_to_tdb_jd(epoch) -> tuple[float, float]:
    """Two-part TDB Julian date (whole, fraction) of a UTC epoch, with TDB = TT.

    ``whole`` is the Julian date of the preceding midnight TT-day boundary
    (ends in .5) and ``fraction`` the remainder in days; their sum is the JD.
    Raises ValueError for an unparseable or out-of-range epoch (before 1960,
    where UTC leap seconds are undefined).
    """
    d = _parse_utc(epoch)
    if d.year < 1960:
        raise ValueError(f"epoch {d.isoformat()} is before 1960: UTC -> TT needs 1960..present")
    erfa = _erfa()
    sec = d.second + d.microsecond * 1e-6
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u1, u2 = erfa.dtf2d("UTC", d.year, d.month, d.day, d.hour, d.minute, sec)
        a1, a2 = erfa.utctai(u1, u2)
        t1, t2 = erfa.taitt(a1, a2)
    # renormalise: whole day boundary + fraction in [0, 1)
    whole = float(np.floor(t1 - 0.5) + 0.5)
    frac = (t1 - whole) + t2
    shift = np.floor(frac)
    return whole + shift, frac - shift


@dataclass(frozen=True)
class BodyStates:
    """Geocentric states at one epoch, SI: positions (3,) metres, velocities (3,) m/s."""

    moon_pos_m: np.ndarray
    moon_vel_m_s: np.ndarray
    sun_pos_m: np.ndarray
    sun_vel_m_s: np.ndarray
    tdb_jd: tuple
    #: (2, 3, 6) signed segment outputs (rows Moon, Sun; up to 3 terms; x, y, z
    #: in km, vx, vy, vz in km/day; unused terms zero), as the kernel gives them.
    #: Summing these exactly (Rust does, in double-double) avoids the float64
    #: rounding of the combined vectors (up to ~3e-5 m for the Sun).
    terms_km: np.ndarray


class Ephemeris:
    """An opened SPK kernel with the Moon and Sun segments the preset needs.

    ``Ephemeris(spk=None)`` opens skyfield-data's DE421. Raises
    :class:`~rps_rs.errors.EphemerisError` when the file is missing,
    corrupt, or lacks a needed segment.
    """

    def __init__(self, spk: str | os.PathLike | None = None):
        from jplephem.spk import SPK

        path = os.fspath(spk) if spk is not None else default_spk_path()
        self.path = path
        if not os.path.isfile(path):
            raise EphemerisError(f"SPK kernel {path!r} not found: pass an existing .bsp file (e.g. de421.bsp)")
        try:
            self._kernel = SPK.open(path)
        except Exception as exc:  # jplephem raises various errors for garbage
            raise EphemerisError(f"SPK kernel {path!r} cannot be read ({type(exc).__name__}: {exc})") from None
        segs: dict[tuple[int, int], Any] = {}
        for s in self._kernel.segments:
            segs.setdefault((s.center, s.target), s)
        self._segments = segs
        needed = {p for p, _ in _MOON_PAIRS + _SUN_PAIRS}
        missing = sorted(needed - set(segs))
        if missing:
            raise EphemerisError(f"SPK kernel {path!r} lacks segments (center, target) {missing}")
        self.start_jd = max(segs[p].start_jd for p in needed)
        self.end_jd = min(segs[p].end_jd for p in needed)

    def span_utc(self) -> tuple[str, str]:
        """Approximate covered span as ISO dates (TDB), for messages."""
        return _jd_to_iso(self.start_jd), _jd_to_iso(self.end_jd)

    def _check(self, jd1: float, jd2: np.ndarray, what: str):
        jd = jd1 + np.asarray(jd2)
        if np.any(jd < self.start_jd) or np.any(jd > self.end_jd):
            lo, hi = self.span_utc()
            bad = float(jd.min() if np.any(jd < self.start_jd) else jd.max())
            raise ValueError(
                f"{what} (TDB JD {bad:.6f}, {_jd_to_iso(bad)}) outside the ephemeris {os.path.basename(self.path)}: "
                f"valid {lo} .. {hi}"
            )

    def _combine(self, pairs, jd1, jd2):
        pos = 0.0
        vel = 0.0
        for key, sign in pairs:
            p, v = self._segments[key].compute_and_differentiate(jd1, jd2)
            pos = pos + sign * np.asarray(p)
            vel = vel + sign * np.asarray(v)
        return pos * _KM, vel * (_KM / _DAY_S)

    def states_at_tdb(self, jd1: float, jd2, what: str = "epoch"):
        """Geocentric Moon and Sun at two-part TDB dates (jd1 scalar, jd2 array of fractions).

        Returns (moon_pos_m, moon_vel_m_s, sun_pos_m, sun_vel_m_s), each (3,) for
        scalar jd2 or (3, N) for an array. Raises ValueError outside the kernel span.
        """
        self._check(jd1, jd2, what)
        mp, mv = self._combine(_MOON_PAIRS, jd1, jd2)
        sp, sv = self._combine(_SUN_PAIRS, jd1, jd2)
        return mp, mv, sp, sv

    def segment_terms(self, jd1: float, jd2: float) -> np.ndarray:
        """(2, 3, 6) signed segment outputs at one two-part TDB date (km, km/day)."""
        terms = np.zeros((2, 3, 6))
        for row, pairs in enumerate((_MOON_PAIRS, _SUN_PAIRS)):
            for j, (key, sign) in enumerate(pairs):
                p, v = self._segments[key].compute_and_differentiate(jd1, jd2)
                terms[row, j, :3] = sign * np.asarray(p)
                terms[row, j, 3:] = sign * np.asarray(v)
        return terms

    def planet_terms(self, names, epoch=PRESET_EPOCH_UTC) -> np.ndarray:
        """(len(names), 3, 6) signed segment outputs of geocentric planets at a UTC epoch (km, km/day).

        Raises :class:`~rps_rs.errors.EphemerisError` when the kernel lacks a planet's segment and
        ValueError for an unknown name or an epoch outside the segment's span.
        """
        jd1, jd2 = utc_to_tdb_jd(epoch)
        terms = np.zeros((len(names), 3, 6))
        for row, name in enumerate(names):
            pairs = _PLANET_PAIRS.get(name)
            if pairs is None:
                raise ValueError(f"unknown planet {name!r}: valid {', '.join(_PLANET_PAIRS)}")
            missing = sorted(key for key, _ in pairs if key not in self._segments)
            if missing:
                raise EphemerisError(
                    f"SPK kernel {self.path!r} does not hold body {name!r}: it lacks segments (center, target) "
                    f"{missing}; bodies it holds: {', '.join(self.bodies_held())}"
                )
            jd = jd1 + jd2
            for key, _ in pairs:
                seg = self._segments[key]
                if not seg.start_jd <= jd <= seg.end_jd:
                    raise ValueError(
                        f"epoch {epoch} (TDB JD {jd:.6f}) outside the {name} segment of "
                        f"{os.path.basename(self.path)}: valid {_jd_to_iso(seg.start_jd)} .. {_jd_to_iso(seg.end_jd)}"
                    )
            for j, (key, sign) in enumerate(pairs):
                pos, vel = self._segments[key].compute_and_differentiate(jd1, jd2)
                terms[row, j, :3] = sign * np.asarray(pos)
                terms[row, j, 3:] = sign * np.asarray(vel)
        return terms

    def bodies_held(self) -> list:
        """The ``bodies=`` names whose segments this kernel holds (the Moon and the Sun always)."""
        held = ["moon", "sun"]
        return held + [n for n, pairs in _PLANET_PAIRS.items() if all(k in self._segments for k, _ in pairs)]

    def geocentric(self, epoch=PRESET_EPOCH_UTC) -> BodyStates:
        """Geocentric Moon and Sun states at a UTC epoch (SI units, plus the raw segment terms)."""
        jd1, jd2 = utc_to_tdb_jd(epoch)
        mp, mv, sp, sv = self.states_at_tdb(jd1, jd2, what=f"epoch {epoch}")
        return BodyStates(mp, mv, sp, sv, (jd1, jd2), self.segment_terms(jd1, jd2))

    def moon_geocentric_after(self, epoch, t_s) -> np.ndarray:
        """DE421 geocentric Moon position (N, 3), metres, at t_s seconds (TDB) after a UTC epoch."""
        return self._geocentric_after(0, epoch, t_s)

    def sun_geocentric_after(self, epoch, t_s) -> np.ndarray:
        """DE421 geocentric Sun position (N, 3), metres, at t_s seconds (TDB) after a UTC epoch."""
        return self._geocentric_after(2, epoch, t_s)

    def _geocentric_after(self, which: int, epoch, t_s) -> np.ndarray:
        jd1, jd2 = utc_to_tdb_jd(epoch)
        t_s = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
        pos = self.states_at_tdb(jd1, jd2 + t_s / _DAY_S, what="sample time")[which]
        return np.asarray(pos).reshape(3, -1).T


def _jd_to_iso(jd: float) -> str:
    base = _dt.datetime(2000, 1, 1, 12)
    try:
        return (base + _dt.timedelta(days=jd - 2451545.0)).strftime("%Y-%m-%d")
    except OverflowError:
        return f"JD {jd}"


_CACHE: dict = {}


def _opened(spk) -> Ephemeris:
    key = os.fspath(spk) if spk is not None else None
    eph = _CACHE.get(key)
    if eph is None:
        eph = Ephemeris(spk)
        _CACHE[key] = eph
    return eph


def geocentric_states(epoch=PRESET_EPOCH_UTC, spk=None) -> BodyStates:
    """Geocentric Moon and Sun states (SI) at a UTC epoch from DE421 or a user SPK file.

    Kernels are opened once per path and cached. Raises ValueError for an
    epoch outside the kernel span and EphemerisError for a missing/corrupt file.
    """
    return _opened(spk).geocentric(epoch)


def validate_epoch(epoch, spk=None) -> str:
    """``epoch`` unchanged if it is an ISO-8601 UTC string inside the kernel's span; ValueError otherwise.

    The check the world lines would make, done before any work (the Moon and Sun are read at the epoch).

    Parameters
    ----------
    epoch : str
        ISO-8601 UTC date-time, e.g. ``"2024-03-20T00:00:00"``.
    spk : str or None, optional
        SPK kernel (None: DE421 from skyfield-data).

    Returns
    -------
    str

    Raises
    ------
    ValueError
        For a string that is no ISO date-time, an offset other than UTC, a date before 1960 or
        outside the kernel.
    """
    if not isinstance(epoch, str):
        raise ValueError(f"epoch {epoch!r} is not an ISO-8601 UTC date-time: expected e.g. '2018-12-13T17:00:00'")
    geocentric_states(epoch, spk)
    return epoch


def planet_terms(names, epoch=PRESET_EPOCH_UTC, spk=None) -> np.ndarray:
    """Signed segment outputs (len(names), 3, 6) of geocentric planets (:meth:`Ephemeris.planet_terms`)."""
    return _opened(spk).planet_terms(list(names), epoch)


def cached_ephemeris(spk=None) -> Ephemeris:
    """The :class:`Ephemeris` of ``spk`` (None: DE421), opened once per path."""
    return _opened(spk)
