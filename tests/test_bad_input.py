"""The bad-input catalogue: every row an input the API or the CLI must refuse
with a clear message naming the bad value and the valid range.

Oracle: the contract in docs/errors.md ("Bad-input catalogue"), row by row.
Python rows: the exception class and a regex on its message. CLI rows: a
non-zero exit code, exactly one line on stderr matching the regex, and no
traceback. Per-element failures (NaN events, proper times outside a span)
are data, not exceptions: their rows check the status code and the NaN.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from rps_rs import WorldLines, _core, dd, dilution_of_precision
from rps_rs.errors import EphemerisError, OutputError
from rps_rs.maps import pipeline as maps
from rps_rs.maps import users
from rps_rs.positioning.emission import emission_coordinates, emission_geometry
from rps_rs.positioning.in_view import check_light_rule
from rps_rs.positioning.light import light_model
from rps_rs.positioning.location import locate, locate_events
from rps_rs.positioning.status import Status
from rps_rs.positioning.u_error import u_errors
from rps_rs.worldlines.orbits import integrate_orbits

T19_M = 19 * 3600 * 299_792_458.0
EVENT = np.array([[T19_M, 7.0e6, 0.0, 0.0]])


def lines(sats=(2, 5, 20, 23)):
    return _core.WorldLines.nominal("galileo", list(sats), False)


def corrupt_spk(tmp_path):
    p = tmp_path / "corrupt.bsp"
    p.write_bytes(b"DAF/SPK " + b"\xff" * 2000)
    return p


def spk_without_planets(tmp_path):
    """An excerpt of DE421 (Dec 2018) with the Earth, Moon and Sun segments only (jplephem's excerpter)."""
    from jplephem.daf import DAF
    from jplephem.excerpter import write_excerpt
    from jplephem.spk import SPK

    from rps_rs.worldlines.ephemeris import default_spk_path

    out = tmp_path / "earth-moon-sun.bsp"
    with open(default_spk_path(), "rb") as f:
        spk = SPK(DAF(f))
        keep = [s for s, seg in zip(spk.daf.summaries(), spk.segments) if seg.target in (3, 10, 301, 399)]
        with open(out, "w+b") as o:
            write_excerpt(spk, o, 2458450.5, 2458490.5, keep)
    return str(out)


def map_19h(tmp_path):
    """argv of the paper's 19 h / 15000 km map into tmp_path / "m" (flags may follow)."""
    return ["map", "--satellites", "2,5,20,23", "--t-hours", "19", "--radius-km", "15000", "--out", str(tmp_path / "m")]


def empty_spk(tmp_path):
    p = tmp_path / "empty.bsp"
    p.write_bytes(b"")
    return p


def unwritable(tmp_path):
    """A path under a regular file: mkdir fails even for root."""
    f = tmp_path / "a_file"
    f.write_text("x")
    return f / "sub"


# (id, call(tmp_path), exception, message regex)
API_ROWS = [
    # double-double arithmetic
    (
        "dd-wrong-shape",
        lambda p: dd.add(np.zeros((3, 3)), np.zeros((3, 3))),
        ValueError,
        r"add: expected an array of shape \(N, 2\).*got shape \(3, 3\)",
    ),
    (
        "dd-string-dtype",
        lambda p: dd.sqrt(np.array([["a", "b"]])),
        ValueError,
        r"sqrt: expected a float64 array .*got dtype <U1",
    ),
    ("dd-complex-dtype", lambda p: dd.exp(np.zeros((1, 2), complex)), ValueError, r"got dtype complex128"),
    (
        "dd-not-normalised",
        lambda p: dd.add(np.array([[1.0, 1.0]]), np.zeros((1, 2))),
        ValueError,
        r"row 0 \(hi, lo\) = \(1e0, 1e0\) is not a normalised double-double; need .*\|lo\| <= ulp\(hi\)/2",
    ),
    (
        "dd-sin-huge-angle",
        lambda p: dd.sin(np.array([[1e300, 0.0]])),
        ValueError,
        r"angle .*1e\+300.* outside the supported range \|x\| <= 1125899906842624.0 rad",
    ),
    (
        "dd-length-mismatch",
        lambda p: dd.mul(np.zeros((2, 2)), np.zeros((3, 2))),
        ValueError,
        r"same shape \(N, 2\), got \(2, 2\) and \(3, 2\)",
    ),
    # world lines
    (
        "worldlines-unknown-constellation",
        lambda p: _core.WorldLines.nominal("glonass", [1]),
        ValueError,
        r"unknown constellation \"glonass\": valid 'galileo' or 'gps'",
    ),
    (
        "worldlines-satellite-28",
        lambda p: _core.WorldLines.nominal("galileo", [28]),
        ValueError,
        r"unknown galileo satellite number 28: valid 1\.\.27",
    ),
    (
        "worldlines-negative-satellite",
        lambda p: _core.WorldLines.nominal("galileo", [-1]),
        ValueError,
        r"unknown galileo satellite number -1: valid 1\.\.27",
    ),
    (
        "worldlines-radius-inside-earth",
        lambda p: _core.WorldLines.nominal("galileo", [1], False, 6.0e6),
        ValueError,
        r"orbit radius 6000000 m invalid: valid finite radius > R_earth = 6378137 m",
    ),
    (
        "worldlines-radius-nan",
        lambda p: _core.WorldLines.nominal("galileo", [1], False, float("nan")),
        ValueError,
        r"orbit radius NaN m invalid: valid finite radius > R_earth",
    ),
    (
        "worldlines-circular-inf-angle",
        lambda p: _core.WorldLines.circular([3e7], [float("inf")], [0.0], [0.0]),
        ValueError,
        r"theta_deg = inf invalid: valid any finite angle in degrees",
    ),
    (
        "worldlines-index-out-of-range",
        lambda p: lines().evaluate(7, np.zeros((1, 2))),
        ValueError,
        r"world line index 7 out of range: valid 0\.\.3",
    ),
    (
        "worldlines-negative-index",
        lambda p: lines().evaluate(-1, np.zeros((1, 2))),
        ValueError,
        r"world line index -1 out of range: valid 0\.\.3",
    ),
    # XT, geometry, TX, U-errors
    (
        "xt-events-wrong-width",
        lambda p: emission_coordinates(np.zeros((3, 3)), lines()),
        ValueError,
        r"events: expected 4 columns, got shape \(3, 3, 2\)",
    ),
    (
        "xt-events-1d",
        lambda p: emission_coordinates(np.zeros(4), lines()),
        ValueError,
        r"events: expected shape \(N, 4\) or \(N, 4, 2\).*got \(4,\)",
    ),
    (
        "xt-events-string",
        lambda p: emission_coordinates(np.array([["a"] * 4]), lines()),
        ValueError,
        r"events: expected a float64 array, got dtype <U1",
    ),
    (
        "xt-duplicate-satellites",
        lambda p: emission_coordinates(EVENT, lines((2, 2, 5, 7))),
        ValueError,
        r"satellite 'galileo-2' appears twice; each satellite may appear once",
    ),
    (
        "xt-lines-not-worldlines",
        lambda p: emission_coordinates(EVENT, [1, 2, 3]),
        TypeError,
        r"lines: expected rps_rs._core.WorldLines, got list",
    ),
    (
        "xt-chunk-zero",
        lambda p: emission_coordinates(EVENT, lines(), chunk=0),
        ValueError,
        r"chunk: expected an integer in 1\.\.2147483648, got 0",
    ),
    (
        "xt-chunk-string",
        lambda p: emission_coordinates(EVENT, lines(), chunk="a"),
        ValueError,
        r"chunk: expected an integer in 1\.\.2147483648, got 'a'",
    ),
    (
        "xt-threads-absurd",
        lambda p: emission_coordinates(EVENT, lines(), threads=10**6),
        ValueError,
        r"threads: expected None or an integer in 1\.\.256, got 1000000",
    ),
    (
        "xt-block-string",
        lambda p: emission_coordinates(EVENT, lines(), block="a"),
        ValueError,
        r"block: expected an integer in 1\.\.2147483648, got 'a'",
    ),
    (
        "geometry-three-lines",
        lambda p: emission_geometry(EVENT, lines((2, 5, 20))),
        ValueError,
        r"lines: location needs exactly 4 world lines, got 3",
    ),
    (
        "tx-three-satellites",
        lambda p: locate(np.zeros((1, 3)), lines((2, 5, 20))),
        ValueError,
        r"lines: location needs exactly 4 world lines, got 3",
    ),
    (
        "tx-unknown-rule",
        lambda p: locate(np.zeros((1, 4)), lines(), choose="best"),
        ValueError,
        r"choose: expected one of \('orientation', 'nearest'\), got 'best'",
    ),
    (
        "tx-orientation-2",
        lambda p: locate(np.zeros((1, 4)), lines(), orientation=2),
        ValueError,
        r"orientation: expected 1 values in \{-1, 0, \+1\}",
    ),
    (
        "tx-reference-rows",
        lambda p: locate(np.zeros((1, 4)), lines(), choose="nearest", reference=np.zeros((2, 4))),
        ValueError,
        r"reference: expected 1 rows \(one per user\), got 2",
    ),
    (
        "tx-emissions-shape",
        lambda p: locate_events(np.zeros((1, 3, 4))),
        ValueError,
        r"emissions: expected shape \(N, 4, 4\) or \(N, 4, 4, 2\), got \(1, 3, 4\)",
    ),
    (
        "uerrors-unknown-direction",
        lambda p: u_errors(EVENT, lines(), lines(), direction="up"),
        ValueError,
        r"direction: expected one of \('paper', 'receiver'\), got 'up'",
    ),
    # orbits (issue #3)
    (
        "orbit-unknown-case",
        lambda p: integrate_orbits([1], case="jupiter"),
        ValueError,
        r"unknown case 'jupiter': valid earth, moon, sun, moon\+sun, j2, all",
    ),
    (
        "orbit-unknown-metric",
        lambda p: integrate_orbits([1], case="earth", metric="schwarzschild"),
        ValueError,
        r"unknown metric 'schwarzschild': valid paper, gcrs",
    ),
    (
        "orbit-zonal-degree-7",
        lambda p: integrate_orbits([1], case="j2", metric="gcrs", zonal=7),
        ValueError,
        r"zonal degree 7 invalid: valid 2\.\.6",
    ),
    (
        "orbit-zonal-with-paper-metric",
        lambda p: integrate_orbits([1], case="j2", zonal=4),
        ValueError,
        r"zonal degree 4: the EGM2008 zonal terms are available with metric 'gcrs' only",
    ),
    (
        "orbit-unknown-integrator",
        lambda p: integrate_orbits([1], case="earth", integrator="rk4"),
        ValueError,
        r"unknown integrator 'rk4': valid direct, encke",
    ),
    (
        "orbit-encke-with-gcrs-metric",
        lambda p: integrate_orbits([1], case="earth", metric="gcrs", integrator="encke"),
        ValueError,
        r"integrator 'encke' with metric 'gcrs' invalid: the Encke integrator is available with metric 'paper' only",
    ),
    (
        "orbit-unknown-body",
        lambda p: integrate_orbits([1], case="earth", metric="gcrs", bodies="moon,pluto"),
        ValueError,
        r"unknown body 'pluto': valid moon, sun, venus, mars, jupiter",
    ),
    (
        "orbit-body-twice",
        lambda p: integrate_orbits([1], case="earth", metric="gcrs", bodies=["mars", "mars"]),
        ValueError,
        r"body 'mars' appears twice: each body may appear once",
    ),
    (
        "orbit-planet-with-paper-metric",
        lambda p: integrate_orbits([1], case="all", bodies="jupiter"),
        ValueError,
        r"body 'jupiter' enters the GCRS metric only: valid with metric 'paper' moon, sun",
    ),
    (
        "orbit-body-not-in-kernel",
        lambda p: integrate_orbits([1], case="all", metric="gcrs", bodies="venus", spk=spk_without_planets(p)),
        EphemerisError,
        r"SPK kernel '.*earth-moon-sun\.bsp' does not hold body 'venus': it lacks segments \(center, target\) "
        r"\[\(0, 2\)\]; bodies it holds: moon, sun",
    ),
    (
        "track-unknown-metric",
        lambda p: __import__("rps_rs").receiver_track(
            0.0, 0.0, 0.0, "2024-03-20T00:00:00Z", 1.0, 600.0, "galileo-fs", "max-j", "all", p, metric="iau"
        ),
        ValueError,
        r"unknown metric 'iau': valid paper, gcrs",
    ),
    (
        "orbit-duplicate-satellites",
        lambda p: integrate_orbits([1, 1], case="earth"),
        ValueError,
        r"satellite 1 appears twice: each satellite may appear once",
    ),
    (
        "orbit-fractional-satellite",
        lambda p: integrate_orbits([1.5], case="earth"),
        ValueError,
        r"satellite number 1\.5 invalid: expected an integer, valid 1\.\.27 \(galileo\)",
    ),
    (
        "orbit-radius-inside-earth",
        lambda p: integrate_orbits([1], case="earth", radius_m=-1.0),
        ValueError,
        r"orbit radius -1 m invalid: valid finite radius > R_earth = 6378137 m",
    ),
    (
        "orbit-rtol-out-of-range",
        lambda p: integrate_orbits([1], case="earth", rtol=1e-30),
        ValueError,
        r"rtol 1e-30 invalid: valid 1e-28 <= rtol <= 1e-12",
    ),
    (
        "orbit-rtol-string",
        lambda p: integrate_orbits([1], case="earth", rtol="tight"),
        ValueError,
        r"rtol 'tight' invalid: expected a number, valid 1e-28 <= rtol <= 1e-12",
    ),
    (
        "orbit-periods-nan",
        lambda p: integrate_orbits([1], case="earth", periods=float("nan")),
        ValueError,
        r"periods NaN invalid: valid 0 < periods <= 100",
    ),
    (
        "orbit-circular-nan-angle",
        lambda p: integrate_orbits(None, case="earth", circular=[(3e7, float("nan"), 0, 0)]),
        ValueError,
        r"circular\[0\] angles \(nan, 0\.0, 0\.0\) invalid: valid finite angles in degrees",
    ),
    (
        "orbit-epoch-after-ephemeris",
        lambda p: integrate_orbits([1], case="earth", epoch="2060-01-01T00:00:00"),
        ValueError,
        r"outside the ephemeris de421\.bsp: valid 1899-07-29 \.\. 2053-10-09",
    ),
    (
        "orbit-epoch-not-a-date",
        lambda p: integrate_orbits([1], case="earth", epoch="yesterday"),
        ValueError,
        r"epoch 'yesterday' is not an ISO-8601 UTC date-time",
    ),
    (
        "orbit-missing-spk",
        lambda p: integrate_orbits([1], spk=p / "de440s.bsp"),
        EphemerisError,
        r"SPK kernel '.*de440s\.bsp' not found: pass an existing \.bsp file",
    ),
    (
        "orbit-corrupt-spk",
        lambda p: integrate_orbits([1], spk=corrupt_spk(p)),
        EphemerisError,
        r"SPK kernel '.*corrupt\.bsp' cannot be read",
    ),
    (
        "orbit-empty-spk",
        lambda p: integrate_orbits([1], spk=empty_spk(p)),
        EphemerisError,
        r"SPK kernel '.*empty\.bsp' cannot be read",
    ),
    # users and maps (issue #5)
    (
        "users-nside-3",
        lambda p: users.healpix_users(3, 7e6, 19),
        ValueError,
        r"nside must be a power of two in 1\.\.1024 .*got 3",
    ),
    (
        "users-radius-nan",
        lambda p: users.healpix_users(4, float("nan"), 19),
        ValueError,
        r"radius_m must be a finite number, got nan",
    ),
    (
        "users-radius-zero",
        lambda p: users.healpix_users(4, 0.0, 19),
        ValueError,
        r"radius_m must be positive and finite, 0 < radius_m <= 1e\+15 m, got 0\.0",
    ),
    (
        "users-time-inf",
        lambda p: users.healpix_users(4, 7e6, float("inf")),
        ValueError,
        r"t_hours must be a finite number, got inf",
    ),
    (
        "map-three-satellites",
        lambda p: maps.validate_satellites([2, 5, 20]),
        ValueError,
        r"a map needs exactly four satellites, got 3",
    ),
    (
        "map-unknown-satellite",
        lambda p: maps.validate_satellites([2, 5, 20, 99]),
        ValueError,
        r"unknown satellite 99: Galileo satellites are numbered 1\.\.27",
    ),
    (
        "map-radius-negative",
        lambda p: maps.validate_radius_km(-5.0),
        ValueError,
        r"radius_km must be positive and finite, 0 < radius_km <= 1e\+12 km, got -5\.0",
    ),
    (
        "map-unwritable-out",
        lambda p: maps.uerror_map(
            4,
            15000,
            19,
            (2, 5, 20, 23),
            "nominal",
            "paper",
            50,
            unwritable(p),
            lambda *a: {},
            build_worldlines=lambda **k: None,
        ),
        OutputError,
        r"cannot create output directory .*a_file/sub: Not a directory",
    ),
    # world lines read back from a pickled state
    (
        "worldlines-state-not-words",
        lambda p: _core.WorldLines._from_state(["a"], b"\0" * 12),
        ValueError,
        r"world-line state of 12 bytes: not whole float64 words",
    ),
    (
        "worldlines-state-wrong-magic",
        lambda p: _core.WorldLines._from_state(["a"], b"\0" * 24),
        ValueError,
        r"not a world-line state \(wrong first word\)",
    ),
    (
        "worldlines-state-truncated",
        lambda p: _core.WorldLines._from_state(["galileo-1"], lines((1, 2, 3, 4)).__reduce__()[1][1][:-16]),
        ValueError,
        r"world-line state ends early",
    ),
    (
        "worldlines-state-label-count",
        lambda p: _core.WorldLines._from_state(["x"], lines().__reduce__()[1][1]),
        ValueError,
        r"world-line state holds 4 lines but 1 labels",
    ),
    # sweeps (the API; the CLI rows are below)
    (
        "sweep-config-not-a-table-key",
        lambda p: __import__("rps_rs.sweep.config", fromlist=["parse_config"]).parse_config(
            {"t_hours": [1.0], "radius_km": 15000.0, "satellites": [2, 5, 20, 23]}
        ),
        ValueError,
        r"key 'radius_km': 15000\.0 is not a list; allowed: a non-empty list of distinct sphere radii",
    ),
    (
        "light-unknown-model",
        lambda p: emission_coordinates(EVENT, lines(), light="newton"),
        ValueError,
        r"unknown light model 'newton'; valid: minkowski, shapiro",
    ),
    (
        "light-unknown-shapiro-body",
        lambda p: light_model("shapiro", "earth,moon"),
        ValueError,
        r"unknown shapiro body 'moon'; valid: earth, sun",
    ),
    (
        "light-sun-time-not-finite",
        lambda p: light_model("shapiro", "earth,sun", t_s=float("nan")),
        ValueError,
        r"shapiro body 'sun': t_s must be a finite time in s after the epoch, got nan",
    ),
    (
        "light-sun-without-position",
        lambda p: emission_coordinates(EVENT, lines(), light=light_model("shapiro", "earth,sun")),
        ValueError,
        r"shapiro body 'sun' needs the Sun's position",
    ),
    (
        "light-rule-all-in-view",
        lambda p: check_light_rule("all-in-view", "shapiro"),
        ValueError,
        r"select 'all-in-view' is not available with Shapiro light yet; valid with --light shapiro: fixed, max-j, "
        r"min-gdop",
    ),
    (
        "map-unknown-quantity",
        lambda p: maps.validate_quantity("v-error"),
        ValueError,
        r"unknown quantity 'v-error'; valid: u-error, s-error",
    ),
    (
        "map-s-error-minkowski",
        lambda p: maps.validate_quantity("s-error", "minkowski"),
        ValueError,
        r"quantity s-error .*: light must be shapiro, got minkowski",
    ),
    (
        "dop-points-wrong-shape",
        lambda p: dilution_of_precision(
            np.zeros((2, 4)),
            np.zeros((2, 4)),
            WorldLines.nominal("galileo", [2, 5, 20, 23]),
            points=np.zeros((2, 3, 4)),
        ),
        ValueError,
        r"points: expected shape \(2, 4, 4\), got \(2, 3, 4\)",
    ),
]


@pytest.mark.parametrize("call, exc, pattern", [r[1:] for r in API_ROWS], ids=[r[0] for r in API_ROWS])
def test_bad_api_input_raises_documented_exception_naming_value_and_range(tmp_path, call, exc, pattern):
    with pytest.raises(exc, match=pattern):
        call(tmp_path)


def test_per_element_bad_values_are_status_and_nan_not_exceptions():
    # NaN/inf events: NOT_FINITE with NaN values, the finite neighbour untouched
    ev = np.array([[np.nan, 7e6, 0, 0], [T19_M, 7e6, 0, 0], [np.inf, 0, 0, 0]])
    xt = emission_coordinates(ev, lines())
    assert (xt.status[[0, 2]] == Status.NOT_FINITE).all() and (xt.status[1] == Status.OK).all()
    assert np.isnan(xt.tau_m[[0, 2]]).all() and np.isfinite(xt.tau_m[1]).all()
    ue = u_errors(ev, lines(), lines())
    assert ue.status.tolist()[0] == Status.NOT_FINITE and ue.status.tolist()[2] == Status.NOT_FINITE
    assert np.isnan(ue.delta_d_m[[0, 2]]).all() and np.isfinite(ue.delta_d_m[1])
    # proper time outside an integrated span: OUTSIDE_SPAN with NaN
    wl = integrate_orbits([1, 2, 3, 4], case="earth", periods=0.05).worldlines()
    x, _, status = wl.evaluate(0, np.array([[-1.0, 0.0], [1.0, 0.0], [1e20, 0.0]]))
    assert status.tolist() == [Status.OUTSIDE_SPAN, Status.OK, Status.OUTSIDE_SPAN]
    assert np.isnan(x[[0, 2]]).all() and np.isfinite(x[1]).all()
    loc = locate(np.array([[1e20, 1.0, 1.0, 1.0]]), wl)
    assert loc.status.tolist() == [Status.OUTSIDE_SPAN] and np.isnan(loc.event_m).all()


def cli(*args):
    return subprocess.run([sys.executable, "-m", "rps_rs", *args], capture_output=True, text=True, timeout=120)


MAP = ["map", "--t-hours", "19", "--radius-km", "15000", "--nside", "4"]


def _track(p, *extra):
    """``rps-rs track`` with valid defaults, ``extra`` flags replacing them."""
    base = {
        "--lat": "39.47", "--lon": "-0.38", "--height-m": "50", "--start": "2024-03-20T00:00:00Z",
        "--hours": "1", "--step-s": "600", "--constellations": "galileo-fs,gps-sps", "--select": "max-j",
        "--case": "nominal",
    }  # fmt: skip
    base.update(zip(extra[::2], extra[1::2]))
    return ["track", *[x for kv in base.items() for x in kv], "--out", str(p / "o")]


SWEEP_OK = "t_hours = [19.0]\nradius_km = [15000.0]\nsatellites = [2, 5, 20, 23]\nnside = 4\n"


def _sweep(p, text=SWEEP_OK, *extra):
    """``rps-rs sweep`` of the config ``text`` (written into p), ``extra`` flags added."""
    cfg = p / "sweep.toml"
    cfg.write_text(text)
    return ["sweep", str(cfg), "--out", str(p / "s.zarr"), "--workers", "0", *extra]


def _free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# (id, argv(tmp_path), stderr regex)
CLI_ROWS = [
    (
        "map-unknown-light",
        lambda p: [*MAP, "--satellites", "2,5,20,23", "--light", "newton", "--out", str(p / "o")],
        r"unknown light model 'newton'; valid: minkowski, shapiro",
    ),
    (
        "map-unknown-shapiro-body",
        lambda p: [
            *MAP,
            "--satellites",
            "2,5,20,23",
            "--light",
            "shapiro",
            "--shapiro-bodies",
            "earth,moon",
            "--out",
            str(p / "o"),
        ],
        r"unknown shapiro body 'moon'; valid: earth, sun",
    ),
    (
        "map-shapiro-bodies-without-shapiro",
        lambda p: [*MAP, "--satellites", "2,5,20,23", "--shapiro-bodies", "earth,sun", "--out", str(p / "o")],
        r"--shapiro-bodies earth,sun needs --light shapiro",
    ),
    (
        "track-shapiro-min-dd",
        lambda p: _track(p, "--select", "min-dd", "--light", "shapiro"),
        r"select 'min-dd' is not available with Shapiro light yet",
    ),
    (
        "track-unknown-light",
        lambda p: _track(p, "--light", "newton"),
        r"unknown light model 'newton'; valid: minkowski, shapiro",
    ),
    (
        "map-unknown-quantity",
        lambda p: [*MAP, "--satellites", "2,5,20,23", "--quantity", "v-error", "--out", str(p / "o")],
        r"unknown quantity 'v-error'; valid: u-error, s-error",
    ),
    (
        "map-s-error-minkowski",
        lambda p: [
            *MAP,
            "--satellites",
            "2,5,20,23",
            "--quantity",
            "s-error",
            "--light",
            "minkowski",
            "--out",
            str(p / "o"),
        ],
        r"light must be shapiro, got minkowski",
    ),
    (
        "map-shapiro-in-view",
        lambda p: [*MAP, "--satellites", "2,5,20,23", "--visibility", "--light", "shapiro", "--out", str(p / "o")],
        r"--quantity s-error and --light shapiro are not available with --surface",
    ),
    (
        "map-duplicate-satellites",
        lambda p: [*MAP, "--satellites", "2,5,20,20", "--out", str(p / "o")],
        r"the four satellites must be distinct, got \[2, 5, 20, 20\]",
    ),
    (
        "map-nside-3",
        lambda p: [
            "map",
            "--t-hours",
            "19",
            "--radius-km",
            "15000",
            "--nside",
            "3",
            "--satellites",
            "2,5,20,23",
            "--out",
            str(p / "o"),
        ],
        r"nside must be a power of two in 1\.\.1024",
    ),
    (
        "map-time-outside-span",
        lambda p: [
            "map",
            "--t-hours",
            "2000",
            "--radius-km",
            "15000",
            "--nside",
            "4",
            "--case",
            "earth",
            "--satellites",
            "2,5,20,23",
            "--out",
            str(p / "o"),
        ],
        r"t_hours = 2000 outside the integrated span: valid 0\.0003 \.\. 1407\.\d+ h \(100 nominal periods\)",
    ),
    (
        "map-rtol",
        lambda p: [*MAP, "--satellites", "2,5,20,23", "--rtol", "1e-5", "--out", str(p / "o")],
        r"rtol 1e-5 invalid: valid 1e-28 <= rtol <= 1e-12",
    ),
    (
        "map-unwritable-out",
        lambda p: [*MAP, "--satellites", "2,5,20,23", "--out", str(unwritable(p))],
        r"cannot create output directory .*: Not a directory",
    ),
    (
        "paper-nside-6",
        lambda p: ["paper", "--out", str(p / "o"), "--nside", "6"],
        r"nside must be a power of two in 1\.\.1024 .*got 6",
    ),
    (
        "paper-out-in-proc",
        lambda p: ["paper", "--out", "/proc/rps-rs-test/out", "--nside", "4"],
        r"cannot create output directory /proc/rps-rs-test/out",
    ),
    (
        "orbit-satellite-30",
        lambda p: ["orbit", "--satellite", "30"],
        r"unknown galileo satellite number 30: valid 1\.\.27",
    ),
    (
        "orbit-unknown-metric",
        lambda p: ["orbit", "--metric", "schwarzschild"],
        r"unknown metric 'schwarzschild': valid paper, gcrs",
    ),
    (
        "orbit-unknown-integrator",
        lambda p: ["orbit", "--integrator", "rk4"],
        r"unknown integrator 'rk4': valid direct, encke",
    ),
    (
        "orbit-encke-with-gcrs-metric",
        lambda p: ["orbit", "--metric", "gcrs", "--integrator", "encke"],
        r"integrator 'encke' with metric 'gcrs' invalid: the Encke integrator is available with metric 'paper' only",
    ),
    (
        "orbit-unknown-body",
        lambda p: ["orbit", "--metric", "gcrs", "--bodies", "venus,ceres"],
        r"unknown body 'ceres': valid moon, sun, venus, mars, jupiter",
    ),
    (
        "map-planet-with-paper-metric",
        lambda p: [*map_19h(p), "--bodies", "venus"],
        r"body 'venus' enters the GCRS metric only: valid with metric 'paper' moon, sun",
    ),
    (
        "map-zonal-7",
        lambda p: [*map_19h(p), "--metric", "gcrs", "--zonal", "7"],
        r"zonal degree 7 invalid: valid 2\.\.6",
    ),
    (
        "track-unknown-metric",
        lambda p: [
            "track",
            "--lat",
            "0",
            "--lon",
            "0",
            "--start",
            "2024-03-20T00:00:00Z",
            "--hours",
            "1",
            "--step-s",
            "600",
            "--metric",
            "iau",
            "--out",
            str(p / "t"),
        ],
        r"unknown metric 'iau': valid paper, gcrs",
    ),
    (
        "orbit-body-not-in-kernel",
        lambda p: ["orbit", "--metric", "gcrs", "--bodies", "jupiter", "--spk", spk_without_planets(p)],
        r"does not hold body 'jupiter': it lacks segments \(center, target\) \[\(0, 5\)\]",
    ),
    (
        "orbit-radius-inside-earth",
        lambda p: ["orbit", "--radius-km", "100"],
        r"orbit radius 100000 m invalid: valid finite radius > R_earth = 6378137 m",
    ),
    (
        "orbit-epoch-outside-ephemeris",
        lambda p: ["orbit", "--epoch", "2099-01-01T00:00:00"],
        r"outside the ephemeris de421\.bsp: valid 1899-07-29 \.\. 2053-10-09",
    ),
    ("orbit-corrupt-spk", lambda p: ["orbit", "--spk", str(corrupt_spk(p))], r"SPK kernel .* cannot be read"),
    (
        "emission-missing-input",
        lambda p: ["emission", "--in", str(p / "none.csv")],
        r"--in: cannot read input file '.*none\.csv': No such file or directory",
    ),
    (
        "emission-ragged-csv",
        lambda p: ["emission", "--in", str(_write(p / "r.csv", "t,x,y,z\n1,2,3\n"))],
        r"input: row 1 has 3 values, the header has 4 columns",
    ),
    (
        "emission-binary-input",
        lambda p: ["emission", "--format", "json", "--in", str(_write(p / "g.json", b"\xff\xfe"))],
        r"input: not a UTF-8 text table",
    ),
    (
        "emission-json-missing-key",
        lambda p: [
            "emission",
            "--format",
            "json",
            "--in",
            str(_write(p / "k.json", '[{"t": 1, "x": 2, "y": 3, "z": 4}, {"t": 1}]')),
        ],
        r"input: row 2 lacks column 'x'",
    ),
    (
        "emission-duplicate-satellites",
        lambda p: ["emission", "--satellites", "2,2,5,7", "--in", str(_write(p / "ok.csv", "t,x,y,z\n1e13,7e6,0,0\n"))],
        r"satellite 'galileo-2' appears twice",
    ),
    (
        "emission-unwritable-out",
        lambda p: [
            "emission",
            "--in",
            str(_write(p / "ok.csv", "t,x,y,z\n1e13,7e6,0,0\n")),
            "--out",
            str(unwritable(p) / "x.csv"),
        ],
        r"--out: cannot write output file .*: Not a directory",
    ),
    (
        "map-select-without-constellations",
        lambda p: ["map", "--t-hours", "19", "--surface", "wgs84", "--select", "max-j", "--out", str(p / "o")],
        r"--select max-j needs --constellations, e.g\. galileo-fs,gps-sps",
    ),
    (
        "map-surface-and-radius",
        lambda p: [*MAP, "--surface", "wgs84", "--satellites", "2,5,20,23", "--out", str(p / "o")],
        r"--radius-km and --surface exclude each other",
    ),
    (
        "map-surface-mask-90",
        lambda p: [
            "map",
            "--t-hours",
            "19",
            "--surface",
            "wgs84",
            "--satellites",
            "2,5,20,23",
            "--mask-deg",
            "90",
            "--out",
            str(p / "o"),
        ],
        r"mask_deg: 90\.0 is outside the accepted range \[0, 90\) degrees",
    ),
    (
        "track-latitude-91",
        lambda p: _track(p, "--lat", "91"),
        r"latitude_deg: 91\.0 is outside the accepted range \(\[-90, 90\] degrees\)",
    ),
    (
        "track-height-below-1km",
        lambda p: _track(p, "--height-m", "-2000"),
        r"height_m: -2000\.0 is outside the accepted range",
    ),
    (
        "track-height-beyond-orbits",
        lambda p: _track(p, "--height-m", "3e7"),
        r"beyond the lowest satellite orbit",
    ),
    (
        "track-unknown-constellation",
        lambda p: _track(p, "--constellations", "glonass"),
        r"unknown constellation 'glonass'",
    ),
    (
        "track-unknown-slot",
        lambda p: _track(p, "--select", "fixed", "--satellites", "gps-sps:A1,gps-sps:A2,gps-sps:A3,gps-sps:Z9"),
        r"gps-sps:Z9|Z9",
    ),
    (
        "track-mask-90",
        lambda p: _track(p, "--mask-deg", "90"),
        r"mask_deg: 90\.0 is outside the accepted range \[0, 90\) degrees",
    ),
    (
        "track-start-not-iso",
        lambda p: _track(p, "--start", "yesterday"),
        r"is not an ISO 8601 UTC instant",
    ),
    (
        "track-step-zero",
        lambda p: _track(p, "--step-s", "0"),
        r"step_s: 0\.0 is outside the accepted range",
    ),
    (
        "track-date-outside-eop",
        lambda p: _track(p, "--start", "2090-01-01T00:00:00Z"),
        r"outside the Earth orientation table's range",
    ),
    (
        "track-fixed-without-satellites",
        lambda p: _track(p, "--select", "fixed"),
        r"select fixed needs four satellites",
    ),
    (
        "track-unknown-rule",
        lambda p: _track(p, "--select", "best"),
        r"select: unknown rule 'best'",
    ),
    (
        "locate-three-satellites",
        lambda p: ["locate", "--satellites", "2,5,20", "--in", str(p / "none.csv")],
        r"--satellites: location needs exactly 4 satellites, got 3",
    ),
    (
        "map-epoch-not-a-date",
        lambda p: [*MAP, "--satellites", "2,5,20,23", "--epoch", "soon", "--out", str(p / "o")],
        r"epoch 'soon' is not an ISO-8601 UTC date-time",
    ),
    (
        "sweep-unknown-key",
        lambda p: _sweep(p, SWEEP_OK + "radius = [1.0]\n"),
        r"key 'radius': unknown; allowed keys: epochs, t_hours, radius_km, surfaces, cases",
    ),
    (
        "sweep-unknown-case",
        lambda p: _sweep(p, SWEEP_OK + 'cases = ["all", "moon2"]\n'),
        r"key 'cases\[1\]': unknown value 'moon2'; allowed: nominal, earth, moon, sun, moon\+sun, j2, all",
    ),
    (
        "sweep-unknown-metric",
        lambda p: _sweep(p, SWEEP_OK + 'metric = "schwarzschild"\n'),
        r"key 'metric': unknown value 'schwarzschild'; allowed: paper, gcrs",
    ),
    (
        "sweep-zonal-with-paper-metric",
        lambda p: _sweep(p, SWEEP_OK + "zonal = 4\n"),
        r"key 'zonal': zonal degree 4: the EGM2008 zonal terms are available with metric 'gcrs' only; allowed: "
        r"an EGM2008 zonal degree 2\.\.6",
    ),
    (
        "sweep-unknown-body",
        lambda p: _sweep(p, SWEEP_OK + 'metric = "gcrs"\nbodies = ["venus", "pluto"]\n'),
        r"key 'bodies': unknown body 'pluto': valid moon, sun, venus, mars, jupiter; allowed: a list of distinct "
        r"bodies",
    ),
    (
        "sweep-planet-with-paper-metric",
        lambda p: _sweep(p, SWEEP_OK + 'bodies = ["mars"]\n'),
        r"key 'bodies': body 'mars' enters the GCRS metric only",
    ),
    (
        "sweep-empty-grid",
        lambda p: _sweep(p, SWEEP_OK.replace("radius_km = [15000.0]", "radius_km = []")),
        r"key 'radius_km': empty list \(an empty grid\)",
    ),
    (
        "sweep-duplicate-value",
        lambda p: _sweep(p, SWEEP_OK.replace("[19.0]", "[19.0, 19.0]")),
        r"key 't_hours': 19\.0 appears twice \(the values of an axis are distinct\)",
    ),
    (
        "sweep-bad-t-table",
        lambda p: _sweep(p, SWEEP_OK.replace("[19.0]", "{ start = 3.0, stop = 1.0, step = 1.0 }")),
        r"key 't_hours': start 3, stop 1, step 1 \(need finite, step > 0, stop >= start\)",
    ),
    (
        "sweep-radius-and-surfaces",
        lambda p: _sweep(p, SWEEP_OK + "surfaces = { height_m = [0.0] }\n"),
        r"keys 'radius_km' and 'surfaces': give exactly one",
    ),
    (
        "sweep-unknown-rule",
        lambda p: _sweep(p, SWEEP_OK + 'select = ["best"]\n'),
        r"key 'select\[0\]': unknown value 'best'; allowed: fixed, max-j, min-dd, min-gdop, all-in-view",
    ),
    (
        "sweep-rule-without-constellations",
        lambda p: _sweep(p, SWEEP_OK.replace("satellites = [2, 5, 20, 23]\n", "") + 'select = ["max-j"]\n'),
        r"key 'constellations': missing; select \['max-j'\] chooses among constellations",
    ),
    (
        "sweep-time-outside-span",
        lambda p: _sweep(p, SWEEP_OK.replace("[19.0]", "[2000.0]")),
        r"map epoch=2018-12-13T17:00:00 t_hours=2000 .*: t_hours = 2000 outside the integrated span",
    ),
    (
        "sweep-not-toml",
        lambda p: _sweep(p, "t_hours = [1.0\n"),
        r"config '.*sweep\.toml' is not valid TOML",
    ),
    (
        "sweep-missing-config",
        lambda p: ["sweep", str(p / "none.toml"), "--out", str(p / "s.zarr")],
        r"config '.*none\.toml' not found: pass an existing TOML file",
    ),
    (
        "sweep-out-is-a-file",
        lambda p: [*_sweep(p)[:3], str(_write(p / "f.zarr", "x")), "--workers", "0"],
        r"store path '.*f\.zarr' is a file, not a directory",
    ),
    (
        "sweep-out-under-a-file",
        lambda p: [*_sweep(p)[:3], str(_write(p / "f", "x") / "s.zarr"), "--workers", "0"],
        r"cannot create store '.*f/s\.zarr': '.*f' is a file, not a directory",
    ),
    (
        "sweep-out-not-a-store",
        lambda p: [*_sweep(p)[:3], str(_write(p / "d", "") and p), "--workers", "0"],
        r"exists and is not a sweep store: choose another --out \(nothing removed\)",
    ),
    (
        "sweep-bad-scheduler-address",
        lambda p: [*_sweep(p)[:4], "--scheduler", "localhost:8786"],
        r"--scheduler 'localhost:8786': expected an address tcp://HOST:PORT",
    ),
    (
        "sweep-unreachable-scheduler",
        lambda p: [*_sweep(p)[:4], "--scheduler", f"tcp://127.0.0.1:{_free_port()}", "--connect-timeout-s", "1"],
        r"cannot reach the Dask scheduler tcp://127\.0\.0\.1:\d+ within 1 s .*nothing was written",
    ),
    (
        "animate-not-a-store",
        lambda p: ["animate", str(p), "--out", str(p / "a.gif")],
        r"'.*' is not a sweep store \(made by rps-rs sweep\)",
    ),
    (
        "animate-bad-suffix",
        lambda p: ["animate", str(p), "--out", str(p / "a.avi")],
        r"--out '.*a\.avi': valid file names end in \.gif or \.mp4",
    ),
    (
        "sweep-summary-not-a-store",
        lambda p: ["sweep-summary", str(p), "--out", str(p / "o")],
        r"'.*' is not a sweep store \(made by rps-rs sweep\)",
    ),
]


def _write(path, content):
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return path


@pytest.mark.parametrize("argv, pattern", [r[1:] for r in CLI_ROWS], ids=[r[0] for r in CLI_ROWS])
def test_bad_cli_input_exits_nonzero_with_one_clear_line(tmp_path, argv, pattern):
    r = cli(*argv(tmp_path))
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    lines_ = r.stderr.strip().splitlines()
    assert len(lines_) == 1, r.stderr
    assert lines_[0].startswith("rps-rs ")
    assert __import__("re").search(pattern, lines_[0]), lines_[0]


def test_docs_errors_md_lists_every_catalogue_row():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "errors.md").read_text()
    missing = [r[0] for r in API_ROWS if f"`{r[0]}`" not in text]
    missing += [f"cli-{r[0]}" for r in CLI_ROWS if f"`cli-{r[0]}`" not in text]
    assert not missing, f"docs/errors.md lacks catalogue rows {missing}"
