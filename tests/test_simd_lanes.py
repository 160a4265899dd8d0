"""XT, TX and the in-view rules in SIMD lanes against the scalar code, bit for bit.

Oracle: the scalar solves of the same build in the same process
(``_core.set_simd(False)``, which ``RPS_RS_SIMD=0`` also selects at start-up).
The lanes (8 with AVX-512F, 4 with AVX2, both with FMA) must return exactly
the scalar bits: proper times, evaluation counts, statuses and XT's points;
TX's chosen events, both roots, admissibility and statuses; for any number
of users (partial lane groups), users anywhere from the ground to beyond
the orbits at any time, and odd inputs (non-finite, the Earth's centre);
and every field of all-in-view, max-j and min-gdop on perturbed lines (the
positions tables' lanes, the events' differences, max-j's scan).
On a CPU without the lanes both runs are the scalar code (the test still
runs, and says so in its skip-free assertion on ``simd_lanes``).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rps_rs import _core
from rps_rs.positioning.emission import emission_coordinates
from rps_rs.positioning.location import locate

RUNS = dict(max_examples=int(os.environ.get("RPS_HYPOTHESIS_EXAMPLES", 25)), deadline=None)
LINES = _core.WorldLines.nominal("galileo", [2, 5, 20, 23])


def _events(seed: int, n: int, r_lo: float, r_hi: float, t_max_s: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    ev = np.zeros((n, 4, 2))
    ev[:, 0, 0] = rng.uniform(0.0, t_max_s, n) * 299_792_458.0
    ev[:, 0, 1] = rng.uniform(-1e-4, 1e-4, n)
    ev[:, 1:, 0] = v * rng.uniform(r_lo, r_hi, n)[:, None]
    # a few odd users: non-finite, at the Earth's centre
    odd = rng.integers(0, 40, n)
    ev[odd == 1, 2, 0] = np.nan
    ev[odd == 2, 0, 0] = np.inf
    ev[odd == 3, 1:, :] = 0.0
    return ev


def _both(f):
    """f() with the SIMD lanes allowed, then with the scalar code only."""
    _core.set_simd(True)
    try:
        a = f()
        _core.set_simd(False)
        b = f()
    finally:
        _core.set_simd(True)
    return a, b


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@settings(**RUNS)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 40),
    r_lo=st.sampled_from([6.371e6, 1.5e7, 2.5e7]),
    span=st.sampled_from([1e6, 3e7, 1e8]),
    t_max_s=st.sampled_from([3600.0, 86_400.0, 7 * 86_400.0]),
)
def test_lanes_have_the_scalar_bits(seed, n, r_lo, span, t_max_s):
    ev = _events(seed, n, r_lo, r_lo + span, t_max_s)
    xt_simd, xt_scalar = _both(lambda: emission_coordinates(ev, LINES, points=True))
    for name in ("tau", "status", "evals", "points"):
        assert _same_bits(getattr(xt_simd, name), getattr(xt_scalar, name)), name
    tau = xt_scalar.tau
    tx_simd, tx_scalar = _both(lambda: locate(tau, LINES, choose="nearest", reference=ev))
    for name in ("event", "roots", "admissible", "status", "chi_class"):
        assert _same_bits(np.asarray(getattr(tx_simd, name)), np.asarray(getattr(tx_scalar, name))), name


def test_lane_width_follows_the_cpu_and_the_switch():
    """Oracle: the CPU features reported by ``cpu_features``; the switch and the environment variable."""
    f = _core.cpu_features()
    avx2 = f["avx2"] and f["fma"]
    want = 8 if f["avx512f"] and avx2 else 4 if avx2 else 1
    assert _core.simd_lanes() == want
    _core.set_simd(False)
    try:
        assert _core.simd_lanes() == 1
    finally:
        _core.set_simd(True)
    env = dict(os.environ, RPS_RS_SIMD="0")
    code = "from rps_rs import _core; print(_core.simd_lanes())"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "1"


def test_in_view_rules_on_perturbed_lines_have_the_scalar_bits():
    # the kernels the rules add beyond XT and TX: the positions tables' Horner chains in lanes (perturbed
    # lines), the events' float64 differences (Bancroft's rows, DOPs), max-j's screening scan and the
    # least squares' centre; oracle: the same calls with the scalar code only
    import healpy as hp

    from rps_rs import receiver_events, satellite_worldlines
    from rps_rs.positioning.in_view import position_in_view
    from rps_rs.receivers.timescales import utc_after
    from rps_rs.receivers.visibility import VisibleFrom, elevation_screen

    epoch, hours = "2018-12-13T17:00:00", 5.0
    theta, phi = hp.pix2ang(4, np.arange(192))
    rx = receiver_events(
        90 - np.degrees(theta), np.degrees(phi), 0.0, utc=utc_after(epoch, hours * 3600.0), epoch=epoch
    )
    lines = satellite_worldlines("galileo-fs,gps-sps", epoch, "all", (hours * 3600.0 + 1.0) * 299_792_458.0)
    for select in ("all-in-view", "max-j", "min-gdop"):
        simd, scalar = _both(
            lambda select=select: position_in_view(
                rx.events_dd,
                lines,
                select=select,
                visible_of=VisibleFrom(rx, 10.0),
                candidates_of=elevation_screen(rx, 10.0),
            )
        )
        assert np.all(simd.n_visible >= 4), select  # the rules ran for every receiver
        for name in simd.__dataclass_fields__:
            a, b = np.asarray(getattr(simd, name)), np.asarray(getattr(scalar, name))
            assert _same_bits(a, b), f"{select}: {name}"
