"""All in view (least squares from N >= 4 satellites) and the DOPs, from Python.

Oracles: the true event (exact emission coordinates made by XT recover it to
1e-15 m), TX's closed-form root (N = 4), the least-squares normal equations
(noisy proper times: the residual vector is orthogonal to the Jacobian's
columns), the mpmath fixed point for kilometre residuals, and a float64
numpy DOP computed from the emission events directly.
"""

from __future__ import annotations

import numpy as np
import pytest

from positioning_inputs import emission_events, healpix_directions, users
from rps_rs import (
    Status,
    WorldLines,
    dd,
    dilution_of_precision,
    emission_coordinates,
    emission_geometry,
    locate,
    locate_all_in_view,
)


def _dd_diff_m(a, b):
    return np.abs((a[..., 0] - b[..., 0]) + (a[..., 1] - b[..., 1]))


def _users_and_tau(lines, radius_m=3e7, hours=19.0, nside=4):
    """HEALPix users on a sphere and their exact emission proper times on ``lines``."""
    ev = users(radius_m, hours, healpix_directions(nside))
    xt = emission_coordinates(ev, lines)
    assert (xt.status == Status.OK).all()
    return ev, xt.tau


@pytest.mark.parametrize("sats", [[2, 5, 20, 23, 8], [1, 2, 5, 11, 20, 23], list(range(1, 28))])
def test_exact_emission_coordinates_give_back_the_event(sats):
    # oracle: the true event; budget 1e-15 m per component (t and xvec)
    lines = WorldLines.nominal("galileo", sats)
    ev = users(3e7, 19.0, healpix_directions(4))
    xt = emission_coordinates(ev, lines)
    fix = locate_all_in_view(xt.tau, lines, choose="nearest", reference=ev)
    assert (fix.status == Status.OK).all()
    assert _dd_diff_m(fix.event, ev).max() <= 1e-15
    assert np.abs(fix.residuals).max() <= 1e-15  # metres
    assert fix.residuals.shape == (len(ev), len(sats))


def test_four_satellites_agree_with_tx():
    # oracle: TX's closed-form root chosen by the same rule; budget 1e-15 m where |J| > 1e-3
    lines = WorldLines.nominal("galileo", [2, 5, 20, 23])
    ev = users(1.5e7, 19.0, healpix_directions(8))
    xt = emission_coordinates(ev, lines)
    j = emission_geometry(ev, lines, xt.tau).jacobian
    orient = np.sign(j).astype(np.int8)
    tx = locate(xt.tau, lines, orientation=orient)
    fix = locate_all_in_view(xt.tau, lines, orientation=orient)
    good = (np.abs(j) > 1e-3) & np.isin(tx.status, [Status.OK, Status.TWO_ADMISSIBLE])
    assert good.sum() > 0.9 * len(ev)
    assert (fix.status[good] == tx.status[good]).all()
    assert _dd_diff_m(fix.event[good], tx.event[good]).max() <= 1e-15


def test_noisy_proper_times_give_a_least_squares_fit():
    # oracle: the normal equations J^T r = 0 at the minimum (float64 Jacobian from the fit);
    # |J^T r| / |r| <= 1e-9 and the fit's sum of squares is below the true event's
    lines = WorldLines.nominal("galileo", [1, 2, 5, 11, 20, 23, 8])
    ev, tau = _users_and_tau(lines)
    rng = np.random.default_rng(7)
    noise_m = rng.uniform(-1e-3, 1e-3, tau.shape[:2]).reshape(-1)  # metres of proper time
    noisy = dd.add(tau.reshape(-1, 2), dd.from_float(noise_m)).reshape(tau.shape)
    fix = locate_all_in_view(noisy, lines, choose="nearest", reference=ev)
    assert (fix.status == Status.OK).all()
    assert np.abs(fix.residuals).max() > 1e-4  # the noise is in the data (metres)
    g = emission_events(lines, noisy)[..., 0]  # (M, N, 4)
    x = fix.event_m
    d = x[:, None, 1:] - g[..., 1:]
    n = d / np.linalg.norm(d, axis=-1, keepdims=True)
    jac = np.concatenate([np.ones(n.shape[:2] + (1,)), -n], axis=-1)  # rows (1, -n_A)
    jtr = np.einsum("mna,mn->ma", jac, fix.residuals)
    assert (np.linalg.norm(jtr, axis=1) / np.linalg.norm(fix.residuals, axis=1)).max() <= 1e-9
    r_true = (ev[:, None, 0, 0] - g[..., 0]) - np.linalg.norm(ev[:, None, 1:, 0] - g[..., 1:], axis=-1)
    assert ((fix.residuals**2).sum(axis=1) <= (r_true**2).sum(axis=1) * (1 + 1e-9)).all()


def _mp_fixed_point(x0, g, steps=3):
    """The least-squares event of the emission events g (N, 4) by Gauss-Newton at 50 digits from x0 (4,)."""
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(50):
        x = [mpmath.mpf(v) for v in x0]
        for _ in range(steps):
            rows, r = [], []
            for ga in g:
                d = [x[k] - ga[k] for k in range(4)]
                rho = mpmath.sqrt(d[1] ** 2 + d[2] ** 2 + d[3] ** 2)
                r.append(d[0] - rho)
                rows.append([1, -d[1] / rho, -d[2] / rho, -d[3] / rho])
            jac, res = mpmath.matrix(rows), mpmath.matrix(r)
            dx = mpmath.lu_solve(jac.T * jac, -(jac.T * res))
            x = [x[k] + dx[k] for k in range(4)]
        return x


def test_kilometre_residuals_converge_to_the_mpmath_fixed_point():
    # the paper direction on the rotating Earth: XT on the nominal galileo-fs + gps-sps lines,
    # the visible satellites (10 degree mask, at least 10 per receiver) located on the perturbed ones,
    # whose inconsistency leaves kilometre residuals. The float64 gradient J^T r then rounds by
    # ~kappa(J) eps |r|_2 (~1e-11 m), and the fit must be within 2 kappa eps |r|_2 of the exact
    # minimum (oracle: mpmath Gauss-Newton at 50 digits on the same double-double emission events)
    mpmath = pytest.importorskip("mpmath")
    import healpy as hp

    from rps_rs import receiver_events, satellite_worldlines
    from rps_rs.receivers.timescales import utc_after
    from rps_rs.receivers.visibility import visible

    epoch = "2018-12-13T17:00:00"
    theta, phi = hp.pix2ang(4, np.arange(192))
    rx = receiver_events(90 - np.degrees(theta), np.degrees(phi), 0.0, utc=utc_after(epoch, 19 * 3600.0), epoch=epoch)
    lines = satellite_worldlines("galileo-fs,gps-sps", epoch, "all", (19 * 3600.0 + 1.0) * 299_792_458.0)
    ev = rx.events_dd
    xt = emission_coordinates(ev, lines.nominal, points=True)
    use = visible(rx, xt.points, mask_deg=10.0) & (xt.status == Status.OK)
    assert (use.sum(axis=1) >= 10).all()
    fix = locate_all_in_view(xt.tau, lines.perturbed, choose="nearest", reference=ev, mask=use)
    assert (fix.status == Status.OK).all()
    worst = 0.0
    for i in range(len(ev)):
        sats = np.nonzero(use[i])[0]
        g = np.stack([lines.perturbed.evaluate(int(a), np.ascontiguousarray(xt.tau[i : i + 1, a]))[0][0] for a in sats])
        r = fix.residuals[i][sats]
        with mpmath.workdps(50):  # hi + lo exactly (at 15 digits the sum would round to float64)
            gi = [[mpmath.mpf(float(c[0])) + mpmath.mpf(float(c[1])) for c in ga] for ga in g]
            xi = [mpmath.mpf(float(c[0])) + mpmath.mpf(float(c[1])) for c in fix.event[i]]
            exact = _mp_fixed_point(xi, gi)
            err = max(abs(float(exact[k] - xi[k])) for k in range(4))
        d = fix.event_m[i, None, 1:] - g[:, 1:, 0]
        jac = np.concatenate([np.ones((len(d), 1)), -d / np.linalg.norm(d, axis=1, keepdims=True)], axis=1)
        floor = np.linalg.cond(jac) * np.finfo(float).eps * np.linalg.norm(r)
        assert np.linalg.norm(r) > 100.0  # the kilometre-level inconsistency is there
        assert err <= 2 * floor, f"user {i}: {err:.3e} m from the fixed point, floor {floor:.3e} m"
        worst = max(worst, err / floor)
    print(f"worst distance to the mpmath fixed point: {worst:.2f} kappa eps |r|")


def test_dops_match_a_numpy_computation_from_the_emission_events():
    # oracle: G rows (-e_A, 1) with e_A the unit vector receiver -> emission point,
    # Q = inv(G^T G) in numpy; budget 1e-9 relative
    lines = WorldLines.nominal("galileo", [1, 2, 5, 11, 20, 23, 8])
    ev, tau = _users_and_tau(lines)
    dop = dilution_of_precision(ev, tau, lines)
    assert (dop.status == Status.OK).all()
    g = emission_events(lines, tau)[..., 1:, 0]
    e = g - ev[:, None, 1:, 0]
    e /= np.linalg.norm(e, axis=-1, keepdims=True)
    G = np.concatenate([-e, np.ones(e.shape[:2] + (1,))], axis=-1)
    Q = np.linalg.inv(np.einsum("mni,mnj->mij", G, G))
    gdop = np.sqrt(np.trace(Q, axis1=1, axis2=2))
    pdop = np.sqrt(Q[:, 0, 0] + Q[:, 1, 1] + Q[:, 2, 2])
    tdop = np.sqrt(Q[:, 3, 3])
    for ours, ref in ((dop.gdop, gdop), (dop.pdop, pdop), (dop.tdop, tdop)):
        assert np.max(np.abs(ours / ref - 1)) <= 1e-9


def test_dops_from_given_emission_points_match_numpy_and_the_line_evaluation():
    # oracles: the numpy DOPs of the emission events (as above, 1e-9 relative) and the
    # DOPs that evaluate the lines at tau themselves (1e-12 relative: the given points
    # are those events rounded to float64, ~4e-9 m at 3e7 m); a mask keeps each user's own
    lines = WorldLines.nominal("galileo", [1, 2, 5, 11, 20, 23, 8])
    ev, tau = _users_and_tau(lines)
    g = emission_events(lines, tau)
    pts = g[..., 0] + g[..., 1]
    rng = np.random.default_rng(5)
    mask = rng.random(tau.shape[:2]) < 0.8
    mask[:, :4] = True
    for m in (None, mask):
        ref = dilution_of_precision(ev, tau, lines, mask=m)
        ours = dilution_of_precision(ev, tau, lines, mask=m, points=pts)
        np.testing.assert_array_equal(ours.status, ref.status)
        for a, b in ((ours.gdop, ref.gdop), (ours.pdop, ref.pdop), (ours.tdop, ref.tdop)):
            assert np.max(np.abs(a / b - 1)) <= 1e-12
    e = pts[..., 1:] - ev[:, None, 1:, 0]
    e /= np.linalg.norm(e, axis=-1, keepdims=True)
    G = np.concatenate([-e, np.ones(e.shape[:2] + (1,))], axis=-1)
    gdop = np.sqrt(np.trace(np.linalg.inv(np.einsum("mni,mnj->mij", G, G)), axis1=1, axis2=2))
    assert np.max(np.abs(dilution_of_precision(ev, tau, lines, points=pts).gdop / gdop - 1)) <= 1e-9


def test_failures_are_statuses_and_bad_arguments_raise():
    lines = WorldLines.nominal("galileo", [2, 5, 20, 23, 8])
    ev = users(3e7, 19.0, healpix_directions(1))
    tau = emission_coordinates(ev, lines).tau.copy()
    tau[0, 0, 0] = np.nan
    fix = locate_all_in_view(tau, lines)
    assert fix.status[0] == Status.NOT_FINITE and np.isnan(fix.event[0]).all()
    assert (fix.status[1:] == Status.OK).all()
    with pytest.raises(ValueError, match="at least 4 world lines"):
        locate_all_in_view(tau[:, :3], WorldLines.nominal("galileo", [2, 5, 20]))
    with pytest.raises(ValueError, match="tau: expected 5 columns"):
        locate_all_in_view(tau[:, :4], lines)
    with pytest.raises(ValueError, match="events and tau"):
        dilution_of_precision(ev[:2], tau, lines)
