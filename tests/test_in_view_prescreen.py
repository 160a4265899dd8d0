"""The elevation pre-screen of position_in_view (receivers.visibility.elevation_screen).

Oracles: the same users positioned without the pre-screen (every field of the
result bit for bit: the screen only skips XT for satellites that cannot be in
view), and a brute-force float64 elevation of the approximate points
(visibility's atan2 elevation, away from the threshold by 1e-6 degrees).
"""

from __future__ import annotations

import healpy as hp
import numpy as np
import pytest

from rps_rs import receiver_events, satellite_worldlines, visibility
from rps_rs.positioning.in_view import _approximate_points, position_in_view
from rps_rs.receivers.timescales import utc_after
from rps_rs.receivers.visibility import SCREEN_MARGIN_DEG, elevation_screen

EPOCH = "2018-12-13T17:00:00"


@pytest.fixture(scope="module")
def scene():
    nside = 4
    theta, phi = hp.pix2ang(nside, np.arange(12 * nside * nside))
    rx = receiver_events(90 - np.degrees(theta), np.degrees(phi), 0.0, utc=utc_after(EPOCH, 7200.0), epoch=EPOCH)
    return rx, satellite_worldlines("galileo-fs,gps-sps", EPOCH, "nominal", None)


def test_the_screen_marks_exactly_the_points_above_mask_minus_margin(scene):
    rx, lines = scene
    approx, _ = _approximate_points(lines.nominal, rx.events_dd[:, 0, 0])
    el = visibility(rx, approx, mask_deg=0.0).elevation_deg
    for mask in (0.0, 10.0, 30.0):
        marked = elevation_screen(rx, mask)(approx)
        clear = np.abs(el - (mask - SCREEN_MARGIN_DEG)) > 1e-6
        np.testing.assert_array_equal(marked[clear], el[clear] >= mask - SCREEN_MARGIN_DEG)
        assert 0 < marked.sum() < marked.size
    nan = approx.copy()
    nan[0, 3] = np.nan
    assert elevation_screen(rx, 10.0)(nan)[0, 3]


@pytest.mark.parametrize("select", ["max-j", "all-in-view", "min-gdop"])
def test_the_prescreen_changes_no_result(scene, select):
    rx, lines = scene

    def visible_of(emission):
        return visibility(rx, emission, mask_deg=10.0).visible

    assert _approximate_points(lines.nominal, rx.events_dd[:, 0, 0]) is not None  # the screen is used
    ref = position_in_view(rx.events_dd, lines, select=select, visible_of=visible_of)
    ours = position_in_view(
        rx.events_dd, lines, select=select, visible_of=visible_of, candidates_of=elevation_screen(rx, 10.0)
    )
    for name in ref.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(ours, name), getattr(ref, name), err_msg=name)
    assert ref.n_visible.min() >= 4
