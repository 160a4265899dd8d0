"""Emission coordinates (XT) of user events, and the Jacobian geometry.

For every event x = (t, xvec) and satellite A the proper time tau^A at which
the satellite's world line crosses the past light cone of x,
``t - t_A(tau^A) = |xvec - xvec_A(tau^A)|`` (Minkowski photons, c = 1, metres).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .. import _core
from ..dd import to_float
from .batches import BLOCK_USERS, blockwise, flat
from .light import as_light
from .validation import as_dd_rows, check_execution, check_lines

__all__ = ["EmissionCoordinates", "EmissionGeometry", "emission_coordinates", "emission_geometry"]


@dataclass(frozen=True)
class EmissionCoordinates:
    """XT result for N events and k satellites.

    Attributes
    ----------
    tau : numpy.ndarray, shape (N, k, 2)
        Double-double emission proper times, metres (NaN where failed).
    status : numpy.ndarray of int8, shape (N, k)
        :class:`~rps_rs.positioning.status.Status` codes.
    evals : numpy.ndarray of uint8, shape (N, k)
        World-line evaluations used by each solve.
    points : numpy.ndarray, shape (N, k, 4), or None
        With ``points=True``: the emission events X_A(tau^A) (t, x, y, z), float64 metres
        (NaN where failed), XT's last evaluated iterate carried to tau by one first-order
        step, within ~1e-15 relative of the double-double evaluation at tau (a few 1e-8 m
        at GNSS distances): for float64 uses such as visibility. None otherwise.
    """

    tau: np.ndarray
    status: np.ndarray
    evals: np.ndarray
    points: Optional[np.ndarray] = None

    @property
    def tau_m(self) -> np.ndarray:
        """Proper times rounded to float64, shape (N, k), metres."""
        return to_float(self.tau)


def emission_coordinates(
    events,
    lines,
    *,
    chunk: int = 64,
    threads: int | None = None,
    block: int = BLOCK_USERS,
    points: bool = False,
    only=None,
    light=None,
) -> EmissionCoordinates:
    """XT: emission proper times of ``events`` on every world line of ``lines``.

    For every event x = (t, xvec) and satellite A, the proper time tau^A at which the
    world line crosses the past light cone of x (Minkowski photons, c = 1).

    Parameters
    ----------
    events : array_like
        (N, 4) float64 or (N, 4, 2) double-double rows (t, x, y, z), metres.
    lines : rps_rs.WorldLines
        Any number k >= 1 of distinct satellites.
    chunk : int, optional
        Minimum users per parallel task, 1..2**31 (default 64).
    threads : int or None, optional
        Thread-pool size 1..256 (None: the global pool).
    block : int, optional
        Users per Rust call (bounds memory). Results depend on none of chunk, threads, block.
    points : bool, optional
        Also return the emission events (``EmissionCoordinates.points``, float64), from the
        solve's own last evaluation: no second world-line evaluation.
    only : array_like of bool, shape (N, k), optional
        Solve only the marked (event, satellite) pairs; the others get status
        ``TOO_FEW_IN_VIEW`` (screened out as not in view), NaN and 0 evaluations. The
        solved pairs have the bits of a call without ``only``.
    light : str or rps_rs.positioning.light.Light or None, optional
        ``"minkowski"`` (None, the default: the bits of today) or ``"shapiro"`` (the Earth's
        Shapiro delay), or a :class:`~rps_rs.positioning.light.Light` (with the Sun: from
        :func:`~rps_rs.positioning.light.light_model`): the light cone XT solves on.

    Returns
    -------
    EmissionCoordinates
        Events with NaN/inf get status NOT_FINITE, roots beyond a finite span OUTSIDE_SPAN (NaN values).

    Raises
    ------
    ValueError
        For a wrong shape, repeated satellites, bad chunk/threads/block, an unknown light model.
    TypeError
        If ``lines`` is not a WorldLines.
    """
    check_lines("lines", lines)
    check_execution(chunk, threads)
    core_light = as_light(light).core()
    ev = as_dd_rows("events", events, 4)
    n, k = ev.shape[0], len(lines)
    sel = None
    if only is not None:
        sel = np.asarray(only)
        if sel.dtype != np.bool_ or sel.shape != (n, k):
            raise ValueError(f"only: expected a ({n}, {k}) bool array, got {sel.dtype} {sel.shape}")
        sel = np.ascontiguousarray(sel).reshape(-1)
    layout = ((k, (2,), np.float64), (k, (), np.int8), (k, (), np.uint8)) + (((k, (4,), np.float64),) if points else ())
    outs = blockwise(
        n,
        layout,
        lambda lo, hi, out: _core.xt_emission(
            flat(ev[lo:hi]),
            lines,
            out[0],
            out[1],
            out[2],
            chunk,
            threads,
            out[3] if points else None,
            None if sel is None else sel[lo * k : hi * k],
            core_light,
        ),
        block,
    )
    pts = outs[3].reshape(n, k, 4) if points else None
    return EmissionCoordinates(outs[0].reshape(n, k, 2), outs[1].reshape(n, k), outs[2].reshape(n, k), pts)


@dataclass(frozen=True)
class EmissionGeometry:
    """Geometry of four satellites seen by N users.

    Attributes
    ----------
    jacobian : numpy.ndarray, shape (N,)
        J = det(d tau^A / d x^alpha), dimensionless; its sign is the orientation of the
        four satellites seen by the user.
    vt : numpy.ndarray, shape (N,)
        Volume of the tetrahedron of the unit vectors from the user toward the four
        emission points (exact; the paper's ``|J|/6`` equals it only for satellites at rest,
        ~1e-5 relative difference for Galileo).
    status : numpy.ndarray of int8, shape (N,)
        World-line evaluation (or XT) failures.
    """

    jacobian: np.ndarray
    vt: np.ndarray
    status: np.ndarray


def emission_geometry(
    events, lines, tau=None, *, chunk: int = 64, threads: int | None = None, block: int = BLOCK_USERS
) -> EmissionGeometry:
    """Jacobian J and tetrahedron volume V_T at ``events`` for exactly four world lines.

    J follows from the light-cone condition, d tau^A / d x^alpha = l^A_alpha / eta(l^A, u_A)
    with l^A = x - X_A(tau^A): no finite differences.

    Parameters
    ----------
    events : array_like
        (N, 4) or (N, 4, 2) events (t, x, y, z), metres.
    lines : rps_rs.WorldLines
        Exactly four distinct satellites.
    tau : array_like or None, optional
        The events' emission proper times, (N, 4) or (N, 4, 2), metres; computed by XT when None.
    chunk, threads, block : optional
        Execution only, as in :func:`emission_coordinates`.

    Returns
    -------
    EmissionGeometry

    Raises
    ------
    ValueError
        For shapes, a line count other than 4, repeated satellites.
    TypeError
        If ``lines`` is not a WorldLines.
    """
    check_lines("lines", lines, exactly=4)
    check_execution(chunk, threads)
    ev = as_dd_rows("events", events, 4)
    if tau is None:
        xt = emission_coordinates(ev, lines, chunk=chunk, threads=threads, block=block)
        t = xt.tau
    else:
        t = as_dd_rows("tau", tau, 4)
        if t.shape[0] != ev.shape[0]:
            raise ValueError(f"tau: expected {ev.shape[0]} rows (one per event), got {t.shape[0]}")
    layout = ((1, (), np.float64), (1, (), np.float64), (1, (), np.int8))
    j, vt, status = blockwise(
        len(ev),
        layout,
        lambda lo, hi, out: _core.emission_geometry(
            flat(ev[lo:hi]), flat(t[lo:hi]), lines, out[0], out[1], out[2], chunk, threads
        ),
        block,
    )
    if tau is None:
        bad = xt.status != 0
        first = np.where(bad.any(axis=1), xt.status[np.arange(len(bad)), bad.argmax(axis=1)], 0)
        status = np.where(status == 0, first, status).astype(np.int8)
    return EmissionGeometry(j, vt, status)
