"""Satellite constellations by name: the paper preset, Galileo and GPS nominal patterns, any Walker pattern.

Every satellite is a circular Schwarzschild world line (``WorldLines.circular``,
the paper's Appendix B) and every one can be perturbed by the integrator of
:mod:`rps_rs.worldlines.orbits`. A satellite is named ``<constellation>:<slot>``:

``galileo``
    The paper preset, 27 slots ``1`` .. ``27`` (Walker 56:27/3/1, R = 29 600 318 m,
    the preset's retrograde formulas unless ``preset_prograde``). A plain number
    means this constellation, so ``"2,5,20,23"`` are the preset's satellites and
    their world lines are the same bits as ``WorldLines.nominal("galileo", ...)``.
``gps``
    The preset's GPS convention, 24 slots ``1`` .. ``24`` (Walker 55:24/6/1,
    R = 26 559 700 m), unchanged.
``galileo-fs``
    The Galileo full-service nominal pattern: Walker 56:24/3/1, semi-major axis
    29 599.8 km, planes A, B, C, slots ``A1`` .. ``C8``, prograde. Plane k
    (A, B, C = 0, 1, 2) has RAAN_k = RAAN_A + 120 deg k and slot s of it the
    argument of latitude u = u_A1 + 45 deg (s - 1) + 15 deg k. RAAN_A and u_A1
    come from a :class:`GalileoFsReference`; the default,
    :data:`GALILEO_FS_METADATA`, is the reference constellation of the
    GSA/EUSPA Galileo satellite metadata ("orbital and technical parameters",
    https://www.gsc-europa.eu/system-service-status/orbital-and-technical-parameters):
    at 2016-11-21T00:00:00 UTC plane A has RAAN 317.632 deg and slot A1
    u = 180.153 deg (the metadata list slot A05 at u = 0.153 deg, A02 at
    225.153 deg and C07 at RAAN 197.632 deg, u = 120.153 deg), propagated to the
    simulation epoch with the metadata's nominal rates dRAAN/dt =
    -0.02764398 deg/day and du/dt = 613.72253566 deg/day. (The same numbers are
    quoted in the Galileo tests of the Principia project,
    astronomy/orbit_analysis_test.cpp, GalileoNominalSlot.)
``gps-sps``
    The 24-slot GPS baseline constellation of the GPS SPS Performance Standard
    (2001, Table 3-1; the copy shipped in ``rps_rs/worldlines/data``):
    inclination 55 deg, radius 26 559.7 km, slots ``A1`` .. ``F4``, each slot's
    RAAN and argument of latitude at 1993-07-01T00:00:00 UTC in J2000 axes,
    prograde; carried to the simulation epoch by the world line's own rate
    (u advances sqrt(GM/R^3) per second of elapsed time, RAAN fixed).
``walker:I/T/P/F/A_KM``
    Any Walker-delta pattern: inclination I deg, T satellites in P planes,
    phasing F, semi-major axis A_KM km; slots ``A1`` ... (planes lettered A, B,
    ..., Z, AA, AB, ...; slots numbered from 1). Plane k has RAAN_k = 360 deg k / P
    and slot j + 1 of it u = 360 deg j / (T / P) + 360 deg F k / T, with the
    reference RAAN 0 and u 0 at the simulation epoch itself. Prograde.

The element sets above fix each orbit at the simulation epoch (tau = t = 0);
from there on the world lines are circular Schwarzschild orbits whose own rate,
Omega = sqrt(GM_earth / R^3) per unit coordinate time, carries them (for
``galileo-fs`` the metadata's rates are used only to bring the reference
pattern from 2016-11-21 to the epoch). Elapsed time between two UTC epochs is
counted in SI seconds (leap seconds included, via TT - UTC).

Element mapping. A circular orbit of inclination i, RAAN Omega and argument of
latitude u at tau = 0 is

    x = R (cos Omega cos u - sin Omega sin u cos i),
    y = R (sin Omega cos u + cos Omega sin u cos i),
    z = R sin u sin i,

which the Appendix B parametrisation (Theta, psi, a0) reproduces with
``prograde=True`` as Theta = -i, psi = -Omega, a0 = u, and with the preset's
retrograde phase law as Theta = 180 deg - i, psi = -Omega, a0 = -u (the same
world line). ``tests/test_constellations.py`` checks both against the formula.

Angles are degrees, lengths metres unless a name says ``_km``, proper times
metres (c = 1).
"""

from __future__ import annotations

import csv
import datetime as _dt
import decimal
import io
import math
import re
from dataclasses import dataclass
from importlib import resources
from typing import Optional, Sequence, Union

import numpy as np

from .. import _core
from ..constants import C_M_S, GM_EARTH_M3_S2, R_EARTH_M
from .ephemeris import PRESET_EPOCH_UTC, _parse_utc, tt_minus_utc_s
from .metric import PAPER, MetricChoice
from .orbits import CASES, DEFAULT_RTOL, integrate_orbits

__all__ = [
    "CONSTELLATIONS",
    "SatelliteId",
    "WalkerPattern",
    "GalileoFsReference",
    "GALILEO_FS_METADATA",
    "GPS_SPS_EPOCH_UTC",
    "GPS_SPS_RADIUS_M",
    "GALILEO_FS_RADIUS_M",
    "OrbitElements",
    "CircularOrbits",
    "SatelliteWorldLines",
    "parse_satellites",
    "constellation_slots",
    "orbital_elements",
    "circular_orbits",
    "nominal_worldlines",
    "perturbed_worldlines_for",
    "satellite_worldlines",
    "proper_period_m",
    "gps_sps_table",
]

#: Named constellations (``walker:I/T/P/F/A_KM`` patterns besides).
CONSTELLATIONS = ("galileo", "gps", "galileo-fs", "gps-sps")
#: The paper preset's constellations (world lines from ``WorldLines.nominal``).
_PRESET_SIZES = {"galileo": 27, "gps": 24}
#: Epoch of the GPS SPS Performance Standard's slot table (Table 3-1).
GPS_SPS_EPOCH_UTC = "1993-07-01T00:00:00"
#: Semi-major axis of the GPS SPS baseline constellation, m.
GPS_SPS_RADIUS_M = 26_559_700.0
#: Inclination of the GPS SPS baseline constellation, deg.
GPS_SPS_INCLINATION_DEG = 55.0
#: Semi-major axis of the Galileo full-service nominal slots, m (GSA/EUSPA metadata).
GALILEO_FS_RADIUS_M = 29_599_800.0
_GPS_SPS_CSV = "gps-baseline-24-slots.csv"

_SLOT = re.compile(r"^([A-Za-z]+)0*([0-9]+)$")
# 40 significant digits for the epoch propagation (the result is rounded once to float64)
_CTX = decimal.Context(prec=40)
_PI = decimal.Decimal("3.141592653589793238462643383279502884197")


# -- names -------------------------------------------------------------------
@dataclass(frozen=True)
class SatelliteId:
    """One satellite: a constellation and a slot in it.

    Attributes
    ----------
    constellation : str
        ``"galileo"``, ``"gps"``, ``"galileo-fs"``, ``"gps-sps"`` or a canonical
        ``"walker:I/T/P/F/A_KM"``.
    slot : str
        ``"1"`` .. for the preset constellations, ``"A1"`` .. for the others.
    """

    constellation: str
    slot: str

    @property
    def name(self) -> str:
        """``"<constellation>:<slot>"``, e.g. ``"gps-sps:A1"`` (parsed back by :func:`parse_satellites`)."""
        return f"{self.constellation}:{self.slot}"

    @property
    def is_preset(self) -> bool:
        """True for the paper preset's ``galileo`` and ``gps`` (numbered satellites)."""
        return self.constellation in _PRESET_SIZES

    @property
    def label(self) -> str:
        """The world line's label: the preset's ``"galileo-2"`` for preset satellites, else :attr:`name`."""
        return f"{self.constellation}-{self.slot}" if self.is_preset else self.name

    def __str__(self) -> str:
        return self.name


def _plane_letters(k: int) -> str:
    """0 -> A, 25 -> Z, 26 -> AA, ... (spreadsheet columns)."""
    s = ""
    k += 1
    while k:
        k, r = divmod(k - 1, 26)
        s = chr(ord("A") + r) + s
    return s


def _plane_index(letters: str) -> int:
    k = 0
    for ch in letters.upper():
        k = 26 * k + (ord(ch) - ord("A") + 1)
    return k - 1


def _number_text(x: float) -> str:
    """Shortest round-trip text of a float, without a trailing ``.0``."""
    s = repr(float(x))
    return s[:-2] if s.endswith(".0") else s


@dataclass(frozen=True)
class WalkerPattern:
    """A Walker-delta pattern I:T/P/F on circles of radius ``semi_major_axis_km``.

    Attributes
    ----------
    inclination_deg : float
        0 <= I <= 180.
    total : int
        T satellites, a multiple of ``planes``.
    planes : int
        P >= 1 planes.
    phasing : int
        F, 0 <= F < P.
    semi_major_axis_km : float
        Orbit radius, km, above the Earth's equatorial radius (6378.137 km).
    """

    inclination_deg: float
    total: int
    planes: int
    phasing: int
    semi_major_axis_km: float

    def __post_init__(self) -> None:
        i, t, p, f, a = (self.inclination_deg, self.total, self.planes, self.phasing, self.semi_major_axis_km)
        if not (math.isfinite(i) and 0.0 <= i <= 180.0):
            raise ValueError(f"Walker inclination {i!r} deg invalid: valid 0 <= I <= 180")
        if p < 1:
            raise ValueError(f"Walker planes P = {p} invalid: valid P >= 1")
        if t < 1 or t % p != 0:
            raise ValueError(f"Walker total T = {t} invalid: valid a positive multiple of P = {p}")
        if not 0 <= f < p:
            raise ValueError(f"Walker phasing F = {f} invalid: valid 0 <= F < P = {p}")
        if not (math.isfinite(a) and a * 1000.0 > R_EARTH_M):
            raise ValueError(
                f"Walker semi-major axis {a!r} km invalid: valid finite A_KM > R_earth = {R_EARTH_M / 1000.0} km"
            )

    @classmethod
    def from_spec(cls, text: str) -> WalkerPattern:
        """Parse ``"I/T/P/F/A_KM"`` (e.g. ``"56/24/3/1/29599.8"``).

        Raises
        ------
        ValueError
            For a malformed text or values outside the valid ranges.
        """
        parts = text.split("/")
        form = "walker:I/T/P/F/A_KM, e.g. walker:56/24/3/1/29599.8"
        if len(parts) != 5:
            raise ValueError(f"Walker pattern {text!r} invalid: expected 5 values, {form}")
        try:
            i, a = float(parts[0]), float(parts[4])
        except ValueError:
            raise ValueError(f"Walker pattern {text!r}: I and A_KM must be numbers, {form}") from None
        try:
            t, p, f = (int(parts[1]), int(parts[2]), int(parts[3]))
        except ValueError:
            raise ValueError(f"Walker pattern {text!r}: T, P and F must be integers, {form}") from None
        return cls(i, t, p, f, a)

    @property
    def name(self) -> str:
        """Canonical constellation name, ``"walker:I/T/P/F/A_KM"``."""
        return (
            f"walker:{_number_text(self.inclination_deg)}/{self.total}/{self.planes}/{self.phasing}/"
            f"{_number_text(self.semi_major_axis_km)}"
        )

    @property
    def per_plane(self) -> int:
        """Satellites per plane, T / P."""
        return self.total // self.planes

    def slots(self) -> list:
        """Slot names plane by plane: ``A1 .. A<T/P>, B1 ..``."""
        return [f"{_plane_letters(k)}{j + 1}" for k in range(self.planes) for j in range(self.per_plane)]

    def plane_and_index(self, slot: str) -> Optional[tuple]:
        """(k, j) of a slot name (plane 0-based, in-plane index 0-based), or None if there is no such slot."""
        m = _SLOT.match(slot)
        if m is None:
            return None
        k, j = _plane_index(m.group(1)), int(m.group(2)) - 1
        if 0 <= k < self.planes and 0 <= j < self.per_plane:
            return k, j
        return None

    def raan_and_u_deg(self, k: int, j: int, raan0_deg: float = 0.0, u0_deg: float = 0.0) -> tuple:
        """RAAN_k = RAAN0 + 360 k / P and u = u0 + 360 j / (T/P) + 360 F k / T, degrees, in [0, 360)."""
        raan = raan0_deg + 360.0 * k / self.planes
        u = u0_deg + 360.0 * j / self.per_plane + 360.0 * self.phasing * k / self.total
        return raan % 360.0, u % 360.0


#: The Galileo full-service pattern (the RAAN and phase of its plane A slot 1 are set separately).
GALILEO_FS_PATTERN = WalkerPattern(56.0, 24, 3, 1, GALILEO_FS_RADIUS_M / 1000.0)


@dataclass(frozen=True)
class GalileoFsReference:
    """Where the ``galileo-fs`` pattern stands: plane A's RAAN and slot A1's argument of latitude at an epoch.

    Attributes
    ----------
    epoch_utc : str
        ISO-8601 UTC epoch of the two angles.
    raan_a_deg : float
        Right ascension of plane A's ascending node at ``epoch_utc``, deg.
    u_a1_deg : float
        Argument of latitude of slot A1 at ``epoch_utc``, deg.
    raan_rate_deg_per_day : float
        dRAAN/dt used to carry the pattern from ``epoch_utc`` to the simulation epoch, deg/day.
    u_rate_deg_per_day : float
        du/dt used likewise, deg/day.

    To place plane A and slot A1 at chosen angles at the simulation epoch itself,
    give that epoch as ``epoch_utc`` (the rates then do not matter).
    """

    epoch_utc: str = "2016-11-21T00:00:00"
    raan_a_deg: float = 317.632
    u_a1_deg: float = 180.153
    raan_rate_deg_per_day: float = -0.02764398
    u_rate_deg_per_day: float = 613.72253566

    def at(self, epoch) -> tuple:
        """(RAAN_A, u_A1) in degrees, in [0, 360), at a UTC epoch (ISO string or datetime)."""
        elapsed = _elapsed_s(self.epoch_utc, epoch)
        with decimal.localcontext(_CTX):
            days = elapsed / 86400
            raan = _dec(self.raan_a_deg) + _dec(self.raan_rate_deg_per_day) * days
            u = _dec(self.u_a1_deg) + _dec(self.u_rate_deg_per_day) * days
            return _deg_mod(raan), _deg_mod(u)


#: The default: the GSA/EUSPA Galileo metadata reference constellation (2016-11-21, nominal rates).
GALILEO_FS_METADATA = GalileoFsReference()


def _dec(x: float) -> decimal.Decimal:
    """The exact decimal value of the shortest text of a float (``0.153`` is 0.153)."""
    return decimal.Decimal(repr(float(x)))


def _elapsed_s(start, end) -> decimal.Decimal:
    """SI seconds from UTC epoch ``start`` to ``end`` (leap seconds counted, via TT - UTC), as a Decimal."""
    a, b = _parse_utc(start), _parse_utc(end)
    d = b - a
    with decimal.localcontext(_CTX):
        s = decimal.Decimal(d.days * 86400 + d.seconds) + decimal.Decimal(d.microseconds) / 1_000_000
        return s + (_dec(tt_minus_utc_s(b)) - _dec(tt_minus_utc_s(a)))


def _deg_mod(x: decimal.Decimal) -> float:
    """x modulo 360, rounded once to float64, in [0, 360)."""
    r = float(_CTX.remainder(x, decimal.Decimal(360)))
    r = r + 360.0 if r < 0 else r
    return 0.0 if r >= 360.0 else r


def _rate_deg_per_s(radius_m: float) -> decimal.Decimal:
    """The circle's own rate sqrt(GM/R^3) per second of coordinate time, deg/s, to 40 digits."""
    with decimal.localcontext(_CTX):
        gm, r = _dec(GM_EARTH_M3_S2), _dec(radius_m)
        return (gm / (r * r * r)).sqrt() * 180 / _PI


# -- the GPS SPS table ----------------------------------------------------------
def gps_sps_table() -> dict:
    """The shipped GPS SPS baseline table: slot -> (raan_deg, arg_latitude_deg) at :data:`GPS_SPS_EPOCH_UTC`."""
    text = resources.files("rps_rs.worldlines").joinpath("data").joinpath(_GPS_SPS_CSV).read_text(encoding="utf-8")
    rows = csv.DictReader(io.StringIO(text))
    return {r["slot"]: (float(r["raan_deg"]), float(r["arg_latitude_deg"])) for r in rows}


def _gps_sps_slots() -> list:
    return list(gps_sps_table())


# -- parsing ------------------------------------------------------------------
def constellation_slots(name: str) -> list:
    """The slot names of a constellation, in order.

    Parameters
    ----------
    name : str
        One of :data:`CONSTELLATIONS` or ``"walker:I/T/P/F/A_KM"``.

    Returns
    -------
    list of str
        ``["1", ..., "27"]`` for ``galileo``, ``["A1", ..., "C8"]`` for ``galileo-fs``, ...

    Raises
    ------
    ValueError
        For an unknown constellation or an invalid Walker pattern.
    """
    name = str(name).strip().lower()
    if name in _PRESET_SIZES:
        return [str(n) for n in range(1, _PRESET_SIZES[name] + 1)]
    if name == "galileo-fs":
        return GALILEO_FS_PATTERN.slots()
    if name == "gps-sps":
        return _gps_sps_slots()
    if name.startswith("walker:"):
        return WalkerPattern.from_spec(name[len("walker:") :]).slots()
    raise ValueError(_unknown_constellation(name))


def _unknown_constellation(name: str) -> str:
    return (
        f"unknown constellation {name!r}: valid {', '.join(CONSTELLATIONS)} or walker:I/T/P/F/A_KM "
        f"(e.g. walker:56/24/3/1/29599.8)"
    )


def _canonical_slot(constellation: str, slot: str) -> str:
    """The canonical slot name, or ValueError listing the valid ones."""
    valid = constellation_slots(constellation)
    s = slot.strip()
    if constellation in _PRESET_SIZES:
        canon = s.lstrip("0") if s.isdigit() else s
    else:
        m = _SLOT.match(s)
        canon = f"{m.group(1).upper()}{int(m.group(2))}" if m else s
    if canon not in valid:
        shown = f"{valid[0]}..{valid[-1]}" if constellation in _PRESET_SIZES else ", ".join(valid)
        raise ValueError(f"unknown {constellation} slot {slot!r}: valid {shown}")
    return canon


def constellation_names(constellations) -> list:
    """Constellation names from ``"galileo-fs,gps-sps"`` (or a sequence), each once; ValueError otherwise.

    Unknown names are reported by :func:`parse_satellites`, which expands them into slots.
    """
    names = [c.strip() for c in (constellations.split(",") if isinstance(constellations, str) else constellations)]
    if not names or any(not n for n in names):
        raise ValueError(f"constellations: expected comma-separated constellation names, got {constellations!r}")
    if len(set(names)) != len(names):
        raise ValueError(f"constellations: each constellation may appear once, got {constellations!r}")
    return names


def candidate_satellites(constellations, satellites=None, *, fixed: bool) -> tuple:
    """The satellites a receiver chooses among, and the four of a fixed choice.

    Parameters
    ----------
    constellations : str, sequence of str or None
        Candidate constellations, every slot of each (ignored when ``fixed``).
    satellites : str or None, optional
        With ``fixed``: exactly four satellites (e.g. ``"gps-sps:A1,gps-sps:B2,..."``).
    fixed : bool
        The four given satellites are used (``select="fixed"``).

    Returns
    -------
    tuple
        ``(ids, names, four)``: the list of :class:`SatelliteId`, the constellation names and,
        with ``fixed``, the indices ``[0, 1, 2, 3]`` of the four (else None).

    Raises
    ------
    ValueError
        For four satellites missing, not four, given without ``fixed``, or bad names.
    """
    if fixed:
        if satellites is None:
            raise ValueError("select fixed needs four satellites (--satellites), e.g. gps-sps:A1,gps-sps:B1,...")
        ids = parse_satellites(satellites)
        if len(ids) != 4:
            raise ValueError(f"select fixed needs exactly four satellites, got {len(ids)}")
        return ids, sorted({s.constellation for s in ids}), [0, 1, 2, 3]
    if satellites is not None:
        raise ValueError("satellites: only used with select fixed (the others choose among the constellations)")
    names = constellation_names(constellations)
    return parse_satellites(",".join(names)), names, None


def parse_satellites(spec: Union[str, Sequence]) -> list:
    """Satellites from a comma-separated list of names.

    Parameters
    ----------
    spec : str or sequence of (str or int)
        Items ``<constellation>:<slot>`` (``gps-sps:A1``, ``galileo-fs:B3``,
        ``walker:56/24/3/1/29599.8:A1``, ``galileo:5``), plain numbers (the
        preset ``galileo``: ``"2,5,20,23"``) or a bare constellation name for
        all its slots (``gps-sps``). Slot names ignore case and leading zeros
        (``a05`` is ``A5``).

    Returns
    -------
    list of SatelliteId
        In the order given.

    Raises
    ------
    ValueError
        For an empty list, an unknown constellation or slot (the message lists
        the valid ones), an invalid Walker pattern or a satellite given twice.
    """
    items = [s.strip() for s in spec.split(",")] if isinstance(spec, str) else [str(s).strip() for s in spec]
    if not items or any(s == "" for s in items):
        raise ValueError(
            f"satellites {spec!r} invalid: expected comma-separated names such as 2,5,20,23 or gps-sps:A1,gps-sps:B2"
        )
    out: list = []
    for item in items:
        for sid in _parse_item(item):
            if sid in out:
                raise ValueError(f"satellite {sid.name} appears twice: each satellite may appear once")
            out.append(sid)
    return out


def _parse_item(item: str) -> list:
    if item.isdigit():
        return [SatelliteId("galileo", _canonical_slot("galileo", item))]
    low = item.lower()
    if low.startswith("walker:"):
        rest = item[len("walker:") :]
        pattern_text, _, slot = rest.partition(":")
        name = WalkerPattern.from_spec(pattern_text).name
    else:
        name, _, slot = low.partition(":")
        if name not in CONSTELLATIONS:
            raise ValueError(_unknown_constellation(name))
        slot = item.partition(":")[2]
    if not slot.strip():
        return [SatelliteId(name, s) for s in constellation_slots(name)]
    return [SatelliteId(name, _canonical_slot(name, slot))]


def _ids(satellites) -> list:
    """Validated satellites from a spec string or a sequence of names, numbers or :class:`SatelliteId`."""
    if isinstance(satellites, str):
        return parse_satellites(satellites)
    return parse_satellites([s.name if isinstance(s, SatelliteId) else s for s in satellites])


# -- elements and the circular-orbit parametrisation ---------------------------------
@dataclass(frozen=True)
class OrbitElements:
    """Circular-orbit elements at the simulation epoch, one entry per satellite.

    Attributes
    ----------
    satellites : tuple of SatelliteId
    radius_m : numpy.ndarray, shape (N,)
        Orbit radius (semi-major axis), m.
    inclination_deg, raan_deg, arg_latitude_deg : numpy.ndarray, shape (N,)
        Inclination i (0..180), right ascension of the ascending node Omega and
        argument of latitude u at tau = 0, deg (GCRS/J2000 axes).
    """

    satellites: tuple
    radius_m: np.ndarray
    inclination_deg: np.ndarray
    raan_deg: np.ndarray
    arg_latitude_deg: np.ndarray


@dataclass(frozen=True)
class CircularOrbits:
    """The Appendix B parameters of circular world lines (``WorldLines.circular``, ``integrate_orbits(circular=)``).

    Attributes
    ----------
    satellites : tuple of SatelliteId
    radius_m, theta_deg, psi_deg, a0_deg : numpy.ndarray, shape (N,)
        Radius (m), plane angles Theta, psi and phase a0 (deg).
    prograde : bool
        The phase law they are meant for: a = a0 + Omega gamma tau (True) or the
        preset's a = a0 - Omega gamma tau (False).
    """

    satellites: tuple
    radius_m: np.ndarray
    theta_deg: np.ndarray
    psi_deg: np.ndarray
    a0_deg: np.ndarray
    prograde: bool

    def rows(self) -> list:
        """``[(radius_m, theta_deg, psi_deg, a0_deg), ...]`` as ``integrate_orbits(circular=...)`` takes them."""
        return [
            (float(r), float(t), float(p), float(a))
            for r, t, p, a in zip(self.radius_m, self.theta_deg, self.psi_deg, self.a0_deg)
        ]

    def worldlines(self) -> _core.WorldLines:
        """The nominal world lines, labelled by satellite."""
        lines = _core.WorldLines.circular(
            self.radius_m.tolist(), self.theta_deg.tolist(), self.psi_deg.tolist(), self.a0_deg.tolist(), self.prograde
        )
        return lines.select(list(range(len(lines))), [s.label for s in self.satellites])


def _preset_elements(sid: SatelliteId, preset_prograde: bool) -> tuple:
    """(radius, i, Omega, u) of a preset satellite, from its (Theta, psi, a0) by the inverse mapping."""
    c, n = sid.constellation, int(sid.slot) - 1
    per_plane, theta, dpsi, dk, radius = (
        (9, 56.0, 120.0, 40.0, 29_600_318.0) if c == "galileo" else (4, 55.0, 60.0, 90.0, 26_559_700.0)
    )
    p, k = divmod(n, per_plane)
    psi, a0 = dpsi * p, dk * k + 360.0 * p / _PRESET_SIZES[c]
    if preset_prograde:  # (Theta, psi, a0) = (-i', psi', a0') with (Theta, psi + 180, a0 + 180) ~ (-Theta, ...)
        return radius, theta, (-psi - 180.0) % 360.0, (a0 + 180.0) % 360.0
    return radius, 180.0 - theta, (-psi) % 360.0, (-a0) % 360.0


def orbital_elements(
    satellites,
    epoch=PRESET_EPOCH_UTC,
    *,
    preset_prograde: bool = False,
    galileo_fs: GalileoFsReference = GALILEO_FS_METADATA,
) -> OrbitElements:
    """Inclination, RAAN and argument of latitude of each satellite at the simulation epoch.

    Parameters
    ----------
    satellites : str or sequence of SatelliteId or str
        As :func:`parse_satellites` reads them.
    epoch : str or datetime.datetime, optional
        ISO-8601 UTC simulation epoch, tau = t = 0 (default the preset's 2018-12-13T17:00:00).
    preset_prograde : bool, optional
        Direction of the preset ``galileo``/``gps`` satellites (default False: the
        preset's literal retrograde formulas, inclination 180 deg - Theta). The
        other constellations are always prograde.
    galileo_fs : GalileoFsReference, optional
        Where the ``galileo-fs`` pattern stands (default :data:`GALILEO_FS_METADATA`).

    Returns
    -------
    OrbitElements
        Angles in degrees in [0, 360) (inclination 0..180); for the preset ones
        the float64 image of the preset's phases.

    Raises
    ------
    ValueError
        For a bad satellite or epoch.
    """
    ids = _ids(satellites)
    rows = []
    fs = None
    gps = None
    for sid in ids:
        c = sid.constellation
        if sid.is_preset:
            rows.append(_preset_elements(sid, preset_prograde))
        elif c == "galileo-fs":
            if fs is None:
                fs = galileo_fs.at(epoch)
            pk = GALILEO_FS_PATTERN.plane_and_index(sid.slot)
            assert pk is not None
            raan, u = GALILEO_FS_PATTERN.raan_and_u_deg(pk[0], pk[1], *fs)
            rows.append((GALILEO_FS_RADIUS_M, GALILEO_FS_PATTERN.inclination_deg, raan, u))
        elif c == "gps-sps":
            if gps is None:
                table = gps_sps_table()
                advance = _CTX.multiply(_rate_deg_per_s(GPS_SPS_RADIUS_M), _elapsed_s(GPS_SPS_EPOCH_UTC, epoch))
                gps = (table, advance)
            raan, u0 = gps[0][sid.slot]
            rows.append((GPS_SPS_RADIUS_M, GPS_SPS_INCLINATION_DEG, raan, _deg_mod(_CTX.add(_dec(u0), gps[1]))))
        else:
            w = WalkerPattern.from_spec(c[len("walker:") :])
            pk = w.plane_and_index(sid.slot)
            assert pk is not None
            raan, u = w.raan_and_u_deg(*pk)
            rows.append((w.semi_major_axis_km * 1000.0, w.inclination_deg, raan, u))
    a = np.array(rows, dtype=np.float64).reshape(-1, 4)
    return OrbitElements(tuple(ids), a[:, 0].copy(), a[:, 1].copy(), a[:, 2].copy(), a[:, 3].copy())


def circular_orbits(
    satellites,
    epoch=PRESET_EPOCH_UTC,
    *,
    prograde: bool = True,
    preset_prograde: bool = False,
    galileo_fs: GalileoFsReference = GALILEO_FS_METADATA,
) -> CircularOrbits:
    """The Appendix B parameters (radius, Theta, psi, a0) of each satellite's circular world line.

    Parameters
    ----------
    satellites, epoch, preset_prograde, galileo_fs
        As :func:`orbital_elements`.
    prograde : bool, optional
        Which phase law the parameters are for (default True, a = a0 + Omega gamma tau:
        Theta = -i, psi = -Omega, a0 = u); False gives the same world lines under the
        preset's a = a0 - Omega gamma tau (Theta = 180 - i, psi = -Omega, a0 = -u).

    Returns
    -------
    CircularOrbits
        Radius in metres, angles in degrees.

    Raises
    ------
    ValueError
        As :func:`orbital_elements`.
    """
    el = orbital_elements(satellites, epoch, preset_prograde=preset_prograde, galileo_fs=galileo_fs)
    if prograde:
        theta, a0 = -el.inclination_deg, el.arg_latitude_deg.copy()
    else:
        theta, a0 = 180.0 - el.inclination_deg, -el.arg_latitude_deg
    return CircularOrbits(el.satellites, el.radius_m, theta, -el.raan_deg, a0, bool(prograde))


# -- world lines ----------------------------------------------------------------
def _groups(ids: list) -> dict:
    """Indices of the satellites per preset constellation, and of the others under ``None``."""
    out: dict = {}
    for i, sid in enumerate(ids):
        out.setdefault(sid.constellation if sid.is_preset else None, []).append(i)
    return out


def _in_order(parts: list, ids: list, labels: Optional[list] = None) -> _core.WorldLines:
    """Concatenate (WorldLines, indices-into-ids) parts and restore the order of ``ids``."""
    lines = _core.WorldLines.concat([p for p, _ in parts])
    where: dict = {}
    pos = 0
    for p, idx in parts:
        for j, i in enumerate(idx):
            where[i] = pos + j
        pos += len(p)
    order = [where[i] for i in range(len(ids))]
    return lines.select(order, labels)


def nominal_worldlines(
    satellites,
    epoch=PRESET_EPOCH_UTC,
    *,
    preset_prograde: bool = False,
    galileo_fs: GalileoFsReference = GALILEO_FS_METADATA,
) -> _core.WorldLines:
    """Nominal (circular Schwarzschild) world lines of satellites of any constellation, in the order given.

    Parameters
    ----------
    satellites, epoch, preset_prograde, galileo_fs
        As :func:`orbital_elements`; tau = 0 is the epoch.

    Returns
    -------
    rps_rs.WorldLines
        Labelled by :attr:`SatelliteId.label`. Preset satellites come from
        ``WorldLines.nominal`` (the same bits as today); the others from
        ``WorldLines.circular`` with ``prograde=True``.

    Raises
    ------
    ValueError
        As :func:`orbital_elements`.
    """
    ids = _ids(satellites)
    parts = []
    for group, idx in _groups(ids).items():
        if group is None:
            orbits = circular_orbits([ids[i] for i in idx], epoch, prograde=True, galileo_fs=galileo_fs)
            parts.append((orbits.worldlines(), idx))
        else:
            numbers = [int(ids[i].slot) for i in idx]
            parts.append((_core.WorldLines.nominal(group, numbers, prograde=bool(preset_prograde)), idx))
    if len(parts) == 1 and parts[0][1] == list(range(len(ids))):
        return parts[0][0]
    return _in_order(parts, ids)


def proper_period_m(radius_m: float) -> float:
    """Proper-time period 2 pi / (Omega gamma) of a circular Schwarzschild orbit, metres.

    Omega = sqrt(GM / R^3) per unit coordinate time (1/m with c = 1), gamma = (1 - 3 GM / (c^2 R))^(-1/2).
    """
    gm_m = GM_EARTH_M3_S2 / C_M_S**2
    omega = math.sqrt(gm_m / radius_m**3)
    gamma = 1.0 / math.sqrt(1.0 - 3.0 * gm_m / radius_m)
    return 2.0 * math.pi / (omega * gamma)


#: Largest number of periods the integrator accepts (``integrate_orbits``).
_PERIODS_MAX = 100.0
#: Relative margin on a requested span (covers the rounding of periods * T).
_SPAN_MARGIN = 1e-9


def perturbed_worldlines_for(
    satellites,
    epoch=PRESET_EPOCH_UTC,
    case: str = "all",
    tau_end_m=None,
    *,
    rtol: float = DEFAULT_RTOL,
    spk=None,
    preset_prograde: bool = False,
    galileo_fs: GalileoFsReference = GALILEO_FS_METADATA,
    metric: MetricChoice = PAPER,
) -> _core.WorldLines:
    """Perturbed world lines of satellites of any constellation, integrated over the span a task needs.

    Each satellite starts on its nominal world line (:func:`nominal_worldlines`) at
    tau = 0 and is integrated under ``case`` with the Moon and Sun at ``epoch``.

    Parameters
    ----------
    satellites, epoch, preset_prograde, galileo_fs
        As :func:`orbital_elements`.
    case : str, optional
        One of ``earth, moon, sun, moon+sun, j2, all`` (default ``all``).
    tau_end_m : float or None, optional
        The largest proper time any use will evaluate, metres (c = 1). Every
        satellite is integrated over at least [0, tau_end_m]: as many nominal
        periods (fractional) as its shortest-period satellite needs, at most 100.
        For users at coordinate times up to t, t (in metres) suffices, since an
        emission precedes its reception and dt/dtau > 1 on every orbit. None:
        two nominal periods (today's span; then preset satellites alone give
        the same bits as ``integrate_orbits(numbers, case, ...)``).
    rtol : float, optional
        Relative tolerance of the integration (default the orbits module's).
    spk : str or None, optional
        SPK kernel file (default DE421 from skyfield-data).
    metric : rps_rs.worldlines.metric.MetricChoice, optional
        The metric of the geodesics (default the paper's).

    Returns
    -------
    rps_rs.WorldLines
        Labelled ``<label>:<case>``; finite spans [0, tau_end] (status 3 outside).

    Raises
    ------
    ValueError
        For a bad satellite, case or epoch, or a span longer than 100 periods.
    rps_rs.EphemerisError, RuntimeError
        As :func:`~rps_rs.worldlines.orbits.integrate_orbits`.
    """
    ids = _ids(satellites)
    if case not in CASES:
        raise ValueError(f"unknown case {case!r}: valid {', '.join(CASES)}")
    periods = _periods_for(ids, tau_end_m)
    groups = _groups(ids)
    others = groups.pop(None, [])
    parts = []
    # one phase law per integration: the presets' when they are present (the other orbits are mapped onto it), else
    # the prograde one of the element mapping
    flag = bool(preset_prograde) if groups else True
    circ = circular_orbits([ids[i] for i in others], epoch, prograde=flag, galileo_fs=galileo_fs) if others else None
    presets = list(groups.items()) or [(None, [])]
    for n, (group, idx) in enumerate(presets):
        with_circ = circ is not None and n == 0
        res = integrate_orbits(
            [int(ids[i].slot) for i in idx] if idx else None,
            case,
            group or "galileo",
            epoch,
            periods,
            rtol,
            circular=circ.rows() if circ is not None and with_circ else None,
            spk=spk,
            prograde=flag,
            **metric.kwargs(),
        )
        # integrate_orbits puts the circular orbits first, then the numbered ones
        parts.append((res.worldlines(), (others if with_circ else []) + idx))
    labels = [f"{s.label}:{case}" for s in ids]
    return _in_order(parts, ids, labels)


def _periods_for(ids: list, tau_end_m) -> float:
    if tau_end_m is None:
        return 2.0
    span = float(tau_end_m)
    if not (math.isfinite(span) and span > 0.0):
        raise ValueError(f"tau_end_m = {tau_end_m!r} invalid: valid a finite proper time > 0 m")
    radii = orbital_elements(ids).radius_m  # the radii do not depend on the epoch
    period = min(proper_period_m(float(r)) for r in radii)
    periods = span * (1.0 + _SPAN_MARGIN) / period
    if periods > _PERIODS_MAX:
        raise ValueError(
            f"tau_end_m = {span:g} m ({span / C_M_S / 3600:.4g} h) needs {periods:.4g} periods of the "
            f"shortest orbit: valid at most {_PERIODS_MAX:g} periods, {_PERIODS_MAX * period / C_M_S / 3600:.4g} h"
        )
    return periods


@dataclass(frozen=True)
class SatelliteWorldLines:
    """Nominal and perturbed world lines of the same satellites, in the same order.

    Attributes
    ----------
    nominal, perturbed : rps_rs.WorldLines
        Circles and integrated geodesics (the same object for the ``nominal`` case).
    satellites : tuple of SatelliteId
    case : str
    epoch : str or datetime.datetime
        UTC epoch of tau = t = 0.
    tau_end_s : float or None
        Shortest end of the perturbed spans, proper time s (None for ``nominal``).
    """

    nominal: _core.WorldLines
    perturbed: _core.WorldLines
    satellites: tuple
    case: str
    epoch: Union[str, _dt.datetime]
    tau_end_s: Optional[float]


def satellite_worldlines(
    satellites,
    epoch=PRESET_EPOCH_UTC,
    case: str = "all",
    tau_end_m=None,
    *,
    rtol: float = DEFAULT_RTOL,
    spk=None,
    preset_prograde: bool = False,
    galileo_fs: GalileoFsReference = GALILEO_FS_METADATA,
    metric: MetricChoice = PAPER,
) -> SatelliteWorldLines:
    """Nominal and perturbed world lines of satellites of any constellation.

    Parameters
    ----------
    satellites, epoch, case, tau_end_m, rtol, spk, preset_prograde, galileo_fs, metric
        As :func:`perturbed_worldlines_for`; ``case="nominal"`` integrates nothing.

    Returns
    -------
    SatelliteWorldLines

    Raises
    ------
    ValueError, rps_rs.EphemerisError, RuntimeError
        As :func:`perturbed_worldlines_for`.
    """
    ids = _ids(satellites)
    nominal = nominal_worldlines(ids, epoch, preset_prograde=preset_prograde, galileo_fs=galileo_fs)
    if case == "nominal":
        return SatelliteWorldLines(nominal, nominal, tuple(ids), case, epoch, None)
    perturbed = perturbed_worldlines_for(
        ids,
        epoch,
        case,
        tau_end_m,
        rtol=rtol,
        spk=spk,
        preset_prograde=preset_prograde,
        galileo_fs=galileo_fs,
        metric=metric,
    )
    tau_end_s = min(perturbed.span(i)[1][0] for i in range(len(perturbed))) / C_M_S
    return SatelliteWorldLines(nominal, perturbed, tuple(ids), case, epoch, tau_end_s)
