"""All in view: the event from N >= 4 emission proper times by least squares, and the DOPs.

With more than four satellites in view the light-cone equations
``r_A(x) = (t - t_A) - |x - x_A| = 0`` (A = 1..N, emission events
``X_A(tau^A)``) are over-determined. :func:`locate_all_in_view` solves them
by Gauss-Newton: residuals and the differences ``x - X_A`` in double-double,
the Jacobian rows ``(1, -n_A)`` in float64, their normal matrix factored by faer's
Cholesky when well conditioned (else the Jacobian by faer's column-pivoted QR),
iterated until the step is below double-double resolution
(``rust/src/position/least_squares.rs``). It starts from TX's closed-form root
on the first four satellites, so with N = 4 it returns TX's root. Post-fit
residuals are returned in metres. :func:`dilution_of_precision` gives the
GNSS convention's GDOP, PDOP and TDOP of the same geometry (float64, nalgebra;
``rust/src/position/dop.rs``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .. import _core
from ..dd import to_float
from .batches import BLOCK_USERS, blockwise, flat
from .location import block_rows, root_rule_arrays
from .validation import as_dd_rows, check_execution, check_lines

__all__ = [
    "AllInViewFix",
    "DilutionOfPrecision",
    "dilution_of_precision",
    "locate_all_in_view",
]


@dataclass(frozen=True)
class AllInViewFix:
    """Least-squares location of M users from N >= 4 satellites each.

    Attributes
    ----------
    event : numpy.ndarray, shape (M, 4, 2)
        Event (t, x, y, z), double-double metres; NaN where the status is not OK-like.
    residuals : numpy.ndarray, shape (M, N)
        Post-fit light-cone residuals ``(t - t_A) - |x - x_A|``, metres, satellites in
        the order of ``lines``.
    iterations : numpy.ndarray of uint8, shape (M,)
        Gauss-Newton iterations taken.
    status : numpy.ndarray of int8, shape (M,)
        :class:`~rps_rs.positioning.status.Status` codes (``RANK_DEFICIENT`` for a
        geometry whose Jacobian has rank below 4).
    """

    event: np.ndarray
    residuals: np.ndarray
    iterations: np.ndarray
    status: np.ndarray

    @property
    def event_m(self) -> np.ndarray:
        """Events rounded to float64, shape (M, 4), metres."""
        return to_float(self.event)


@dataclass(frozen=True)
class DilutionOfPrecision:
    """GDOP, PDOP and TDOP of M users (dimensionless); NaN where the status is not OK.

    Attributes
    ----------
    gdop, pdop, tdop : numpy.ndarray, shape (M,)
        ``sqrt(trace Q)``, ``sqrt(Q_xx + Q_yy + Q_zz)``, ``sqrt(Q_tt)`` with
        ``Q = (G^T G)^-1`` and G the rows ``(-e_A, 1)`` of unit lines of sight.
    status : numpy.ndarray of int8, shape (M,)
        :class:`~rps_rs.positioning.status.Status` codes.
    """

    gdop: np.ndarray
    pdop: np.ndarray
    tdop: np.ndarray
    status: np.ndarray


def _mask(mask, m: int, k: int) -> Optional[np.ndarray]:
    """The (M, N) per-user satellite mask as a flat C-contiguous bool array, or None."""
    if mask is None:
        return None
    a = np.asarray(mask)
    if a.dtype != np.bool_ or a.shape != (m, k):
        raise ValueError(f"mask: expected a ({m}, {k}) bool array, got {a.dtype} {a.shape}")
    return np.ascontiguousarray(a).reshape(-1)


def _proper_times(tau, lines) -> np.ndarray:
    check_lines("lines", lines, at_least=4)
    return as_dd_rows("tau", tau, len(lines))


def locate_all_in_view(
    tau,
    lines,
    *,
    choose: str = "orientation",
    orientation=None,
    reference=None,
    chunk: int = 64,
    threads: int | None = None,
    block: int = BLOCK_USERS,
    mask=None,
) -> AllInViewFix:
    """Events from N >= 4 emission proper times each, by least squares on the light cones.

    Parameters
    ----------
    tau : array_like
        (M, N) float64 or (M, N, 2) double-double proper times, metres, one column per
        world line of ``lines``.
    lines : rps_rs.WorldLines
        N >= 4 distinct satellites.
    choose, orientation, reference : optional
        The rule for TX's start when both of its roots are admissible, as in
        :func:`~rps_rs.positioning.location.locate`. With N > 4 the root with the
        smaller sum of squared residuals over all N starts; the rule breaks only an
        exact tie. With N = 4 it decides, with TX's statuses.
    chunk, threads, block : optional
        Execution only, as in :func:`~rps_rs.positioning.emission.emission_coordinates`.
    mask : array_like of bool, shape (M, N), optional
        The satellites each user solves with (default all): user m's fix is the one of
        the lines and proper times ``mask[m]`` keeps, in order (the same bits as a call
        on just those); residuals are NaN for the others. Fewer than four is
        ``RANK_DEFICIENT``.

    Returns
    -------
    AllInViewFix
        Per-element failures are statuses (NaN values).

    Raises
    ------
    ValueError
        For shapes, fewer than 4 lines, repeated satellites, bad rule arguments.
    TypeError
        If ``lines`` is not a WorldLines.
    """
    t = _proper_times(tau, lines)
    check_execution(chunk, threads)
    m, k = t.shape[0], t.shape[1]
    orient, ref = root_rule_arrays(m, choose, orientation, reference)
    use = _mask(mask, m, k)
    layout = ((4, (2,), np.float64), (k, (), np.float64), (1, (), np.int8), (1, (), np.uint8))
    event, residuals, status, iterations = blockwise(
        m,
        layout,
        lambda lo, hi, out: _core.lsq_locate(
            flat(t[lo:hi]),
            lines,
            out[0],
            out[1],
            out[2],
            out[3],
            block_rows(orient, lo, hi, 1),
            block_rows(ref, lo, hi, 4),
            chunk,
            threads,
            None if use is None else use[lo * k : hi * k],
        ),
        block,
    )
    return AllInViewFix(event.reshape(m, 4, 2), residuals.reshape(m, k), iterations, status)


def dilution_of_precision(
    events,
    tau,
    lines,
    *,
    chunk: int = 64,
    threads: int | None = None,
    block: int = BLOCK_USERS,
    mask=None,
    points=None,
) -> DilutionOfPrecision:
    """GDOP, PDOP and TDOP of users at ``events`` seeing the emissions at ``tau`` on ``lines``.

    Parameters
    ----------
    events : array_like
        (M, 4) float64 or (M, 4, 2) double-double receiver events, metres.
    tau : array_like
        (M, N) or (M, N, 2) emission proper times on ``lines``, metres (e.g. from
        :func:`~rps_rs.positioning.emission.emission_coordinates`).
    lines : rps_rs.WorldLines
        N >= 4 distinct satellites.
    chunk, threads, block : optional
        Execution only.
    mask : array_like of bool, shape (M, N), optional
        The satellites each user's DOPs use (default all), as in :func:`locate_all_in_view`.
    points : array_like, shape (M, N, 4), optional
        The emission events at ``tau`` on ``lines`` (t, x, y, z), float64 metres, when the
        caller has them (:attr:`~rps_rs.positioning.emission.EmissionCoordinates.points`):
        the DOPs of these rounded points, without evaluating the lines (they differ from
        the exact points' by ~1e-15 relative for GNSS geometry).

    Returns
    -------
    DilutionOfPrecision

    Raises
    ------
    ValueError
        For shapes, fewer than 4 lines, repeated satellites, row counts that differ.
    TypeError
        If ``lines`` is not a WorldLines.
    """
    t = _proper_times(tau, lines)
    ev = as_dd_rows("events", events, 4)
    if ev.shape[0] != t.shape[0]:
        raise ValueError(f"events and tau: expected the same number of users, got {ev.shape[0]} and {t.shape[0]}")
    check_execution(chunk, threads)
    m, k = t.shape[0], t.shape[1]
    use = _mask(mask, m, k)
    pts = None
    if points is not None:
        pts = np.ascontiguousarray(points, dtype=np.float64)
        if pts.shape != (m, k, 4):
            raise ValueError(f"points: expected shape ({m}, {k}, 4), got {pts.shape}")
        pts = pts.reshape(m * k, 4)
    layout = ((1, (), np.float64), (1, (), np.float64), (1, (), np.float64), (1, (), np.int8))
    gdop, pdop, tdop, status = blockwise(
        m,
        layout,
        lambda lo, hi, out: _core.emission_dop(
            flat(ev[lo:hi]),
            flat(t[lo:hi]),
            lines,
            out[0],
            out[1],
            out[2],
            out[3],
            chunk,
            threads,
            None if use is None else use[lo * k : hi * k],
            None if pts is None else pts[lo * k : hi * k],
        ),
        block,
    )
    return DilutionOfPrecision(gdop, pdop, tdop, status)
