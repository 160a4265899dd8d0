"""``--metric gcrs`` for maps, tracks and the world-line API, and ``--bodies`` (Venus, Mars, Jupiter).

Oracles, one per test: the world lines a map or track integrates in the GCRS metric are the ones
:func:`integrate_orbits` gives for the same metric (same bits, so the metric reaches them and nothing
else changes); the paper metric's are unchanged by the new arguments (same bits); the propagated
planets against skyfield's DE421 positions (an independent reader of the kernel, its own time
arguments); g(u,u) = -1 stays a first integral with every body moving; the planets' tidal effect on
R_max - R_min against its order of magnitude GM_B R^2 / D^3 (a wrong GM, row or unit shows as
orders of magnitude).
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from rps_rs import receiver_track, satellite_worldlines
from rps_rs.constants import C_M_S
from rps_rs.dd import to_float
from rps_rs.maps.solvers import RealSolvers
from rps_rs.worldlines.metric import metric_choice
from rps_rs.worldlines.orbits import integrate_orbits

SATS = (2, 5, 20, 23)
GCRS = metric_choice("gcrs", 4, "jupiter")


def _positions(lines, tau_m):
    tau = np.array([[tau_m, 0.0]])
    return np.stack([to_float(lines.evaluate(i, tau)[0][0]) for i in range(len(lines))])


def test_map_worldlines_in_the_gcrs_metric_are_integrate_orbits_own():
    pair = RealSolvers(metric=GCRS).build_worldlines(satellites=SATS, case="all", t_hours=19.0)
    direct = integrate_orbits(list(SATS), case="all", metric="gcrs", zonal=4, bodies=["jupiter"]).worldlines()
    paper = RealSolvers().build_worldlines(satellites=SATS, case="all", t_hours=19.0)
    for tau in (0.0, 3.0e13, 6.8e4 * C_M_S):
        assert np.array_equal(_positions(pair.perturbed, tau), _positions(direct, tau))
    assert pair.metric == GCRS and paper.metric.is_default
    # the metrics differ by metres at 19 h (the paper's clock rate and 1PN terms), not by nothing
    d = np.abs(_positions(pair.perturbed, 6.8e4 * C_M_S) - _positions(paper.perturbed, 6.8e4 * C_M_S))
    assert 1e-3 < d[:, 1:].max() < 1e5


def test_paper_worldlines_are_unchanged_by_the_metric_arguments():
    explicit = integrate_orbits([1], case="all", metric="paper", zonal=2, bodies=()).worldlines()
    default = integrate_orbits([1], case="all").worldlines()
    for tau in (1.0e12, 2.0e13):
        assert np.array_equal(_positions(explicit, tau), _positions(default, tau))


def test_track_worldlines_follow_the_metric_and_the_summary_says_so(tmp_path):
    ids = "galileo-fs:A1,gps-sps:B2"
    a = satellite_worldlines(ids, "2024-03-20T00:00:00Z", "all", 3.0e12, metric=GCRS)
    b = satellite_worldlines(ids, "2024-03-20T00:00:00Z", "all", 3.0e12)
    pa, pb = _positions(a.perturbed, 2.9e12), _positions(b.perturbed, 2.9e12)
    assert 1e-3 < np.abs(pa - pb)[:, 1:].max() < 1e5
    run = receiver_track(
        39.47, -0.38, 50.0, "2024-03-20T00:00:00Z", 0.5, 900.0, "galileo-fs", "max-j", "all", tmp_path,
        metric="gcrs", zonal=4, bodies="jupiter",
    )  # fmt: skip
    s = json.loads((run.out_dir / "summary.json").read_text())
    assert (s["metric"], s["zonal"], s["bodies"]) == ("gcrs", 4, ["jupiter"])


def test_gcrs_map_summary_records_the_metric_and_the_paper_map_does_not(tmp_path):
    from rps_rs.maps import pipeline as maps
    from rps_rs.maps.solvers import MAP_STATUS_CODES

    out = {}
    for name, solvers in (("gcrs", RealSolvers(metric=GCRS)), ("paper", RealSolvers())):
        run = maps.uerror_map(
            2, 15000.0, 19.0, SATS, "all", "paper", 50.0, tmp_path / name, solvers.compute,
            build_worldlines=solvers.build_worldlines, codes=MAP_STATUS_CODES, solver_tag=solvers.tag(),
        )  # fmt: skip
        out[name] = run.summary
    assert (out["gcrs"]["metric"], out["gcrs"]["zonal"], out["gcrs"]["bodies"]) == ("gcrs", 4, ["jupiter"])
    assert "metric" not in out["paper"]
    assert out["gcrs"]["delta_d_km_median"] != out["paper"]["delta_d_km_median"]


def _bodies_positions(res, t_m):
    """(N, 3 per body) positions of the propagated bodies at coordinate times t_m (metres)."""
    st, status = res.core.bodies_state(np.stack([t_m, np.zeros_like(t_m)], axis=1))
    assert np.all(status == 0)
    return to_float(st)


@pytest.fixture(scope="module")
def planets_run():
    return integrate_orbits([1], case="all", metric="gcrs", bodies="venus,mars,jupiter")


def test_propagated_planets_follow_skyfield_de421(planets_run):
    """The Newtonian bodies' Venus, Mars and Jupiter (geocentric) against skyfield over the span.

    Budget 1 km: the propagation keeps six bodies (no other planets, no relativity), which over
    28 h moves a geocentric planet by metres; a wrong segment, sign or unit is >= 1e6 km.
    """
    from skyfield.api import load
    from skyfield.jpllib import SpiceKernel

    from rps_rs.worldlines.ephemeris import default_spk_path, utc_to_tdb_jd

    res = planets_run
    names = res.core.body_names
    assert names == ["earth", "moon", "sun", "venus", "mars", "jupiter"]
    pos = _bodies_positions(res, np.linspace(0.0, 2.9e13, 7))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        eph = SpiceKernel(default_spk_path())
    ts = load.timescale(builtin=True)
    jd1, jd2 = utc_to_tdb_jd(res.epoch)
    t = ts.tdb_jd(jd1 + jd2 + np.linspace(0.0, 2.9e13, 7) / C_M_S / 86400.0)
    for k, key in ((3, "venus"), (4, "mars barycenter"), (5, "jupiter barycenter")):
        ref = (eph[key] - eph["earth"]).at(t).position.m.T
        ours = pos[:, 6 * k : 6 * k + 3] - pos[:, 0:3]
        err = np.linalg.norm(ours - ref, axis=1).max()
        print(f"{key}: max |ours - skyfield| = {err:.3f} m")
        assert err < 1e3


def test_constraint_stays_a_first_integral_with_the_planets(planets_run):
    """|g(u,u) + 1| <= 1e-20 with all five bodies moving (measured 2.4e-30)."""
    assert planets_run.summary(0)["max_abs_constraint"] <= 1e-20


def test_planets_tidal_effect_on_the_swing_has_its_order_of_magnitude(planets_run):
    """R_max - R_min moves, with the planets, by about sum_B R (GM_B R / D_B^3) / (GM_E / R^2).

    Oracle: each planet's tidal acceleration over the Earth's at the orbit radius R, times R, at the
    planets' geocentric distances D_B at the epoch (Venus near inferior conjunction dominates in
    Dec 2018); the measured change must lie within a factor 30 of the sum (the quadrupole's angular
    factor and the orbit's response). A wrong GM or unit is orders of magnitude off.
    """
    from rps_rs import constants as k

    base = integrate_orbits([1], case="all", metric="gcrs").summary(0)["r_max_minus_r_min_m"]
    moved = abs(planets_run.summary(0)["r_max_minus_r_min_m"] - base)
    pos = _bodies_positions(planets_run, np.array([0.0]))[0]
    gm = {3: k.GM_VENUS_M3_S2, 4: k.GM_MARS_SYSTEM_M3_S2, 5: k.GM_JUPITER_SYSTEM_M3_S2}
    r = 2.9994e7
    scale = sum(r * (g * r / np.linalg.norm(pos[6 * i : 6 * i + 3] - pos[:3]) ** 3) / (k.GM_EARTH_M3_S2 / r**2)
                for i, g in gm.items())  # fmt: skip
    print(f"|change| = {moved:.3e} m, scale {scale:.3e} m")
    assert scale / 30 < moved < scale * 30
