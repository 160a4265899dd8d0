"""Nominal and perturbed world lines of the same satellites, built once and shared.

A U-error map needs both sets for its four satellites: the analytic circles
(Appendix B) and the integrated perturbed geodesics (Appendix C,
:mod:`rps_rs.worldlines.orbits`). :func:`worldline_pair` integrates the
perturbed set once per (satellites, case, epoch, rtol, spk, prograde,
periods, metric) and reuses it for every map that asks again.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from .. import _core
from ..constants import C_M_S
from .metric import PAPER, MetricChoice
from .orbits import integrate_orbits

__all__ = ["WorldLinePair", "worldline_pair"]


@dataclass(frozen=True)
class WorldLinePair:
    """Nominal and perturbed world lines of the same four satellites, in order.

    Attributes
    ----------
    nominal, perturbed : rps_rs.WorldLines
        The analytic circles and the integrated geodesics (the same object
        twice for the ``nominal`` case).
    case : str
        Perturbation case of ``perturbed``.
    satellites : tuple of int
        Galileo satellite numbers, in the order of the world lines.
    tau_end_s : float or None
        End of the perturbed span (proper time, s); None for the ``nominal``
        case, where both sets are the analytic circles.
    metric : rps_rs.worldlines.metric.MetricChoice
        The metric of ``perturbed`` (the map pipeline records it in the summary).
    """

    nominal: _core.WorldLines
    perturbed: _core.WorldLines
    case: str
    satellites: tuple[int, ...]
    tau_end_s: float | None
    metric: MetricChoice = PAPER


@functools.lru_cache(maxsize=16)
def worldline_pair(
    satellites: tuple[int, ...],
    case: str,
    epoch: str,
    rtol: float,
    spk: str | None,
    prograde: bool,
    periods: float,
    metric: MetricChoice = PAPER,
) -> WorldLinePair:
    """The nominal and perturbed world lines of Galileo ``satellites`` (cached).

    Parameters
    ----------
    satellites : tuple of int
        Galileo satellite numbers 1..27.
    case : str
        ``"nominal"`` (no integration) or a perturbation case of
        :func:`~rps_rs.worldlines.orbits.integrate_orbits`.
    epoch : str
        ISO UTC epoch of tau = 0.
    rtol : float
        Relative tolerance of the integration.
    spk : str or None
        SPK kernel file (None: DE421 from skyfield-data).
    prograde : bool
        Prograde instead of the preset's retrograde formulas.
    periods : float
        Nominal proper-time periods to integrate.
    metric : rps_rs.worldlines.metric.MetricChoice, optional
        The metric of the perturbed geodesics (default the paper's).

    Returns
    -------
    WorldLinePair

    Raises
    ------
    ValueError, rps_rs.EphemerisError
        As :func:`~rps_rs.worldlines.orbits.integrate_orbits`.
    """
    nominal = _core.WorldLines.nominal("galileo", list(satellites), prograde=prograde)
    if case == "nominal":
        return WorldLinePair(nominal, nominal, case, satellites, None, metric)
    res = integrate_orbits(
        list(satellites),
        case,
        "galileo",
        epoch,
        periods,
        rtol,
        spk=spk,
        prograde=prograde,
        **metric.kwargs(),
    )
    tau_end_s = min(res.tau_end_m(i) for i in range(len(satellites))) / C_M_S
    return WorldLinePair(nominal, res.worldlines(), case, satellites, tau_end_s, metric)
