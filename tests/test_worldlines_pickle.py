"""Pickled world lines (``WorldLines.__reduce__``) evaluate bit for bit like the originals.

Oracle: the original set itself. Every kind of line the package makes is
pickled and read back: nominal circles (preset numbers and named
constellations), perturbed geodesics of the paper metric (bodies shared by the
set), Encke trajectories (nominal circle plus integrated deviation), and of
the GCRS metric with tidal planets; X, U and status of ``evaluate`` and the U-errors
of users must have the same bits. With their lookup tables built
(``build_tables``) a set ships them, as the bytes a fresh build gives.
Malformed states are refused with a ValueError, never a crash.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from rps_rs import WorldLines, integrate_orbits, satellite_worldlines, u_errors
from rps_rs.maps.users import healpix_users

TAU = np.array([[3.0e12, 0.0], [1.0e13, 1e-4], [2.9e13, -2e-5], [5.0e14, 0.0]])  # the last one outside a 2-period span


def same_bits(a, b) -> bool:
    return all(np.asarray(x).tobytes() == np.asarray(y).tobytes() for x, y in zip(a, b))


def lines_of_every_kind():
    yield "nominal galileo", WorldLines.nominal("galileo", [2, 5, 20, 23])
    yield "perturbed paper metric", integrate_orbits([2, 5, 20, 23], case="all").worldlines()
    yield "perturbed paper metric, encke", integrate_orbits([2, 5], case="all", integrator="encke").worldlines()
    yield "perturbed gcrs metric", integrate_orbits([1, 7], case="all", metric="gcrs").worldlines()
    planets = integrate_orbits([3], case="all", metric="gcrs", bodies="venus,jupiter")
    yield "perturbed gcrs metric, planets", planets.worldlines()
    mixed = satellite_worldlines("galileo-fs:A1,gps-sps:C1", "2024-03-20T00:00:00", "moon+sun", 3.0e13)
    yield "named constellations, nominal", mixed.nominal
    yield "named constellations, perturbed", mixed.perturbed


@pytest.mark.parametrize("name, lines", list(lines_of_every_kind()), ids=lambda x: x if isinstance(x, str) else "")
def test_pickled_world_lines_evaluate_bit_for_bit_like_the_originals(name, lines):
    back = pickle.loads(pickle.dumps(lines))
    assert back.labels == lines.labels and len(back) == len(lines)
    for i in range(len(lines)):
        assert back.span(i) == lines.span(i)
        assert same_bits(back.evaluate(i, TAU), lines.evaluate(i, TAU)), (name, i)


def test_pickled_pair_gives_the_same_u_errors_bit_for_bit():
    nominal = WorldLines.nominal("galileo", [2, 5, 20, 23])
    perturbed = integrate_orbits([2, 5, 20, 23], case="all").worldlines()
    users = healpix_users(4, 15_000_000.0, 19.0).events_dd
    a = u_errors(users, nominal, perturbed)
    b = u_errors(users, *pickle.loads(pickle.dumps((nominal, perturbed))))
    for k in ("delta_d_m", "delta_t_m", "jacobian", "tetra_volume", "status"):
        assert getattr(a, k).tobytes() == getattr(b, k).tobytes(), k


def test_a_truncated_or_altered_state_is_refused():
    lines = integrate_orbits([2], case="moon").worldlines()
    _, (labels, state) = lines.__reduce__()
    WorldLines._from_state(labels, state)  # the state itself reads back
    for bad in (state[:-8], state + b"\0" * 8, b"\0" * len(state), state[:-3]):
        with pytest.raises(ValueError, match="world-line state|not a world-line state"):
            WorldLines._from_state(labels, bad)
    with pytest.raises(ValueError, match="holds 1 lines but 2 labels"):
        WorldLines._from_state([*labels, "x"], state)


@pytest.mark.parametrize("name, lines", list(lines_of_every_kind()), ids=lambda x: x if isinstance(x, str) else "")
def test_built_tables_ship_as_the_bytes_a_fresh_build_gives(name, lines):
    # oracle: the tables built afresh in the reading process (build_tables on a set read back without them)
    lines = pickle.loads(pickle.dumps(lines))  # a copy whose tables no evaluation has built yet
    bare = pickle.dumps(lines)
    lines.build_tables()
    full = pickle.dumps(lines)
    assert (len(full) > len(bare)) == ("perturbed" in name), name  # analytic lines have no tables
    fresh = pickle.loads(bare)
    fresh.build_tables()
    assert pickle.dumps(fresh) == full, name
    shipped = pickle.loads(full)
    assert pickle.dumps(shipped) == full, name  # read back with its tables, not rebuilt
    for i in range(len(lines)):
        assert same_bits(shipped.evaluate(i, TAU), lines.evaluate(i, TAU)), (name, i)


def test_u_errors_with_shipped_tables_have_the_bits_of_tables_built_on_first_use():
    nominal = WorldLines.nominal("galileo", [2, 5, 20, 23])
    perturbed = integrate_orbits([2, 5, 20, 23], case="all").worldlines()
    users = healpix_users(4, 15_000_000.0, 19.0).events_dd
    on_first_use = u_errors(users, nominal, pickle.loads(pickle.dumps(perturbed)))
    perturbed.build_tables()
    shipped = u_errors(users, nominal, pickle.loads(pickle.dumps(perturbed)))
    for k in ("delta_d_m", "delta_t_m", "jacobian", "tetra_volume", "status"):
        assert getattr(on_first_use, k).tobytes() == getattr(shipped, k).tobytes(), k
