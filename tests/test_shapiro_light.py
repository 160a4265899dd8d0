"""Shapiro light: the delay, XT and TX on the Shapiro light cones, the S-error.

Oracles: the closed formulas of the Earth's and the Sun's (tidal) Shapiro delay
evaluated in mpmath at 50 digits, and the same delays as the quadrature
2 * integral of W along the segment (mpmath.quad), independent of the closed
forms; the true event of a round trip; the light-cone condition re-evaluated
in mpmath; Minkowski light as the GM -> 0 limit; the first-order scaling of
the S-error with GM.
"""

from __future__ import annotations

import json

import mpmath as mp
import numpy as np
import pytest

from rps_rs import MAP_STATUS_CODES, RealSolvers, _core, s_errors, uerror_map
from rps_rs.constants import C_M_S, GM_EARTH_M3_S2, GM_SUN_M3_S2
from rps_rs.maps.users import healpix_users
from rps_rs.positioning.emission import emission_coordinates, emission_geometry
from rps_rs.positioning.light import light_model
from rps_rs.positioning.location import locate

mp.mp.dps = 50
SUN = (1.2e11, -8.1e10, -3.5e10)
C2 = mp.mpf(C_M_S) ** 2


def pairs(n, seed=7):
    """Emitters at 20000..30000 km, receivers at 6378..50000 km (metres, float64)."""
    rng = np.random.default_rng(seed)

    def points(lo, hi):
        v = rng.normal(size=(n, 3))
        return v / np.linalg.norm(v, axis=1)[:, None] * rng.uniform(lo, hi, size=(n, 1))

    return points(2.0e7, 3.0e7), points(6.378e6, 5.0e7)


def dd_rows(xyz):
    rows = np.zeros((len(xyz), 4, 2))
    rows[:, 1:, 0] = xyz
    return np.ascontiguousarray(rows.reshape(-1, 2))


def closed_delay(xa, x, sun=None):
    xa, x = [mp.matrix([mp.mpf(float(c)) for c in v]) for v in (xa, x)]
    rho = mp.norm(x - xa)
    gm_e = mp.mpf(GM_EARTH_M3_S2) / C2

    def log_term(p, q):
        a = mp.norm(p) + mp.norm(q)
        return mp.log((a + rho) / (a - rho))

    d = 2 * gm_e * log_term(xa, x)
    if sun is not None:
        s = mp.matrix([mp.mpf(c) for c in sun])
        big_r = mp.norm(s)
        mid = (xa + x) / 2
        lin = rho / big_r + rho * (mid.T * s)[0] / big_r**3
        d += 2 * mp.mpf(GM_SUN_M3_S2) / C2 * (log_term(xa - s, x - s) - lin)
    return d


def quadrature_delay(xa, x, sun=None):
    """2 * integral of W (Earth monopole + the Sun's tidal potential) along the segment."""
    xa, x = [mp.matrix([mp.mpf(float(c)) for c in v]) for v in (xa, x)]
    rho = mp.norm(x - xa)
    gm_e, gm_s = mp.mpf(GM_EARTH_M3_S2) / C2, mp.mpf(GM_SUN_M3_S2) / C2
    s = None if sun is None else mp.matrix([mp.mpf(c) for c in sun])

    def w(u):
        y = xa + (x - xa) * u
        val = gm_e / mp.norm(y)
        if s is not None:
            big_r = mp.norm(s)
            val += gm_s * (1 / mp.norm(y - s) - 1 / big_r - (y.T * s)[0] / big_r**3)
        return val

    return 2 * rho * mp.quad(w, [0, 0.5, 1])


@pytest.mark.parametrize("with_sun", [False, True], ids=["earth", "earth+sun"])
def test_delay_matches_the_closed_formula_and_the_quadrature_in_mpmath(with_sun):
    xa, x = pairs(40)
    light = _core.ShapiroLight(["earth", "sun"] if with_sun else ["earth"], SUN if with_sun else None)
    got = light.delay(dd_rows(xa), dd_rows(x))
    sun = SUN if with_sun else None
    for i in range(len(xa)):
        closed = closed_delay(xa[i], x[i], sun)
        ours = mp.mpf(got[i, 0]) + mp.mpf(got[i, 1])
        assert abs(ours - closed) <= 1e-20, (i, float(ours - closed))  # metres
        if i < 8:
            assert abs(quadrature_delay(xa[i], x[i], sun) - closed) <= 1e-20
    # magnitudes: the Earth's term 1 mm .. 10 cm for these pairs, the Sun's tidal term < 1e-7 m
    earth_only = _core.ShapiroLight(["earth"]).delay(dd_rows(xa), dd_rows(x))[:, 0]
    assert 1e-3 < earth_only.min() and earth_only.max() < 0.1
    if with_sun:
        assert np.abs(got[:, 0] - earth_only).max() < 1e-7


def nominal(sats=(2, 5, 20, 23)):
    return _core.WorldLines.nominal("galileo", list(sats), False)


def test_xt_then_tx_on_shapiro_light_returns_the_event_on_the_cones():
    # oracle: the true event (|J| > 1e-3: 1e-15 m) and the cone condition
    # t - t_A - rho - Delta = 0 re-evaluated in mpmath (1e-16 m)
    lines = nominal()
    users = healpix_users(4, 1.5e7, 19.0)
    ev = users.events_dd
    for light in ("shapiro", light_model("shapiro", "earth,sun", t_s=19 * 3600.0)):
        xt = emission_coordinates(ev, lines, light=light)
        assert (xt.status == 0).all()
        fix = locate(xt.tau, lines, choose="nearest", reference=ev, light=light)
        j = emission_geometry(ev, lines, xt.tau).jacobian
        good = (np.abs(j) > 1e-3) & np.isin(fix.status, (0, 5))
        assert good.sum() > 150
        err = fix.event[..., 0] - ev[..., 0] + (fix.event[..., 1] - ev[..., 1])
        assert np.abs(err[good]).max() <= 1e-15
        sun = None if isinstance(light, str) else light.sun_position_m
        for i in np.flatnonzero(good)[:6]:
            x = [mp.mpf(fix.event[i, k, 0]) + mp.mpf(fix.event[i, k, 1]) for k in range(4)]
            for a in range(4):
                g, _, _ = lines.evaluate(a, xt.tau[i, a].reshape(1, 2))
                ga = [mp.mpf(g[0, k, 0]) + mp.mpf(g[0, k, 1]) for k in range(4)]
                rho = mp.sqrt(sum((x[k] - ga[k]) ** 2 for k in (1, 2, 3)))
                delay = closed_delay([float(ga[k]) for k in (1, 2, 3)], [float(x[k]) for k in (1, 2, 3)], sun)
                # the float64 rounding of the positions moves the delay by < 1e-24 m
                assert abs(x[0] - ga[0] - rho - delay) <= 1e-16


def test_zero_gm_is_minkowski():
    # oracle: Minkowski light. XT bits equal; TX within 1e-18 m
    lines = nominal()
    ev = healpix_users(2, 1.5e7, 19.0).events_dd
    zero = _core.ShapiroLight(["earth"], gm_earth_m3_s2=0.0)
    a, b = emission_coordinates(ev, lines), emission_coordinates(ev, lines, light=zero)
    assert np.array_equal(a.tau, b.tau)
    fa = locate(a.tau, lines, choose="nearest", reference=ev)
    fb = locate(a.tau, lines, choose="nearest", reference=ev, light=zero)
    assert np.array_equal(fa.status, fb.status)
    ok = fa.status == 0
    assert np.abs((fa.event - fb.event).sum(axis=-1)[ok]).max() <= 1e-18


def test_s_error_is_first_order_in_gm_and_zero_without_it():
    # oracle: first order in GM. Doubling GM doubles the S-error to 1e-6
    # relative (the second-order term is ~Delta / rho ~ 1e-9 relative)
    lines = nominal()
    ev = healpix_users(2, 1.5e7, 19.0).events_dd
    one = s_errors(ev, lines, _core.ShapiroLight(["earth"]))
    two = s_errors(ev, lines, _core.ShapiroLight(["earth"], gm_earth_m3_s2=2 * GM_EARTH_M3_S2))
    ok = (one.status == 0) & (np.abs(one.jacobian) > 1e-2)
    assert ok.sum() > 30
    np.testing.assert_allclose(two.delta_d_m[ok], 2 * one.delta_d_m[ok], rtol=1e-6)
    zero = s_errors(ev, lines, _core.ShapiroLight(["earth"], gm_earth_m3_s2=0.0))
    assert np.nanmax(zero.delta_d_m[ok]) <= 1e-15


def test_s_error_map_on_a_small_sphere(tmp_path):
    # invariants: the U-error map's files; summary records quantity and light;
    # every user solved; the S-error finite, positive and below 1 m (a few cm
    # of delay amplified by the geometry); the Sun's tidal term moves it < 1e-6 m
    solvers = RealSolvers()
    runs = {}
    for bodies in ("earth", "earth,sun"):
        out = tmp_path / bodies
        runs[bodies] = uerror_map(
            2,
            15000.0,
            19.0,
            (2, 5, 20, 23),
            "nominal",
            "paper",
            50.0,
            out,
            solvers.compute,
            build_worldlines=solvers.build_worldlines,
            codes=MAP_STATUS_CODES,
            quantity="s-error",
            light=light_model("shapiro", bodies),
        )
        names = {p.name for p in out.iterdir()}
        assert {"delta_d_m.npy", "delta_t_m.npy", "status.npy", "delta_d_km.fits", "map.png", "summary.json"} <= names
        s = json.loads((out / "summary.json").read_text())
        assert (s["quantity"], s["light"], s["shapiro_bodies"]) == ("s-error", "shapiro", bodies.split(","))
        assert s["n_failed"] == 0 and s["n_users"] == 48
    d = {k: np.load(tmp_path / k / "delta_d_m.npy") for k in runs}
    assert np.isfinite(d["earth"]).all() and (d["earth"] > 0).all() and d["earth"].max() < 1.0
    assert np.abs(d["earth,sun"] - d["earth"]).max() < 1e-6


def test_track_on_shapiro_light_round_trips_and_records_the_light(tmp_path):
    # oracle: the true receiver event (case nominal: the same world lines for XT and TX, so
    # Delta_d is the Shapiro XT -> TX round trip, <= 1e-6 m for every epoch with |J| not tiny)
    # and the Minkowski track's choice of satellites (max-j: J moves by ~1e-9 relative)
    from rps_rs import receiver_track

    kw = dict(select="max-j", case="nominal", mask_deg=10.0)
    site = (39.47, -0.38, 50.0, "2024-03-20T00:00:00Z", 0.5, 600.0, "galileo-fs,gps-sps")
    shap = receiver_track(*site, out_dir=tmp_path / "s", light="shapiro", **kw)
    mink = receiver_track(*site, out_dir=tmp_path / "m", **kw)
    assert (shap.summary["light"], shap.summary["shapiro_bodies"]) == ("shapiro", ["earth"])
    assert "light" not in mink.summary
    assert shap.summary["delta_d_m_max"] <= 1e-6
    read = lambda run: (run.out_dir / "track.csv").read_text().splitlines()  # noqa: E731
    sats = lambda rows: [r.split(",")[3] for r in rows]  # noqa: E731
    assert sats(read(shap)) == sats(read(mink))
