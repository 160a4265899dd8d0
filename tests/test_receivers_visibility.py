"""Oracle: a brute-force float64 computation in numpy, independent of the Rust kernel: the
east-north-up frame from the geodetic normal written out, the Earth-fixed satellite position by
the C2T matrix, and the segment-vs-WGS84 test by dense sampling of points along the segment.

Sampling cannot decide rays that graze the ellipsoid, so configurations whose sampled minimum
of x²/a² + y²/a² + z²/b² is within 1e-6 of the threshold (a few metres at the grazing point)
are left out of the `clears` comparison; elevations are compared everywhere (1e-9 degrees).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rps_rs import Status, occultation, receiver_events, visibility
from rps_rs.receivers.visibility import RECEIVER_TOL_M, WGS84_A_M, WGS84_B_M, visible

A, B = 6378137.0, 6378137.0 * (1 - 1 / 298.257223563)


def test_kernel_ellipsoid_is_wgs84():
    assert (WGS84_A_M, RECEIVER_TOL_M) == (A, 1e-3)
    assert abs(WGS84_B_M - B) < 1e-9


def brute(rx_itrs, lat_deg, lon_deg, c2t, sat_gcrs, samples=20001):
    phi, lam = np.deg2rad(lat_deg), np.deg2rad(lon_deg)
    up = np.array([np.cos(phi) * np.cos(lam), np.cos(phi) * np.sin(lam), np.sin(phi)])
    east = np.array([-np.sin(lam), np.cos(lam), 0.0])
    north = np.cross(up, east)
    s = c2t @ sat_gcrs
    d = s - rx_itrs
    el = np.rad2deg(np.arcsin(np.dot(d, up) / np.linalg.norm(d)))
    az = np.rad2deg(np.arctan2(np.dot(d, east), np.dot(d, north))) % 360.0
    f = lambda p: (p[..., 0] ** 2 + p[..., 1] ** 2) / A**2 + p[..., 2] ** 2 / B**2  # noqa: E731
    thr = min(1.0, f(rx_itrs))
    # from the receiver (excluding 1 m) to the emission point
    sig = np.linspace(1.0 / np.linalg.norm(d), 1.0, samples)
    vals = f(rx_itrs + sig[:, None] * d)
    return el, az, bool(vals.min() >= thr), vals.min() - thr


@settings(max_examples=60, deadline=None)
@given(
    lat=st.floats(-89.0, 89.0),
    lon=st.floats(-180.0, 180.0),
    h=st.sampled_from([0.0, -400.0, 35.0, 2500.0, 1e4]),
    day=st.integers(0, 9000),
    seed=st.integers(0, 2**32 - 1),
    mask=st.sampled_from([0.0, 5.0, -2.0, 15.0]),
)
def test_visibility_matches_brute_force(lat, lon, h, day, seed, mask):
    utc = str(np.datetime64("2001-01-01T00:00:00") + np.timedelta64(day * 86400 + seed % 86400, "s"))
    r = receiver_events(lat, lon, h, utc=[utc], epoch="2001-01-01")
    rng = np.random.default_rng(seed)
    k = 12
    dirs = rng.normal(size=(k, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    sats = dirs * rng.uniform(2.0e7, 3.0e7, size=(k, 1))
    # a few satellites near the receiver's horizon, where the tests are sharpest
    up_gcrs = r.c2t[0].T @ (r.sites.itrs_m / np.linalg.norm(r.sites.itrs_m))
    sats[:3] = r.events[0, 1:] + 2.5e7 * (np.cross(up_gcrs, dirs[:3]) + up_gcrs * rng.uniform(-0.05, 0.05, (3, 1)))
    v = visibility(r, sats[None], mask_deg=mask)
    for j in range(k):
        el, az, clears, margin = brute(r.sites.itrs_m, lat, lon, r.c2t[0], sats[j])
        assert abs(v.elevation_deg[0, j] - el) < 1e-9, (j, v.elevation_deg[0, j], el)
        if abs(el) < 89.0:
            assert abs((v.azimuth_deg[0, j] - az + 180) % 360 - 180) < 1e-7
        if abs(margin) > 1e-6:
            assert v.clears[0, j] == clears, (j, el, margin)
        assert v.visible[0, j] == (v.clears[0, j] and v.elevation_deg[0, j] >= mask)
        assert v.status[0, j] == Status.OK


def test_ground_receivers_see_exactly_the_sky_above_the_horizon():
    """On the ellipsoid (h = 0) clearing the Earth is elevation >= 0, except within the 1 mm band."""
    rng = np.random.default_rng(1)
    lat = rng.uniform(-90, 90, 40)
    lon = rng.uniform(-180, 180, 40)
    r = receiver_events(lat, lon, 0.0, utc=["2024-03-20T03:06:00"], epoch="2024-03-20")
    sats = rng.normal(size=(40, 1, 50, 3))
    sats *= 2.6e7 / np.linalg.norm(sats, axis=-1, keepdims=True)
    v = visibility(r, sats, mask_deg=-90.0)
    decided = np.abs(v.elevation_deg) > 1e-6
    np.testing.assert_array_equal(v.clears[decided], v.elevation_deg[decided] >= 0.0)


def test_results_independent_of_threads_and_chunk():
    rng = np.random.default_rng(2)
    r = receiver_events(
        rng.uniform(-80, 80, 7),
        rng.uniform(-180, 180, 7),
        10.0,
        utc=["2018-12-13T06:00", "2018-12-13T07:00", "2018-12-14"],
        epoch="2018-12-13",
    )
    sats = rng.normal(size=(7, 3, 9, 3)) * 1.5e7
    ref = visibility(r, sats, chunk=1, threads=1)
    for chunk, threads in [(3, 2), (1000, 2), (64, None)]:
        got = visibility(r, sats, chunk=chunk, threads=threads)
        for name in ("elevation_deg", "azimuth_deg", "clears", "visible", "status"):
            np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))


@pytest.mark.parametrize("mask", [-90.0, 0.0, 10.0, 37.5, 90.0])
def test_visible_equals_visibility_visible(mask):
    """Oracle: ``visibility(...).visible`` (atan2 elevation, occultation for every pair): ``visible``
    gives the same bools for positions, events and double-double events, NaN included, and for points
    placed within 1e-12..1e-5 degrees of the mask, thread count and chunk irrelevant."""
    rng = np.random.default_rng(5)
    r = receiver_events(
        rng.uniform(-89, 89, 9), rng.uniform(-180, 180, 9), 120.0, utc=["2024-03-20T03:06:00"], epoch="2024-03-20"
    )
    sats = rng.normal(size=(9, 1, 40, 3))
    sats *= rng.uniform(2.0e7, 3.0e7, size=(9, 1, 40, 1)) / np.linalg.norm(sats, axis=-1, keepdims=True)
    # move half the points to within a hair of the mask: along their vertical plane through the receiver
    el = visibility(r, sats).elevation_deg
    want = np.clip(mask + rng.choice([-1, 1], el.shape) * 10.0 ** rng.uniform(-12, -5, el.shape), -89.99, 89.99)
    c2t = r.c2t.reshape(3, 3)  # one instant
    d = np.einsum("ij,pkj->pki", c2t, sats[:, 0]) - r.sites.itrs_m[:, None, :]
    up = d / np.linalg.norm(d, axis=-1, keepdims=True)
    lat, lon = np.deg2rad(r.sites.latitude_deg), np.deg2rad(r.sites.longitude_deg)
    normal = np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1)[:, None, :]
    horiz = up - np.sum(up * normal, axis=-1, keepdims=True) * normal
    horiz /= np.linalg.norm(horiz, axis=-1, keepdims=True)
    w = np.deg2rad(want)[:, 0, :, None]
    moved = r.sites.itrs_m[:, None, :] + np.linalg.norm(d, axis=-1, keepdims=True) * (
        np.cos(w) * horiz + np.sin(w) * normal
    )
    near = np.einsum("ji,pkj->pki", c2t, moved)  # back to GCRS (C2T is a rotation)
    sats[:, 0, ::2] = near[:, ::2]
    sats[0, 0, 3, 1] = np.nan
    ref = visibility(r, sats, mask_deg=mask)
    assert (np.abs(ref.elevation_deg - mask) < 1e-7).sum() > 40 or abs(mask) == 90.0  # the atan2 band is exercised
    events = np.concatenate([np.zeros(sats.shape[:-1] + (1,)), sats], axis=-1)
    dd = np.stack([events, np.zeros_like(events)], axis=-1)
    for pts in (sats, events, dd):
        for chunk, threads in [(64, None), (1, 1), (7, 2)]:
            np.testing.assert_array_equal(visible(r, pts, mask_deg=mask, chunk=chunk, threads=threads), ref.visible)
    assert 0 < ref.visible.sum() < ref.visible.size or abs(mask) == 90.0


def test_visible_of_no_receivers_keeps_the_shape():
    r = receiver_events([], [], utc=["2018-12-13"], epoch="2018-12-13")
    assert visible(r, np.zeros((0, 1, 5, 3)), mask_deg=10.0).shape == (0, 1, 5)


def test_nan_inputs_are_not_visible_with_status_not_finite():
    r = receiver_events([0.0, 45.0], [0.0, 10.0], utc=["2018-12-13"], epoch="2018-12-13")
    sats = np.full((2, 1, 2, 3), 2.6e7)
    sats[0, 0, 1, 2] = np.nan
    sats[1, 0, 0, 0] = np.inf
    v = visibility(r, sats)
    np.testing.assert_array_equal(v.status[:, 0], [[Status.OK, Status.NOT_FINITE], [Status.NOT_FINITE, Status.OK]])
    assert not v.visible[0, 0, 1] and not v.visible[1, 0, 0] and np.isnan(v.elevation_deg[0, 0, 1])


def test_occultation_only_for_users_off_the_earth():
    """Users on a 2e7 m sphere: brute-force sampling with the identity orientation."""
    rng = np.random.default_rng(3)
    users = rng.normal(size=(30, 3))
    users *= 2.0e7 / np.linalg.norm(users, axis=1, keepdims=True)
    sats = rng.normal(size=(30, 8, 3))
    sats *= 2.9e7 / np.linalg.norm(sats, axis=-1, keepdims=True)
    v = occultation(users, sats)
    assert v.mask_deg is None
    np.testing.assert_array_equal(v.visible, v.clears)
    f = lambda p: (p[..., 0] ** 2 + p[..., 1] ** 2) / A**2 + p[..., 2] ** 2 / B**2  # noqa: E731
    sig = np.linspace(0.0, 1.0, 20001)
    n_hidden = 0
    for i in range(30):
        for j in range(8):
            vals = f(users[i] + sig[:, None] * (sats[i, j] - users[i]))
            if abs(vals.min() - 1.0) > 1e-6:
                assert v.clears[i, j] == (vals.min() >= 1.0)
                n_hidden += vals.min() < 1.0
    assert n_hidden > 5  # the sample exercises occulted rays


def test_bad_arguments():
    r = receiver_events(0.0, 0.0, utc=["2018-12-13"], epoch="2018-12-13")
    with pytest.raises(ValueError, match=r"mask_deg: 95.0 is outside \[-90, 90\]"):
        visibility(r, np.zeros((1, 2, 3)), mask_deg=95.0)
    with pytest.raises(ValueError, match=r"emission: expected shape \(1,\) \+ \(K, 3\)"):
        visibility(r, np.zeros((2, 2, 3)))
    with pytest.raises(TypeError, match="ReceiverEvents"):
        visibility(np.zeros((1, 4)), np.zeros((1, 2, 3)))
