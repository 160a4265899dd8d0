"""U-errors: the position error of using one set of world lines for the
emission coordinates (XT) and another for the location (TX).

The paper's direction: the user's true emission coordinates come from XT on
the NOMINAL world lines, the location from TX on the PERTURBED ones; the
receiver's direction swaps them. The root kept is the admissible root
nearest the true event in space (the paper preset's rule for maps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from .batches import BLOCK_USERS, FIX_LAYOUT, blockwise, flat
from .light import as_light
from .location import Location, location_from_core
from .validation import as_dd_rows, check_execution, check_lines

__all__ = ["UErrors", "u_errors", "s_errors", "DIRECTIONS"]

#: Which world lines give the emission coordinates: "paper" (XT nominal, TX perturbed) or "receiver" (the reverse).
DIRECTIONS = ("paper", "receiver")


@dataclass(frozen=True)
class UErrors:
    """U-errors of N users.

    Attributes
    ----------
    tau : numpy.ndarray, shape (N, 4, 2)
        Emission proper times from XT, metres.
    location : Location
        The TX result (both roots, status).
    delta_d_m : numpy.ndarray, shape (N,)
        ``|xvec' - xvec|``, metres (NaN when no root was chosen).
    delta_t_m : numpy.ndarray, shape (N,)
        t' - t, metres of light travel.
    jacobian : numpy.ndarray, shape (N,)
        J at the true event on the XT world lines.
    tetra_volume : numpy.ndarray, shape (N,)
        V_T there (see :class:`~rps_rs.positioning.emission.EmissionGeometry`); both from
        XT's last world-line evaluations carried to tau (NaN when XT failed).
    """

    tau: np.ndarray
    location: Location
    delta_d_m: np.ndarray
    delta_t_m: np.ndarray
    jacobian: np.ndarray
    tetra_volume: np.ndarray

    @property
    def status(self) -> np.ndarray:
        """(N,) int8: the first failing XT status, else the TX status."""
        return self.location.status


def u_errors(
    events,
    nominal,
    perturbed,
    *,
    direction: str = "paper",
    chunk: int = 64,
    threads: int | None = None,
    block: int = BLOCK_USERS,
    light=None,
) -> UErrors:
    """U-errors at ``events`` between two sets of four world lines.

    Parameters
    ----------
    events : array_like
        (N, 4) or (N, 4, 2) true events (t, x, y, z), metres.
    nominal, perturbed : rps_rs.WorldLines
        The same four satellites, in the same order.
    direction : {"paper", "receiver"}, optional
        "paper": XT on the nominal lines, TX on the perturbed ones; "receiver": the reverse.
    chunk, threads, block : optional
        Execution only, as in :func:`~rps_rs.positioning.emission.emission_coordinates`;
        results do not depend on them.
    light : str or rps_rs.positioning.light.Light or None, optional
        The light of both XT and TX (default ``"minkowski"``; see
        :func:`~rps_rs.positioning.location.locate`).

    Returns
    -------
    UErrors

    Raises
    ------
    ValueError
        For shapes, a line count other than 4, repeated satellites, an unknown direction or light.
    TypeError
        If a line set is not a WorldLines.
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction: expected one of {DIRECTIONS}, got {direction!r}")
    check_lines("nominal", nominal, exactly=4)
    check_lines("perturbed", perturbed, exactly=4)
    check_execution(chunk, threads)
    core_light = as_light(light).core()
    xt, tx = (nominal, perturbed) if direction == "paper" else (perturbed, nominal)
    return _u_errors(events, xt, tx, core_light, core_light, chunk, threads, block)


def s_errors(
    events, lines, light="shapiro", *, chunk: int = 64, threads: int | None = None, block: int = BLOCK_USERS
) -> UErrors:
    """S-errors: emission coordinates made with Shapiro light, located with Minkowski light.

    XT on the Shapiro light cones and TX by the closed Minkowski formula, both on the same four
    world lines: the position error of a receiver that knows the satellites exactly but ignores
    the Shapiro delay.

    Parameters
    ----------
    events : array_like
        (N, 4) or (N, 4, 2) true events (t, x, y, z), metres.
    lines : rps_rs.WorldLines
        Four distinct satellites.
    light : str or rps_rs.positioning.light.Light, optional
        The (Shapiro) light of the emission coordinates (default ``"shapiro"``: the Earth's delay).
    chunk, threads, block : optional
        Execution only.

    Returns
    -------
    UErrors
        ``delta_d_m`` is the S-error.

    Raises
    ------
    ValueError
        For shapes, a line count other than 4, repeated satellites, a light model other than Shapiro.
    TypeError
        If ``lines`` is not a WorldLines.
    """
    check_lines("lines", lines, exactly=4)
    check_execution(chunk, threads)
    lt = as_light(light)
    if lt.is_minkowski:
        raise ValueError("light: the S-error needs Shapiro light for the emission coordinates, got 'minkowski'")
    return _u_errors(events, lines, lines, lt.core(), None, chunk, threads, block)


def _u_errors(events, xt, tx, xt_light, tx_light, chunk, threads, block) -> UErrors:
    ev = as_dd_rows("events", events, 4)
    n = ev.shape[0]
    f64 = (1, (), np.float64)
    layout = ((4, (2,), np.float64), *FIX_LAYOUT, f64, f64, f64, f64)

    def call(lo, hi, out):
        tau, *fix, dd, dt, jac, vt = out
        _core.u_errors(flat(ev[lo:hi]), xt, tx, tau, tuple(fix), dd, dt, jac, vt, chunk, threads, xt_light, tx_light)

    tau, *fix, dd, dt, jac, vt = blockwise(n, layout, call, block)
    return UErrors(tau.reshape(n, 4, 2), location_from_core(n, *fix), dd, dt, jac, vt)
