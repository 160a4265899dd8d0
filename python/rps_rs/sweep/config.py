"""The sweep configuration: a TOML file read with tomllib and checked against one schema.

Keys (a contract, like the CLI flags; see ``rps-rs sweep --help`` and README.md):

``epochs``
    ISO 8601 UTC strings (default: the preset epoch).
``t_hours``
    A list of hours, or a table ``{start, stop, step}``: ``start + k step`` for
    k = 0, 1, ... while the value is <= ``stop`` (each value computed afresh,
    so no rounding piles up).
``radius_km``
    Sphere radii, km; or, instead, ``surfaces``.
``surfaces``
    A table ``{height_m = [...]}`` (and optionally ``surface = "wgs84"``, the only
    surface): users on the WGS84 ellipsoid at those heights, as ``rps-rs map
    --surface wgs84 --height-m``.
``cases``
    Perturbation case names (default ``["all"]``).
``satellites``
    Four Galileo numbers, as ``rps-rs map --satellites`` (with no ``select``, or ``select = ["fixed"]``).
``constellations``
    Candidate sets for the selection rules, each as ``rps-rs map --constellations``
    (e.g. ``"galileo-fs,gps-sps"``); swept as the ``constellation`` axis.
``select``
    Selection rules, as ``rps-rs map --select``; swept as the ``select`` axis.
``mask_deg``
    Elevation mask of surface users, degrees (default 10).
``nside``, ``direction``, ``cutoff_km``
    As ``rps-rs map`` (defaults 16, ``"paper"``, 50).
``metric``
    The metric of the perturbed world lines, as ``rps-rs map --metric``: ``"paper"`` (default)
    or ``"gcrs"``.
``zonal``
    The EGM2008 zonal degree 2..6, as ``rps-rs map --zonal`` (default 2; above 2 with
    ``metric = "gcrs"`` only).
``bodies``
    Bodies added to the case's, as ``rps-rs map --bodies``: a list from moon, sun, venus, mars,
    jupiter (default none; the planets with ``metric = "gcrs"`` only).

Every list is one axis of the grid: its values must be distinct and it must not
be empty. Errors name the file, the key and the allowed values.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Optional

from ..maps.pipeline import CASES, DIRECTIONS, validate_cutoff_km, validate_radius_km, validate_satellites
from ..maps.users import validate_nside, validate_t_hours
from ..positioning.in_view import RULES, validate_mask_deg
from ..worldlines.ephemeris import PRESET_EPOCH_UTC, validate_epoch
from ..worldlines.metric import BODIES, MAX_ZONAL, METRICS, metric_choice

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.9 and 3.10
    import tomli as tomllib

__all__ = ["KEYS", "SweepConfig", "load_config", "parse_config", "MAX_MAPS"]

#: Most maps one sweep may hold (a guard against a typo such as step = 1e-6).
MAX_MAPS = 1_000_000
#: Most values one t_hours table may expand to.
_MAX_T_VALUES = 100_000

#: Allowed keys and what each takes (the schema's one-line descriptions).
KEYS = {
    "epochs": "a non-empty list of distinct ISO 8601 UTC strings inside DE421",
    "t_hours": "a non-empty list of distinct hours, or a table {start, stop, step} with step > 0",
    "radius_km": "a non-empty list of distinct sphere radii, km (or surfaces instead)",
    "surfaces": 'a table {height_m = [...], surface = "wgs84"} of WGS84 heights, m (or radius_km instead)',
    "cases": f"a non-empty list of distinct case names: {', '.join(CASES)}",
    "satellites": "four distinct Galileo numbers 1..27, e.g. [2, 5, 20, 23]",
    "constellations": "a non-empty list of distinct candidate sets, e.g. ['galileo-fs,gps-sps']",
    "select": f"a non-empty list of distinct rules: {', '.join(RULES)}",
    "mask_deg": "an elevation mask in degrees, 0 <= mask_deg < 90 (with surfaces only)",
    "nside": "a power of two in 1..1024",
    "direction": f"one of {', '.join(DIRECTIONS)}",
    "cutoff_km": "a positive number of km",
    "metric": f"one of {', '.join(METRICS)} (as rps-rs map --metric)",
    "zonal": f"an EGM2008 zonal degree 2..{MAX_ZONAL}, above 2 with metric 'gcrs' only (as rps-rs map --zonal)",
    "bodies": f"a list of distinct bodies from {', '.join(BODIES)}; the planets with metric 'gcrs' only "
    "(as rps-rs map --bodies)",
}
_SURFACE_KEYS = {"height_m": "a non-empty list of distinct heights, m", "surface": "wgs84"}


@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep grid (every value normalised; lists are tuples).

    ``radius_km`` and ``height_m`` exclude each other; ``constellations`` and ``select`` are None
    when not swept. :meth:`canonical` is what the store records and compares.
    """

    epochs: tuple
    t_hours: tuple
    radius_km: Optional[tuple]
    height_m: Optional[tuple]
    cases: tuple
    satellites: Optional[tuple]
    constellations: Optional[tuple]
    select: Optional[tuple]
    mask_deg: float
    nside: int
    direction: str
    cutoff_km: float
    metric: str = "paper"
    zonal: int = 2
    bodies: tuple = ()

    @property
    def in_view(self) -> bool:
        """True when the maps are in-view maps (surfaces, constellations or a selection rule)."""
        return self.height_m is not None or self.select is not None

    def axes(self) -> list:
        """The grid's axes in store order: ``[(name, values), ...]`` (the pixel axis not included)."""
        where = ("radius_km", self.radius_km) if self.radius_km is not None else ("height_m", self.height_m)
        out: list = [("epoch", self.epochs), ("t_hours", self.t_hours), where]
        out.append(("case", self.cases))
        if self.constellations is not None:
            out.append(("constellation", self.constellations))
        if self.select is not None:
            out.append(("select", self.select))
        return out

    def n_maps(self) -> int:
        """Number of maps in the grid."""
        return math.prod(len(v) for _, v in self.axes())

    def canonical(self) -> dict:
        """The configuration as plain JSON values (lists, not tuples); the default metric, zonal degree
        and bodies are left out, so stores made before those keys existed keep their fingerprint."""
        out = json.loads(json.dumps(asdict(self)))
        for key, default in (("metric", "paper"), ("zonal", 2), ("bodies", [])):
            if out[key] == default:
                del out[key]
        return out

    def fingerprint(self) -> str:
        """SHA-256 of :meth:`canonical` as sorted JSON: a store made from another config has another one."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def load_config(path) -> SweepConfig:
    """Read and validate a sweep TOML file.

    Raises
    ------
    ValueError
        For a missing or unreadable file, invalid TOML, or any key or value outside the schema
        (naming the key and the allowed values).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"config {str(p)!r} not found: pass an existing TOML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"config {str(p)!r} cannot be read: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"config {str(p)!r} is not valid TOML: {exc}") from None
    try:
        return parse_config(data)
    except ValueError as exc:
        raise ValueError(f"config {str(p)!r}: {exc}") from None


def _bad(key: str, why: str) -> ValueError:
    return ValueError(f"key {key!r}: {why}; allowed: {KEYS.get(key) or _SURFACE_KEYS.get(key.split('.')[-1], '')}")


def _number(key: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _bad(key, f"{v!r} is not a number")
    return float(v)


def _axis(key: str, v, item: Callable[[str, Any], Any]) -> tuple:
    if not isinstance(v, list):
        raise _bad(key, f"{v!r} is not a list")
    if not v:
        raise _bad(key, "empty list (an empty grid)")
    values = tuple(item(f"{key}[{i}]", x) for i, x in enumerate(v))
    if len(set(values)) != len(values):
        dup = next(x for x in values if values.count(x) > 1)
        raise _bad(key, f"{dup!r} appears twice (the values of an axis are distinct)")
    return values


def _checked(key: str, check: Callable[[Any], Any]) -> Callable[[str, Any], Any]:
    def item(where: str, x):
        try:
            return check(x)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"key {where!r}: {exc}; allowed: {KEYS[key]}") from None

    return item


def _string(key: str, allowed: Optional[tuple] = None) -> Callable[[str, Any], Any]:
    def item(where: str, x):
        if not isinstance(x, str):
            raise ValueError(f"key {where!r}: {x!r} is not a string; allowed: {KEYS[key]}")
        if allowed is not None and x not in allowed:
            raise ValueError(f"key {where!r}: unknown value {x!r}; allowed: {', '.join(allowed)}")
        return x

    return item


def _t_hours(v) -> tuple:
    if isinstance(v, dict):
        extra = sorted(set(v) - {"start", "stop", "step"})
        missing = [k for k in ("start", "stop", "step") if k not in v]
        if extra or missing:
            raise _bad("t_hours", f"table keys {sorted(v)} (unknown {extra}, missing {missing})")
        start, stop, step = (_number(f"t_hours.{k}", v[k]) for k in ("start", "stop", "step"))
        if not all(math.isfinite(x) for x in (start, stop, step)) or step <= 0 or stop < start:
            why = f"start {start:g}, stop {stop:g}, step {step:g} (need finite, step > 0, stop >= start)"
            raise _bad("t_hours", why)
        n = math.floor((stop - start) / step * (1 + 1e-12)) + 1
        if n > _MAX_T_VALUES:
            raise _bad("t_hours", f"the table expands to {n} values, more than {_MAX_T_VALUES}")
        values = [start + k * step for k in range(n)]
        return tuple(validate_t_hours(x) for x in values)
    return _axis("t_hours", v, _checked("t_hours", lambda x: validate_t_hours(_number("t_hours", x))))


def _surfaces(v) -> tuple:
    if not isinstance(v, dict):
        raise _bad("surfaces", f"{v!r} is not a table")
    extra = sorted(set(v) - set(_SURFACE_KEYS))
    if extra:
        raise ValueError(f"key 'surfaces.{extra[0]}': unknown; allowed keys: {', '.join(_SURFACE_KEYS)}")
    if v.get("surface", "wgs84") != "wgs84":
        raise ValueError(f"key 'surfaces.surface': unknown value {v['surface']!r}; allowed: wgs84")
    if "height_m" not in v:
        raise ValueError("key 'surfaces.height_m': missing; allowed: " + _SURFACE_KEYS["height_m"])
    return _axis("surfaces.height_m", v["height_m"], lambda w, x: _number(w, x))


def parse_config(data: dict) -> SweepConfig:
    """Validate a parsed TOML table (see the module docstring for the keys).

    Raises
    ------
    ValueError
        Naming the bad key and the allowed keys or values.
    """
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise ValueError(f"key {unknown[0]!r}: unknown; allowed keys: {', '.join(KEYS)}")
    if "t_hours" not in data:
        raise ValueError(f"key 't_hours': missing; allowed: {KEYS['t_hours']}")
    if ("radius_km" in data) == ("surfaces" in data):
        raise ValueError("keys 'radius_km' and 'surfaces': give exactly one (spheres or the WGS84 surface)")
    epochs = _axis("epochs", data.get("epochs", [PRESET_EPOCH_UTC]), _checked("epochs", validate_epoch))
    t_hours = _t_hours(data["t_hours"])
    radius_km = None
    if "radius_km" in data:
        radius_km = _axis("radius_km", data["radius_km"], _checked("radius_km", validate_radius_km))
    height_m = _surfaces(data["surfaces"]) if "surfaces" in data else None
    cases = _axis("cases", data.get("cases", ["all"]), _string("cases", CASES))
    select = _axis("select", data["select"], _string("select", RULES)) if "select" in data else None
    constellations = None
    if "constellations" in data:
        constellations = _axis("constellations", data["constellations"], _string("constellations"))
    rules = set(select or ())
    choosing = bool(rules - {"fixed"})
    if "fixed" in rules and choosing:
        raise _bad("select", "'fixed' (four satellites) cannot be swept with rules that choose among constellations")
    if choosing and constellations is None:
        raise ValueError(f"key 'constellations': missing; select {sorted(rules)} chooses among constellations")
    if not choosing and constellations is not None:
        raise ValueError("key 'constellations': only used with select rules other than 'fixed'")
    satellites = None
    if "satellites" in data:
        if choosing:
            raise ValueError(f"key 'satellites': only used with no select or select ['fixed'], not {sorted(rules)}")
        satellites = _checked("satellites", validate_satellites)("satellites", data["satellites"])
    elif not choosing:
        raise ValueError(f"key 'satellites': missing; allowed: {KEYS['satellites']}")
    if "mask_deg" in data and height_m is None:
        raise ValueError("key 'mask_deg': only used with surfaces (elevation mask of surface users)")
    mask_check = _checked("mask_deg", lambda x: validate_mask_deg(_number("mask_deg", x)))
    mask = mask_check("mask_deg", data.get("mask_deg", 10.0))
    nside = _checked("nside", validate_nside)("nside", data.get("nside", 16))
    direction = _string("direction", DIRECTIONS)("direction", data.get("direction", "paper"))
    cutoff = _checked("cutoff_km", validate_cutoff_km)("cutoff_km", data.get("cutoff_km", 50.0))
    metric = _string("metric", METRICS)("metric", data.get("metric", "paper"))
    zonal, bodies = _zonal_and_bodies(metric, data.get("zonal", 2), data.get("bodies", []))
    config = SweepConfig(
        epochs=epochs,
        t_hours=t_hours,
        radius_km=radius_km,
        height_m=height_m,
        cases=cases,
        satellites=satellites,
        constellations=constellations,
        select=select,
        mask_deg=float(mask),
        nside=int(nside),
        direction=direction,
        cutoff_km=float(cutoff),
        metric=metric,
        zonal=zonal,
        bodies=bodies,
    )
    if config.n_maps() > MAX_MAPS:
        raise ValueError(f"the grid holds {config.n_maps()} maps, more than {MAX_MAPS}")
    return config


def _zonal_and_bodies(metric: str, zonal, bodies) -> tuple:
    """The zonal degree and the added bodies (in the package's body order), checked with the metric
    by :func:`~rps_rs.worldlines.metric.metric_choice` (types included); ``bodies`` must be a list
    (``metric_choice`` would also take a comma-separated string)."""
    try:
        metric_choice(metric, zonal)
    except ValueError as exc:
        raise _bad("zonal", str(exc)) from None
    if not isinstance(bodies, list):
        raise _bad("bodies", f"{bodies!r} is not a list")
    try:
        choice = metric_choice(metric, zonal, bodies)
    except ValueError as exc:
        raise _bad("bodies", str(exc)) from None
    return int(zonal), tuple(choice.bodies)
