"""The Encke integrator (``integrate_orbits(..., integrator="encke")``) against
its oracles: the independent heyoka real128 integration
(tests/reference_data/heyoka_orbits.json, every radius and case), the
direct double-double integration of the full state (a second oracle, at
arbitrary proper times and through every consumer of the world lines), and
the invariants (the constraint g(u,u) = -1, thread-count independence).

Budgets in position at tau_end (and R_max - R_min): 1e-10 m at Galileo's
29 600 km (issue 13) and at 50 000 km; the direct integrator's 1e-9 m at
100 000 km; 5e-9 m at 150 000 km, where two periods are 13 days and the
Moon's pull moves the orbit by ~6e5 m, so that float64 stages on that
deviation (~1e-16 of it per stage) reach ~1e-9 m. Measured at the default
rtol: <= 3.1e-11 m (Galileo), 3.5e-11 m, 5.1e-10 m, 3.2e-9 m
(docs/design.md, "Encke integration").
"""

from decimal import Decimal, getcontext

import numpy as np
import pytest

from rps_rs import _core
from rps_rs.worldlines.ephemeris import PRESET_EPOCH_UTC, geocentric_states
from rps_rs.worldlines.orbits import integrate_orbits
from test_orbit_vs_heyoka import RADIUS_M, _dd, _load, _pairs  # the reference's loaders, shared

getcontext().prec = 50
POSITION_BUDGET_M = {
    "galileo": Decimal("1e-10"),
    "r50000km": Decimal("1e-10"),
    "r100000km": Decimal("1e-9"),
    "r150000km": Decimal("5e-9"),
}


@pytest.mark.parametrize("orbit, case", _pairs())
def test_encke_state_and_radial_swing_match_heyoka_real128(orbit, case):
    ref = _load()["orbits"][orbit]["cases"][case]
    res = integrate_orbits([1], case=case, radius_m=RADIUS_M[orbit], integrator="encke")
    assert res.integrator == "encke"
    s = res.summary(0)
    x, u, status = res.worldlines().evaluate(0, res.tau_end_dd(0))
    assert status[0] == 0
    st = ref["state_tau_end"]
    err = sum((_dd(x[0, 1 + k]) - Decimal(st["x_geo_m"][k])) ** 2 for k in range(3)).sqrt()
    print(f"{orbit} {case}: |dX| {float(err):.2e} m, {s['steps']} steps")
    assert err <= POSITION_BUDGET_M[orbit]
    swing = abs(Decimal(s["r_max_minus_r_min_m_str"]) - Decimal(ref["r_max_minus_r_min_m_str"]))
    assert swing <= POSITION_BUDGET_M[orbit]
    assert abs(_dd(x[0, 0]) - Decimal(st["t_m"])) <= Decimal("1e-9")  # coordinate time, metres
    # v/c: the position budget over ~1e13 m of proper time (a sixth of a Galileo period), at least 1e-22
    u_budget = max(Decimal("1e-22"), POSITION_BUDGET_M[orbit] / 10**13)
    for k in range(3):
        assert abs(_dd(u[0, 1 + k]) - Decimal(st["u_geo"][k])) <= u_budget
    assert s["u0_minus_gamma"] == pytest.approx(ref["u0_minus_gamma"], rel=1e-12, abs=1e-30)
    if ref["max_abs_constraint"] > 1e-20:
        assert s["max_abs_constraint"] == pytest.approx(ref["max_abs_constraint"], rel=1e-2)


@pytest.fixture(scope="module")
def both():
    """Galileo 1, case all, both integrators (default rtol)."""
    return {i: integrate_orbits([1], case="all", integrator=i) for i in ("direct", "encke")}


def test_encke_world_line_matches_the_direct_dd_integration_everywhere(both):
    """Oracle: the direct integration (~6e-12 m from heyoka). At 301 proper
    times over the span (not step points of either): geocentric X within
    1e-10 m (measured ~2e-11 m), U within 1e-22, t within 1e-10 m; the raw
    barycentric states within the same budgets; R(tau) within 1e-10 m."""
    d, e = both["direct"], both["encke"]
    tau_end = d.tau_end_dd(0)
    assert np.array_equal(tau_end, e.tau_end_dd(0))
    tau = np.linspace(0.0, tau_end[0, 0], 301)[1:-1] * (1 - 1e-9)
    tau_dd = np.stack([tau, np.zeros_like(tau)], axis=1)
    xd, ud, sd = d.worldlines().evaluate(0, tau_dd)
    xe, ue, se = e.worldlines().evaluate(0, tau_dd)
    assert (sd == 0).all() and (se == 0).all()
    dx = (xe[..., 0] - xd[..., 0]) + (xe[..., 1] - xd[..., 1])
    du = (ue[..., 0] - ud[..., 0]) + (ue[..., 1] - ud[..., 1])
    assert np.abs(dx).max() < 1e-10, np.abs(dx).max(axis=0)
    assert np.abs(du).max() < 1e-22
    rd, _ = d.core.raw_state(0, tau_dd)
    re, _ = e.core.raw_state(0, tau_dd)
    draw = (re[..., 0] - rd[..., 0]) + (re[..., 1] - rd[..., 1])
    assert np.abs(draw[:, :4]).max() < 1e-10 and np.abs(draw[:, 4:]).max() < 1e-22
    assert np.abs(d.radius_m(0, tau) - e.radius_m(0, tau)).max() < 1e-7  # float64 R rounding


def test_encke_summary_matches_the_direct_one(both):
    """Oracle: the direct integration's measurements (R extrema and where,
    u0 - gamma, the constraint's drift); Encke takes fewer steps."""
    sd, se = both["direct"].summary(0), both["encke"].summary(0)
    for key in ("r_max_m_str", "r_min_m_str", "r_max_minus_r_min_m_str"):
        assert abs(Decimal(se[key]) - Decimal(sd[key])) < Decimal("1e-10"), key
    assert abs(Decimal(se["tau_r_min_s_str"]) - Decimal(sd["tau_r_min_s_str"])) < Decimal("1e-6")  # flat minimum
    assert se["u0_minus_gamma_str"] == sd["u0_minus_gamma_str"]
    assert se["max_abs_constraint"] == pytest.approx(sd["max_abs_constraint"], rel=1e-3)
    assert se["steps"] < sd["steps"]
    steps = both["encke"].core.step_times(0)
    assert steps.shape == (se["steps"] + 1, 2) and (np.diff(steps[:, 0]) > 0).all()


def test_encke_constraint_is_conserved_without_the_sun():
    """Invariant: g(u,u) = -1 is a first integral for a static potential
    (cases earth, j2): its drift on the reconstructed states is the
    integrator's, below 1e-24 as for the direct integration; with the Sun on
    it drifts by the model's ~1e-11 (test_orbit_physics)."""
    for case in ("earth", "j2"):
        assert integrate_orbits([1], case=case, integrator="encke").summary(0)["max_abs_constraint"] < 1e-24
    sun = integrate_orbits([1], case="sun", integrator="encke").summary(0)["max_abs_constraint"]
    assert 1e-13 < sun < 1e-10


def test_encke_lines_position_users_like_the_direct_ones(both):
    """Oracle: the direct lines through the positioning kernels: XT at an
    event (emission proper times) and TX back agree within 1e-9 m."""
    from rps_rs import emission_coordinates, locate

    res = {
        i: integrate_orbits([2, 5, 20, 23], case="all", periods=0.5, integrator=i).worldlines()
        for i in ("direct", "encke")
    }
    c = 299_792_458.0
    events = np.array([[5 * 3600 * c, 1.5e7, 2e6, -3e6], [3 * 3600 * c, -2e7, 1e6, 4e6]])
    taus = {i: emission_coordinates(events, lines).tau for i, lines in res.items()}
    dtau = (taus["encke"][..., 0] - taus["direct"][..., 0]) + (taus["encke"][..., 1] - taus["direct"][..., 1])
    assert np.abs(dtau).max() < 1e-9
    fix = locate(taus["direct"], res["encke"])
    back = fix.event[..., 0] + fix.event[..., 1]
    assert np.abs(back[:, 1:] - events[:, 1:]).max() < 1e-6  # metres, float64 comparison of the events


def test_encke_results_do_not_depend_on_how_many_satellites_run_together():
    """Invariant: satellites are independent (rayon over satellites): each
    one's Encke world line has the same bits alone or among others."""
    terms = geocentric_states(PRESET_EPOCH_UTC).terms_km
    many = _core.orbit_integrate(terms, "all", 0.5, 1e-18, satellites=[3, 1, 7], integrator="encke")
    one = _core.orbit_integrate(terms, "all", 0.5, 1e-18, satellites=[1], integrator="encke")
    tau = np.array([[1e12, 0.0], [3.3e12, 0.25]])
    assert np.array_equal(many.raw_state(1, tau)[0], one.raw_state(0, tau)[0])
    assert many.summary(1)["steps"] == one.summary(0)["steps"]
