"""Rust GCRS-metric world lines against the independent heyoka oracle
(tests/reference_data/heyoka_gcrs_orbits.json, written only by
``python scripts/heyoka_reference.py --metric gcrs``: Taylor method in real128,
the GCRS metric's geodesic with every derivative of the metric taken by
heyoka's diff, the bodies integrated with the satellite in proper time,
initial data in mpmath).

Budget (issue 12): the geocentric position at tau_end (two periods) and
R_max - R_min agree to <= 1e-9 m, for the six cases at the Galileo radius and
at 5e4 km.
"""

import json
import os
from decimal import Decimal, getcontext

import pytest

from rps_rs.worldlines.orbits import integrate_orbits

getcontext().prec = 50
REF = os.path.join(os.path.dirname(__file__), "reference_data", "heyoka_gcrs_orbits.json")
RADIUS_M = {"galileo": None, "r50000km": 5e7}


def _load():
    assert os.path.exists(REF), "missing tests/reference_data/heyoka_gcrs_orbits.json (scripts/heyoka_reference.py)"
    with open(REF) as f:
        return json.load(f)


def _pairs():
    return [(orbit, case) for orbit, o in _load()["orbits"].items() for case in o["cases"]]


def _dd(p):
    return Decimal(float(p[0])) + Decimal(float(p[1]))


def test_reference_covers_six_cases_at_two_radii():
    assert sorted(_pairs()) == sorted(
        (o, c) for o in RADIUS_M for c in ("earth", "moon", "sun", "moon+sun", "j2", "all")
    )


@pytest.mark.parametrize("orbit, case", _pairs())
def test_gcrs_state_and_radial_swing_match_heyoka_real128_within_1e_9_m(orbit, case):
    ref = _load()["orbits"][orbit]["cases"][case]
    res = integrate_orbits([1], case=case, radius_m=RADIUS_M[orbit], metric="gcrs")
    s = res.summary(0)
    d_range = abs(Decimal(s["r_max_minus_r_min_m_str"]) - Decimal(ref["r_max_minus_r_min_m_str"]))
    x, u, status = res.worldlines().evaluate(0, res.tau_end_dd(0))
    assert status[0] == 0
    st = ref["state_tau_end"]
    d_pos = max(abs(_dd(x[0, 1 + k]) - Decimal(st["x_geo_m"][k])) for k in range(3))
    print(f"{orbit} {case}: |dx| {float(d_pos):.2e} m, |d(R_max - R_min)| {float(d_range):.2e} m")
    assert d_range <= Decimal("1e-9")
    assert abs(_dd(x[0, 0]) - Decimal(st["t_m"])) <= Decimal("1e-9")  # coordinate time, metres
    assert d_pos <= Decimal("1e-9")  # metres
    for k in range(3):
        assert abs(_dd(u[0, 1 + k]) - Decimal(st["u_geo"][k])) <= Decimal("1e-22")  # v/c
    assert s["u0_minus_gamma"] == pytest.approx(ref["u0_minus_gamma"], rel=1e-10, abs=1e-24)
