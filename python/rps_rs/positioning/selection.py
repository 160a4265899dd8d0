"""Best 4-tuple selection: of the satellites in view, the four a rule prefers, and their U-error.

For every user, given the XT emission proper times of N candidate satellites
on ``xt_lines`` and which of them are in view, :func:`select_best` chooses the
4-tuple of usable satellites (in view, finite proper time) by one rule:

- ``"max-j"``: the largest ``|J|``, J at the true event on ``xt_lines``
  (as :func:`~rps_rs.positioning.emission.emission_geometry` computes it);
- ``"min-gdop"``: the smallest GDOP (GNSS convention, as
  :func:`~rps_rs.positioning.all_in_view.dilution_of_precision` computes it);
- ``"min-dd"``: the smallest U-error ``Delta_d`` (TX on ``tx_lines`` from the
  tuple's proper times, root nearest the true event, as
  :func:`~rps_rs.positioning.u_error.u_errors` computes it).

Ties go to the lexicographically smallest index tuple, so the choice is the
one an exhaustive double-double search over all C(V, 4) tuples makes. The
kernel (``rust/src/position/select.rs``) screens every tuple in float64 with
stated error margins and confirms the near-best ones in double-double. The
chosen tuple's U-error is then computed from the given proper times (no
second XT), so its ``delta_d_m`` has the bits ``u_errors`` gives for those
four satellites.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from ..dd import to_float
from .batches import BLOCK_USERS, blockwise, flat
from .light import as_light
from .validation import as_dd_rows, check_execution, check_lines

__all__ = ["MAX_VISIBLE", "RULES", "Selection", "select_best"]

#: Selection rules of :func:`select_best`.
RULES = ("max-j", "min-gdop", "min-dd")
#: Most satellites in view (with a finite proper time) per user: C(64, 4) = 635376 tuples.
MAX_VISIBLE = 64


@dataclass(frozen=True)
class Selection:
    """The chosen 4-tuple of M users and its U-error.

    Attributes
    ----------
    chosen : numpy.ndarray of int32, shape (M, 4)
        Indices into the N satellites (ascending); -1 when no tuple was chosen.
    n_visible : numpy.ndarray of uint8, shape (M,)
        Usable satellites in view: visible, finite proper time, evaluable on both line sets.
    event : numpy.ndarray, shape (M, 4, 2)
        TX's chosen event on ``tx_lines``, double-double metres (NaN when none).
    j : numpy.ndarray, shape (M,)
        J = det(d tau^A / d x^alpha) of the chosen tuple at the true event on ``xt_lines``.
    tetra_volume : numpy.ndarray, shape (M,)
        V_T there (dimensionless).
    gdop : numpy.ndarray, shape (M,)
        GDOP of the chosen tuple at the true event (NaN if rank deficient).
    delta_d_m : numpy.ndarray, shape (M,)
        ``|xvec' - xvec|``, metres.
    delta_t_m : numpy.ndarray, shape (M,)
        ``t' - t``, metres of light travel.
    status : numpy.ndarray of int8, shape (M,)
        The chosen tuple's U-error :class:`~rps_rs.positioning.status.Status`, or
        ``TOO_FEW_IN_VIEW`` (fewer than four usable satellites), ``NOT_FINITE`` (event),
        ``RANK_DEFICIENT`` (min-gdop: no tuple with a DOP) or, for min-dd with no tuple
        giving a root, the first tuple's TX status; NaN values with ``chosen = -1``.
    """

    chosen: np.ndarray
    n_visible: np.ndarray
    event: np.ndarray
    j: np.ndarray
    tetra_volume: np.ndarray
    gdop: np.ndarray
    delta_d_m: np.ndarray
    delta_t_m: np.ndarray
    status: np.ndarray

    @property
    def event_m(self) -> np.ndarray:
        """Chosen events rounded to float64, shape (M, 4), metres."""
        return to_float(self.event)


def select_best(
    events,
    tau,
    xt_lines,
    tx_lines,
    visible,
    rule: str,
    *,
    chunk: int = 64,
    threads: int | None = None,
    block: int = BLOCK_USERS,
    light=None,
) -> Selection:
    """The best visible 4-tuple of satellites for every user under ``rule``, and its U-error.

    Parameters
    ----------
    events : array_like
        (M, 4) float64 or (M, 4, 2) double-double true events (t, x, y, z), metres.
    tau : array_like
        (M, N) or (M, N, 2) emission proper times on ``xt_lines``, metres (e.g.
        :func:`~rps_rs.positioning.emission.emission_coordinates`); NaN marks a satellite
        as unusable (not an error).
    xt_lines, tx_lines : rps_rs.WorldLines
        The same N satellites in the same order: the lines of the true emission
        coordinates (J, GDOP) and those TX locates with (Delta_d).
    visible : array_like of bool
        (M, N) visibility flags.
    rule : {"max-j", "min-gdop", "min-dd"}
        Largest ``|J|``, smallest GDOP or smallest Delta_d.
    chunk, threads, block : optional
        Execution only, as in :func:`~rps_rs.positioning.emission.emission_coordinates`;
        results do not depend on them.
    light : optional
        The light of the chosen tuple's TX (see :func:`~rps_rs.positioning.location.locate`);
        ``tau`` should come from XT on the same light. With Shapiro light the ``min-dd``
        screen's bounds (a Minkowski linearisation) are not rigorous: use fixed, max-j or min-gdop.

    Returns
    -------
    Selection
        Per-user failures (fewer than four usable satellites in view, ...) are statuses.

    Raises
    ------
    ValueError
        For an unknown rule, shapes, line sets of different lengths, repeated satellites,
        or a user with more than :data:`MAX_VISIBLE` satellites in view (finite tau).
    TypeError
        If a line set is not a WorldLines.
    """
    if rule not in RULES:
        raise ValueError(f"rule: expected one of {RULES}, got {rule!r}")
    check_lines("xt_lines", xt_lines)
    check_lines("tx_lines", tx_lines)
    n = len(xt_lines)
    if len(tx_lines) != n:
        raise ValueError(f"tx_lines: expected {n} world lines (as many as xt_lines), got {len(tx_lines)}")
    check_execution(chunk, threads)
    core_light = as_light(light).core()
    ev = as_dd_rows("events", events, 4)
    t = as_dd_rows("tau", tau, n)
    vis = np.asarray(visible)
    if vis.dtype != np.bool_:
        raise ValueError(f"visible: expected a bool array, got dtype {vis.dtype}")
    m = ev.shape[0]
    if t.shape[0] != m or vis.shape != (m, n):
        raise ValueError(
            f"events, tau, visible: expected {m} users x {n} satellites, got tau {t.shape[:2]} and visible {vis.shape}"
        )
    vis = np.ascontiguousarray(vis)
    f64 = (1, (), np.float64)
    layout = ((4, (), np.int32), (1, (), np.uint8), (4, (2,), np.float64), f64, f64, f64, f64, f64, (1, (), np.int8))

    def call(lo, hi, out):
        chosen, n_vis, event, j, vt, gdop, dd, dt, status = out
        _core.select_tuples(
            flat(ev[lo:hi]),
            flat(t[lo:hi]),
            vis[lo:hi].reshape(-1),
            xt_lines,
            tx_lines,
            rule,
            chosen,
            n_vis,
            event,
            j,
            vt,
            gdop,
            dd,
            dt,
            status,
            chunk,
            threads,
            core_light,
        )

    chosen, n_vis, event, j, vt, gdop, dd, dt, status = blockwise(m, layout, call, block)
    return Selection(chosen.reshape(m, 4), n_vis, event.reshape(m, 4, 2), j, vt, gdop, dd, dt, status)
