"""The one-pass all-in-view kernel (rust/src/position/in_view.rs) against the step-by-step pipeline.

Oracle: ``position_in_view(select="all-in-view")`` with plain callables for the visibility and the
pre-screen, which run XT, visibility, the least squares and the DOPs as separate kernels over
(users x satellites) arrays; the one-pass kernel (taken for a ``VisibleFrom`` and an
``ElevationScreen`` of the same receivers) must give every field of the result bit for bit, for any
chunk and thread count, on perturbed and nominal lines, with and without the pre-screen.
"""

from __future__ import annotations

import healpy as hp
import numpy as np
import pytest

from rps_rs import Status, receiver_events, satellite_worldlines
from rps_rs.positioning.in_view import position_in_view
from rps_rs.receivers.timescales import utc_after
from rps_rs.receivers.visibility import VisibleFrom, elevation_screen, visible

EPOCH = "2018-12-13T17:00:00"
HOURS = 5.0


@pytest.fixture(scope="module")
def scene():
    theta, phi = hp.pix2ang(8, np.arange(768))
    rx = receiver_events(
        90 - np.degrees(theta), np.degrees(phi), 0.0, utc=utc_after(EPOCH, HOURS * 3600.0), epoch=EPOCH
    )
    span = (HOURS * 3600.0 + 1.0) * 299_792_458.0
    return rx, {case: satellite_worldlines("galileo-fs,gps-sps", EPOCH, case, span) for case in ("all", "nominal")}


def _same(a, b) -> None:
    for name in a.__dataclass_fields__:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), f"{name} differs"


@pytest.mark.parametrize("case", ["all", "nominal"])
@pytest.mark.parametrize("mask_deg", [0.0, 10.0, 25.0])
@pytest.mark.parametrize("screened", [True, False])
def test_one_pass_equals_the_step_by_step_pipeline(scene, case, mask_deg, screened):
    rx, lines = scene[0], scene[1][case]
    screen = elevation_screen(rx, mask_deg)
    steps = position_in_view(
        rx.events_dd,
        lines,
        select="all-in-view",
        visible_of=lambda e: visible(rx, e, mask_deg=mask_deg),
        candidates_of=(lambda a: screen(a)) if screened else None,
    )
    one = position_in_view(
        rx.events_dd,
        lines,
        select="all-in-view",
        visible_of=VisibleFrom(rx, mask_deg),
        candidates_of=screen if screened else None,
    )
    _same(steps, one)
    assert (steps.n_visible >= 4).mean() > 0.9  # the least squares really ran


@pytest.mark.parametrize("chunk, threads", [(1, 1), (7, 2), (64, None)])
def test_one_pass_is_independent_of_chunk_and_threads(scene, chunk, threads):
    rx, lines = scene[0], scene[1]["all"]

    def one_pass(**execution):
        return position_in_view(
            rx.events_dd,
            lines,
            select="all-in-view",
            visible_of=VisibleFrom(rx, 10.0),
            candidates_of=elevation_screen(rx, 10.0),
            **execution,
        )

    _same(one_pass(), one_pass(chunk=chunk, threads=threads))


def test_too_few_in_view_is_a_status_with_nan(scene):
    # a 60 degree mask leaves most receivers with fewer than four satellites
    rx, lines = scene[0], scene[1]["all"]
    res = position_in_view(rx.events_dd, lines, select="all-in-view", visible_of=VisibleFrom(rx, 60.0))
    few = res.n_visible < 4
    assert few.any()
    assert (res.status[few] == Status.TOO_FEW_IN_VIEW).all()
    assert np.isnan(res.delta_d_m[few]).all() and np.isnan(res.gdop[few]).all()
    assert not res.used[few].any()


def test_a_mask_outside_its_range_is_refused_as_visible_does(scene):
    # the one-pass kernel reads the mask without calling visible(): VisibleFrom checks it up front
    rx = scene[0]
    for bad in (91.0, -90.5, float("nan")):
        with pytest.raises(ValueError, match="mask_deg"):
            visible(rx, np.zeros(rx.shape + (1, 3)), mask_deg=bad)
        with pytest.raises(ValueError, match="mask_deg"):
            VisibleFrom(rx, bad)
