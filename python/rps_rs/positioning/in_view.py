"""Positioning with the satellites in view: visibility, the selection rule, the U-errors.

For M users and N candidate satellites (any constellations, in one
:class:`~rps_rs.worldlines.constellations.SatelliteWorldLines`):

1. XT on every satellite (the XT world lines of the direction: nominal for
   ``"paper"``, perturbed for ``"receiver"``), and the emission points;
2. which satellites are in view, from a callable given the emission points
   (Earth-fixed receivers: :func:`~rps_rs.receivers.visibility.visibility`;
   users off the Earth: :func:`~rps_rs.receivers.visibility.occultation`;
   None: every satellite, the paper's assumption);
3. the rule (:data:`RULES`): ``fixed`` (the four given), ``max-j``, ``min-dd``,
   ``min-gdop`` (the best visible 4-tuple, screened in float64 and confirmed in
   double-double by :func:`~rps_rs.positioning.selection.select_best`) or
   ``all-in-view`` (least squares on every visible satellite,
   :func:`~rps_rs.positioning.all_in_view.locate_all_in_view`);
4. Delta_d = ``|x' - x|`` and Delta_t = ``t' - t`` of the TX (or least-squares)
   location on the other set of world lines, as for the paper's U-errors.

Fewer than four satellites in view is the per-user status ``TOO_FEW_IN_VIEW``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from .. import _core, dd
from .all_in_view import dilution_of_precision, locate_all_in_view
from .emission import emission_coordinates
from .light import Light, as_light
from .selection import select_best
from .status import Status
from .u_error import DIRECTIONS, u_errors
from .validation import as_dd_rows, check_execution

__all__ = ["RULES", "SHAPIRO_RULES", "InViewResult", "check_light_rule", "position_in_view", "validate_mask_deg"]

#: Selection rules: the given four, the best visible 4-tuple by ``|J|``, Delta_d or GDOP, or all in view.
RULES = ("fixed", "max-j", "min-dd", "min-gdop", "all-in-view")
_TUPLE_RULES = ("max-j", "min-dd", "min-gdop")


@dataclass(frozen=True)
class InViewResult:
    """Per-user result of :func:`position_in_view` for M users and N satellites.

    Attributes
    ----------
    visible : numpy.ndarray of bool, shape (M, N)
        Satellite in view (and its XT solve succeeded).
    n_visible : numpy.ndarray of int16, shape (M,)
        Satellites in view.
    used : numpy.ndarray of bool, shape (M, N)
        Satellites the location used (four, or every visible one for ``all-in-view``).
    chosen : numpy.ndarray of int32, shape (M, 4)
        The 4-tuple used, indices into the satellites (ascending; -1 for ``all-in-view``
        and where nothing was located).
    jacobian : numpy.ndarray, shape (M,)
        J of the tuple at the true event on the XT world lines (NaN for ``all-in-view``).
    tetra_volume : numpy.ndarray, shape (M,)
        V_T of the tuple there (see :class:`~rps_rs.positioning.emission.EmissionGeometry`;
        NaN for ``all-in-view``).
    gdop : numpy.ndarray, shape (M,)
        GDOP of the satellites used, dimensionless.
    delta_d_m, delta_t_m : numpy.ndarray, shape (M,)
        ``|x' - x|`` and ``t' - t``, metres; NaN where not located.
    status : numpy.ndarray of int8, shape (M,)
        :class:`~rps_rs.positioning.status.Status` codes.
    """

    visible: np.ndarray
    n_visible: np.ndarray
    used: np.ndarray
    chosen: np.ndarray
    jacobian: np.ndarray
    tetra_volume: np.ndarray
    gdop: np.ndarray
    delta_d_m: np.ndarray
    delta_t_m: np.ndarray
    status: np.ndarray

    @classmethod
    def concatenate(cls, parts: list) -> InViewResult:
        """The results of consecutive blocks of users as one (user order kept)."""
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in cls.__dataclass_fields__))


def validate_mask_deg(mask_deg) -> float:
    """The elevation mask in degrees; ValueError unless finite in [0, 90)."""
    try:
        m = float(mask_deg)
    except (TypeError, ValueError):
        raise ValueError(f"mask_deg: expected a number of degrees, got {mask_deg!r}") from None
    if not (math.isfinite(m) and 0.0 <= m < 90.0):
        raise ValueError(f"mask_deg: {mask_deg!r} is outside the accepted range [0, 90) degrees")
    return m


def _instants(t: np.ndarray) -> Optional[tuple[np.ndarray, np.ndarray]]:
    """The distinct instants of the users' times t, (T,), and each user's, (M,) int64; or None when
    there are more than M/8 of them (the pre-screen then does not pay)."""
    times, inverse = np.unique(t, return_inverse=True)
    if len(times) > max(1, t.shape[0] // 8):
        return None
    return np.ascontiguousarray(times), np.asarray(inverse, dtype=np.int64).reshape(-1)


def _instant_points(lines, t: np.ndarray) -> Optional[tuple[np.ndarray, np.ndarray]]:
    """Satellite positions at proper time tau = t per distinct instant, (T, N, 4) float64 (NaN
    where the evaluation failed or t is not finite), and each user's instant, (M,) int64; or
    None (see :func:`_instants`)."""
    found = _instants(t)
    if found is None:
        return None
    times, inverse = found
    n = len(lines)
    tau = np.ascontiguousarray(np.stack([times, np.zeros_like(times)], axis=-1))
    per_time = np.full((len(times), n, 4), np.nan)
    with np.errstate(invalid="ignore"):
        for a in range(n):
            x, _, status = lines.evaluate(a, tau)
            ok = status == 0
            per_time[ok, a] = x[ok, :, 0] + x[ok, :, 1]
    return per_time, inverse


def _approximate_points(lines, t: np.ndarray) -> Optional[tuple[np.ndarray, np.ndarray]]:
    """Satellite positions at proper time tau = t per user, (M, N, 4) float64, and where they
    are not finite, (M, N) bool; or None (see :func:`_instant_points`)."""
    found = _instant_points(lines, t)
    if found is None:
        return None
    per_time, at = found
    return per_time[at], ~np.isfinite(per_time).all(axis=2)[at]


def _dd_offsets(located: np.ndarray, true: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(|x' - x|, t' - t) in metres from (K, 4, 2) double-double events, differences in DD."""
    k = located.shape[0]
    diff = dd.sub(located.reshape(-1, 2), true.reshape(-1, 2)).reshape(k, 4, 2)
    sq = [dd.mul(diff[:, i], diff[:, i]) for i in (1, 2, 3)]
    dist = dd.sqrt(dd.add(dd.add(sq[0], sq[1]), sq[2]))
    return dd.to_float(dist), dd.to_float(diff[:, 0])


def _check_rule(select: str, fixed, n: int) -> Optional[tuple[int, ...]]:
    if select not in RULES:
        raise ValueError(f"select: unknown rule {select!r}; valid: {', '.join(RULES)}")
    if select != "fixed":
        if fixed is not None:
            raise ValueError("fixed: four satellites are given only with select='fixed'")
        return None
    if fixed is None:
        raise ValueError("select='fixed' needs four satellites (fixed=...)")
    idx = tuple(int(i) for i in fixed)
    if len(idx) != 4 or len(set(idx)) != 4 or not all(0 <= i < n for i in idx):
        raise ValueError(f"fixed: expected four distinct satellite indices in 0..{n - 1}, got {list(fixed)}")
    return idx


#: Rules available with Shapiro light (min-dd screens with Minkowski bounds, all-in-view has no Shapiro solver).
SHAPIRO_RULES = ("fixed", "max-j", "min-gdop")


def check_light_rule(select: str, light) -> Light:
    """The light as a :class:`~rps_rs.positioning.light.Light`; ValueError for a rule Shapiro light lacks."""
    lt = as_light(light)
    if not lt.is_minkowski and select not in SHAPIRO_RULES:
        raise ValueError(
            f"select {select!r} is not available with Shapiro light yet; valid with --light shapiro: "
            f"{', '.join(SHAPIRO_RULES)}"
        )
    return lt


def position_in_view(
    events,
    lines,
    *,
    select: str,
    direction: str = "paper",
    fixed=None,
    visible_of: Optional[Callable[[np.ndarray], np.ndarray]] = None,
    chunk: int = 64,
    threads: Optional[int] = None,
    candidates_of: Optional[Callable[[np.ndarray], np.ndarray]] = None,
    light=None,
) -> InViewResult:
    """Locate M users with the satellites in view by the rule ``select``.

    Parameters
    ----------
    events : array_like
        (M, 4) float64 or (M, 4, 2) double-double true user events, metres.
    lines : SatelliteWorldLines
        Nominal and perturbed world lines of the N candidate satellites.
    select : str
        One of :data:`RULES`.
    direction : {"paper", "receiver"}, optional
        ``paper``: XT on the nominal lines, location on the perturbed ones; ``receiver``:
        the reverse.
    fixed : sequence of 4 int, optional
        With ``select="fixed"``: indices of the four satellites.
    visible_of : callable or None, optional
        ``visible_of(emission) -> (M, N) bool`` from the (M, N, 4) emission events; None:
        every satellite is in view (the paper's assumption). A
        :class:`~rps_rs.receivers.visibility.VisibleFrom` of the M receivers (with
        ``candidates_of`` None or their :func:`~rps_rs.receivers.visibility.elevation_screen`)
        lets ``all-in-view`` run as one Rust pass (the same results, ~20 % less CPU time).
    chunk, threads : optional
        Execution only; results depend on neither.
    candidates_of : callable or None, optional
        A float64 pre-screen (with ``visible_of``): ``candidates_of(approx) -> (M, N) bool``
        from approximate emission points, the satellites' positions at proper time
        tau = t (the user's coordinate time; they differ from the emission points by the
        light time, < 0.1 s of motion, < 1 km for GNSS). It must mark every satellite
        ``visible_of`` could find in view (e.g. elevation >= mask - 1 degree, see
        :func:`~rps_rs.receivers.visibility.elevation_screen`); XT is skipped for the
        others, which are then not visible. The results are those without it whenever it
        is such a superset. Used only when users share few instants (at most 1/8 as many
        distinct t as users: the points are evaluated once per instant).
    light : str or rps_rs.positioning.light.Light or None, optional
        The light of XT and TX (default ``"minkowski"``); Shapiro light with the rules
        fixed, max-j and min-gdop only (see :func:`check_light_rule`).

    Returns
    -------
    InViewResult

    Raises
    ------
    ValueError
        For an unknown rule, direction or light, ``fixed`` missing, misplaced or invalid, or a
        rule not available with Shapiro light.
    """
    lt = check_light_rule(select, light)
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: unknown {direction!r}; valid: {', '.join(DIRECTIONS)}")
    xt_lines, tx_lines = (lines.nominal, lines.perturbed) if direction == "paper" else (lines.perturbed, lines.nominal)
    n = len(xt_lines)
    fixed_idx = _check_rule(select, fixed, n)
    ev = as_dd_rows("events", events, 4)
    m = ev.shape[0]
    if select == "all-in-view" and lt.is_minkowski:
        one_pass = _all_in_view_one_pass(ev, xt_lines, tx_lines, visible_of, candidates_of, chunk, threads)
        if one_pass is not None:
            return one_pass
    # the emission points for the visibility come from XT's own last evaluation
    only = None
    if visible_of is not None and candidates_of is not None:
        approx = _approximate_points(xt_lines, ev[:, 0, 0])
        if approx is not None:
            only = np.asarray(candidates_of(approx[0]), dtype=bool) | approx[1]
    want_points = visible_of is not None or select == "all-in-view"
    xt = emission_coordinates(ev, xt_lines, chunk=chunk, threads=threads, points=want_points, only=only, light=lt)
    solved = xt.status == Status.OK
    if visible_of is None:
        visible = solved.copy()
    else:
        assert xt.points is not None
        visible = np.asarray(visible_of(xt.points), dtype=bool) & solved
    n_visible = visible.sum(axis=1).astype(np.int16)
    nan = np.full(m, np.nan)
    if select in _TUPLE_RULES:
        sel = select_best(ev, xt.tau, xt_lines, tx_lines, visible, select, chunk=chunk, threads=threads, light=lt)
        used = np.zeros((m, n), dtype=bool)
        ok = sel.chosen[:, 0] >= 0
        used[np.nonzero(ok)[0][:, None], sel.chosen[ok]] = True
        return InViewResult(
            visible,
            n_visible,
            used,
            sel.chosen,
            sel.j,
            sel.tetra_volume,
            sel.gdop,
            sel.delta_d_m,
            sel.delta_t_m,
            sel.status,
        )
    if select == "fixed":
        assert fixed_idx is not None
        return _fixed(ev, xt_lines, tx_lines, fixed_idx, visible, n_visible, direction, (chunk, threads, lt))
    return _all_in_view(ev, xt, xt_lines, tx_lines, visible, n_visible, nan, chunk, threads)


def _fixed(ev, xt_lines, tx_lines, idx, visible, n_visible, direction, execution) -> InViewResult:
    chunk, threads, light = execution
    m, n = visible.shape
    four = list(idx)
    nominal, perturbed = (xt_lines, tx_lines) if direction == "paper" else (tx_lines, xt_lines)
    nom, per = nominal.select(four), perturbed.select(four)
    u = u_errors(ev, nom, per, direction=direction, chunk=chunk, threads=threads, light=light)
    dop = dilution_of_precision(ev, u.tau, xt_lines.select(four), chunk=chunk, threads=threads)
    status = u.status.copy()
    dd_m, dt_m, jac, vt = u.delta_d_m.copy(), u.delta_t_m.copy(), u.jacobian.copy(), u.tetra_volume.copy()
    gdop = dop.gdop.copy()
    hidden = ~visible[:, four].all(axis=1)
    status[hidden] = Status.TOO_FEW_IN_VIEW
    for a in (dd_m, dt_m, jac, vt, gdop):
        a[hidden] = np.nan
    used = np.zeros((m, n), dtype=bool)
    used[np.ix_(~hidden, four)] = True
    chosen = np.full((m, 4), -1, dtype=np.int32)
    chosen[~hidden] = sorted(four)
    return InViewResult(visible, n_visible, used, chosen, jac, vt, gdop, dd_m, dt_m, status)


def _all_in_view_one_pass(ev, xt_lines, tx_lines, visible_of, candidates_of, chunk, threads) -> Optional[InViewResult]:
    """``all-in-view`` by the one-pass Rust kernel (``rust/src/position/in_view.rs``: screen, XT, visibility,
    least squares and DOPs per block of receivers, no (M, N) intermediate arrays; the bits of
    :func:`_all_in_view`) when ``visible_of`` is a :class:`~rps_rs.receivers.visibility.VisibleFrom` of these
    M receivers and ``candidates_of`` None or an :class:`~rps_rs.receivers.visibility.ElevationScreen` of the
    same receivers; None otherwise (the step-by-step pipeline then runs)."""
    from ..receivers.visibility import ElevationScreen, VisibleFrom

    m, n = ev.shape[0], len(xt_lines)
    if not isinstance(visible_of, VisibleFrom) or int(np.prod(visible_of.receivers.shape)) != m or n < 4:
        return None
    screen = None
    if candidates_of is not None:
        if not (isinstance(candidates_of, ElevationScreen) and candidates_of.receivers is visible_of.receivers):
            return None
        found = _instants(ev[:, 0, 0])
        if found is not None:
            screen = (found[0], found[1], candidates_of.min_deg)
    check_execution(chunk, threads)
    visible, n_visible = np.empty(m * n, dtype=bool), np.empty(m, dtype=np.int32)
    delta_d, delta_t, status, gdop = np.empty(m), np.empty(m), np.empty(m, dtype=np.int8), np.empty(m)
    _core.all_in_view_pass(
        np.ascontiguousarray(ev.reshape(-1, 2)),
        visible_of.kernel_rows(),
        visible_of.mask_deg,
        xt_lines,
        tx_lines,
        visible,
        n_visible,
        delta_d,
        delta_t,
        status,
        gdop,
        screen=screen,
        chunk=chunk,
        threads=threads,
    )
    visible = visible.reshape(m, n)
    enough = n_visible >= 4
    nan = np.full(m, np.nan)
    return InViewResult(
        visible,
        n_visible.astype(np.int16),
        visible & enough[:, None],
        np.full((m, 4), -1, dtype=np.int32),
        nan,
        nan.copy(),
        gdop,
        delta_d,
        delta_t,
        status,
    )


def _all_in_view(ev, xt, xt_lines, tx_lines, visible, n_visible, nan, chunk, threads) -> InViewResult:
    m = visible.shape[0]
    enough = n_visible >= 4
    # one call for all users, each with its own satellites (the bits of a call on just those)
    use = visible & enough[:, None]
    fix = locate_all_in_view(xt.tau, tx_lines, choose="nearest", reference=ev, chunk=chunk, threads=threads, mask=use)
    # the DOPs from XT's own emission events (no second world-line evaluation)
    dop = dilution_of_precision(ev, xt.tau, xt_lines, chunk=chunk, threads=threads, mask=use, points=xt.points)
    located = np.isfinite(fix.event[:, 0, 0]) & enough
    d, t = _dd_offsets(fix.event, ev)
    dd_m = np.where(located, d, np.nan)
    dt_m = np.where(located, t, np.nan)
    gdop = np.where(enough, dop.gdop, np.nan)
    status = np.where(enough, fix.status, int(Status.TOO_FEW_IN_VIEW)).astype(np.int8)
    chosen = np.full((m, 4), -1, dtype=np.int32)
    return InViewResult(visible, n_visible, use, chosen, nan.copy(), nan.copy(), gdop, dd_m, dt_m, status)
