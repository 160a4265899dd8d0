"""The real solvers behind the map and paper pipelines.

:mod:`rps_rs.maps.pipeline` and :mod:`rps_rs.paper.pipeline` take their
solvers as callables (so their file handling is tested independently); this
module supplies the Rust ones: nominal world lines (Appendix B), perturbed
world lines integrated in double-double (Appendix C,
:mod:`rps_rs.worldlines.orbits`), XT and TX (:mod:`rps_rs.positioning`).

Perturbed world lines are integrated once per (satellites, case, epoch,
rtol, spk, prograde, metric) and reused by every map that needs them.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..constants import C_M_S, GM_EARTH_M3_S2, R_GALILEO_M
from ..dd import to_float
from ..positioning.emission import emission_coordinates
from ..positioning.light import Light, event_time_s, light_model
from ..positioning.status import Status
from ..positioning.u_error import s_errors, u_errors
from ..worldlines.ephemeris import PRESET_EPOCH_UTC, default_spk_path
from ..worldlines.metric import PAPER, MetricChoice, metric_choice
from ..worldlines.orbits import DEFAULT_RTOL, OrbitResult, integrate_orbits
from ..worldlines.pair import WorldLinePair, worldline_pair
from . import users
from .pipeline import StatusCodes

__all__ = ["RealSolvers", "MAP_STATUS_CODES"]

#: Most nominal periods a map's perturbed world lines are integrated over (the integrator's limit).
MAX_PERIODS = 100.0
#: How the positioning statuses map onto the map summary's counters.
MAP_STATUS_CODES = StatusCodes(
    ok=int(Status.OK), other_root_admissible=int(Status.TWO_ADMISSIBLE), no_real_solution=int(Status.NO_REAL_SOLUTION)
)


@dataclass(frozen=True)
class RealSolvers:
    """The Rust solver callables of the map and paper pipelines, with the settings they share.

    Attributes
    ----------
    epoch : str
        ISO UTC epoch of tau = 0 (default the preset's).
    rtol : float
        Relative tolerance of the orbit integration.
    spk : str or None
        SPK kernel file (None: DE421 from skyfield-data).
    prograde : bool
        Prograde constellation instead of the preset's literal retrograde formulas.
    periods : float
        Nominal periods integrated (the span of the perturbed world lines).
    metric : rps_rs.worldlines.metric.MetricChoice
        The metric of the perturbed geodesics (default the paper's,
        :func:`~rps_rs.worldlines.metric.metric_choice` builds others).
    """

    epoch: str = PRESET_EPOCH_UTC
    rtol: float = DEFAULT_RTOL
    spk: str | None = None
    prograde: bool = False
    periods: float = 2.0
    metric: MetricChoice = PAPER

    def description(self) -> str:
        """One paragraph for ``report.md``: world lines, integrator, solvers, direction of motion."""
        motion = (
            "prograde (a = a0 + Omega gamma tau)"
            if self.prograde
            else "retrograde, as the paper's formulas read (a = a0 - Omega gamma tau, inclination 124 deg)"
        )
        geodesics = "g = eta + phi delta"
        if not self.metric.is_default:
            geodesics = f"the metric {self.metric.metric} (zonal degree {self.metric.zonal}, added bodies " + (
                f"{', '.join(self.metric.bodies) or 'none'})"
            )
        return (
            f"Galileo constellation of the paper preset, {motion}. Nominal world lines: circular "
            f"Schwarzschild orbits (Appendix B). Perturbed world lines: geodesics of {geodesics} "
            f"integrated in double-double by the Verner 9(8) pair, rtol {self.rtol:g}, over {self.periods:g} "
            f"nominal periods from epoch {self.epoch} UTC, Moon and Sun from DE421. XT: safeguarded Newton "
            f"on the past light cones; TX: Coll-Ferrando-Morales-Lladosa closed formula, root nearest the "
            f"true event."
        )

    # -- world lines -------------------------------------------------------
    def span_hours(self) -> float:
        """End of the integrated span, h: ``periods`` nominal proper-time periods of the Galileo circle.

        T = 2 pi / (Omega gamma), Omega = sqrt(GM / R^3), gamma = (1 - 3 GM / (c^2 R))^-1/2: the span
        the integrator covers (equal to its tau_end to the last bit), known without integrating.

        Returns
        -------
        float
        """
        omega = math.sqrt(GM_EARTH_M3_S2 / R_GALILEO_M**3)
        gamma = 1.0 / math.sqrt(1.0 - 3.0 * GM_EARTH_M3_S2 / (C_M_S**2 * R_GALILEO_M))
        return self.periods * 2.0 * math.pi / (omega * gamma) / 3600.0

    def covering(self, t_hours, case: str) -> RealSolvers:
        """These solvers, or a copy whose span covers ``t_hours`` (the span follows the request).

        Within the default span nothing changes (so its maps keep their bits); beyond it the
        perturbed world lines are integrated over just enough nominal periods (at most
        :data:`MAX_PERIODS`) to reach ``t_hours`` plus one second.

        Parameters
        ----------
        t_hours : float
            Users' coordinate time after the epoch, hours.
        case : str
            Perturbation case (``"nominal"`` needs no span).

        Returns
        -------
        RealSolvers
        """
        hours = users.validate_t_hours(t_hours)
        if case == "nominal" or hours <= self.span_hours():
            return self
        per_period_h = self.span_hours() / self.periods
        needed = (hours + 1.0 / 3600.0) / per_period_h * (1.0 + 1e-9)
        return dataclasses.replace(self, periods=min(MAX_PERIODS, needed))

    def validate_t_hours(self, t_hours, case: str) -> float:
        """Check, before any integration, that a map time lies inside the perturbed span.

        Parameters
        ----------
        t_hours : float
            Users' coordinate time after the epoch, hours.
        case : str
            Perturbation case; ``"nominal"`` (analytic world lines) accepts any finite time.

        Returns
        -------
        float
            ``t_hours`` as float.

        Raises
        ------
        ValueError
            If ``t_hours`` is not finite or lies outside the integrated span.
        """
        hours = users.validate_t_hours(t_hours)
        if case != "nominal" and not (1.0 / 3600.0 <= hours <= self.span_hours()):
            raise ValueError(
                f"t_hours = {t_hours:g} outside the integrated span: valid {1.0 / 3600:.4f} .. "
                f"{self.span_hours():.4f} h ({self.periods:g} nominal periods)"
            )
        return hours

    def build_worldlines(self, *, satellites, case: str, t_hours: float) -> WorldLinePair:
        """The nominal and perturbed world lines of one map (integrated once, then cached).

        Parameters
        ----------
        satellites : sequence of int
            Four Galileo satellite numbers.
        case : str
            Perturbation case.
        t_hours : float
            Users' time, hours after the epoch.

        Returns
        -------
        rps_rs.worldlines.pair.WorldLinePair

        Raises
        ------
        ValueError
            If ``t_hours`` lies outside the integrated span.
        """
        pair = worldline_pair(
            tuple(int(s) for s in satellites),
            case,
            self.epoch,
            float(self.rtol),
            self.spk,
            bool(self.prograde),
            float(self.periods),
            self.metric,
        )
        if pair.tau_end_s is not None:
            t_s = float(t_hours) * 3600.0
            # every emission happens less than 1 s of light travel before reception
            # for users inside 3e5 km; its proper time must lie in [0, tau_end]
            if not (1.0 <= t_s <= pair.tau_end_s):
                raise ValueError(
                    f"t_hours = {t_hours:g} outside the integrated span: valid "
                    f"{1.0 / 3600:.4f} .. {pair.tau_end_s / 3600:.4f} h "
                    f"({self.periods:g} nominal periods)"
                )
        return pair

    # -- positioning --------------------------------------------------------
    def compute(
        self, events_dd, worldlines: WorldLinePair, direction: str, *, quantity: str = "u-error", light=None
    ) -> dict:
        """U-errors (or S-errors), Jacobian and V_T of users.

        Parameters
        ----------
        events_dd : numpy.ndarray, shape (N, 4, 2)
            User events (t, x, y, z), metres, double-double.
        worldlines : rps_rs.worldlines.pair.WorldLinePair
            From :meth:`build_worldlines`.
        direction : {"paper", "receiver"}
            Which set gives the emission coordinates (U-error only).
        quantity : {"u-error", "s-error"}, optional
            The S-error uses the perturbed world lines (the nominal ones for case nominal) for
            both XT (Shapiro light) and TX (Minkowski light).
        light : rps_rs.positioning.light.Light or None, optional
            The light (None: Minkowski); with the Sun, its position is read at the first user's
            time (all users of a map share it).

        Returns
        -------
        dict
            (N,) arrays ``delta_d_m``, ``delta_t_m`` (m), ``jacobian``, ``tetra_volume`` and ``status``.
        """
        lt = self._light_at(light, events_dd)
        if quantity == "s-error":
            ue = s_errors(events_dd, worldlines.perturbed, lt)
        else:
            ue = u_errors(events_dd, worldlines.nominal, worldlines.perturbed, direction=direction, light=lt)
        return {
            "delta_d_m": ue.delta_d_m,
            "delta_t_m": ue.delta_t_m,
            "jacobian": ue.jacobian,
            "tetra_volume": ue.tetra_volume,
            "status": ue.status,
        }

    def _light_at(self, light, events_dd) -> Light | None:
        if light is None or light.is_minkowski or "sun" not in light.bodies or light.sun_position_m is not None:
            return light
        return light_model(light.model, light.bodies, t_s=event_time_s(events_dd), epoch=self.epoch, spk=self.spk)

    def emission_positions(self, event_dd, *, satellites, t_hours) -> np.ndarray:
        """Nominal emission positions of four satellites seen from one event.

        Parameters
        ----------
        event_dd : array_like, shape (4, 2)
            The user event (t, x, y, z), metres, double-double.
        satellites : sequence of int
            Four Galileo satellite numbers.
        t_hours : float
            The event's time, hours (for the error message).

        Returns
        -------
        numpy.ndarray, shape (4, 3)
            Positions, metres.

        Raises
        ------
        ValueError
            If XT fails for the event.
        """
        lines = _core.WorldLines.nominal("galileo", [int(s) for s in satellites], prograde=bool(self.prograde))
        ev = np.asarray(event_dd, dtype=np.float64).reshape(1, 4, 2)
        xt = emission_coordinates(ev, lines)
        if np.any(xt.status != 0):
            raise ValueError(f"emission coordinates failed for the event at t_hours = {t_hours:g}")
        out = np.empty((4, 3))
        for a in range(4):
            x, _, _ = lines.evaluate(a, xt.tau[0, a].reshape(1, 2))
            out[a] = to_float(x[0, 1:])
        return out

    # -- orbits ---------------------------------------------------------------
    def radial_distance(self, case: str, radius_m: float, n: int = 2001) -> tuple:
        """R(tau) of Galileo satellite 1's orbit with another nominal radius, over the span.

        Parameters
        ----------
        case : str
            Perturbation case.
        radius_m : float
            Nominal orbit radius, m.
        n : int, optional
            Samples (default 2001).

        Returns
        -------
        tau_s : numpy.ndarray, shape (n,)
            Proper times, s.
        r_m : numpy.ndarray, shape (n,)
            Geocentric radius, m.
        """
        return self._radial_orbit(case, radius_m).radius_curve(0, n)

    def radial_extrema(self, case: str, radius_m: float) -> dict:
        """R_max, R_min and R_max - R_min of the same orbit, located by the integrator (not sampled).

        Parameters
        ----------
        case : str
            Perturbation case.
        radius_m : float
            Nominal orbit radius, m.

        Returns
        -------
        dict
            ``r_max_m``, ``r_min_m``, ``r_max_minus_r_min_m`` (m), ``tau_r_max_s``, ``tau_r_min_s`` (s).
        """
        s = self._radial_orbit(case, radius_m).summary(0)
        return {k: s[k] for k in ("r_max_m", "r_min_m", "r_max_minus_r_min_m", "tau_r_max_s", "tau_r_min_s")}

    def orbit_summary(self, case: str, metric: str) -> dict:
        """:meth:`~rps_rs.worldlines.orbits.OrbitResult.summary` of Galileo satellite 1 in ``metric`` (cached).

        Parameters
        ----------
        case : str
            Perturbation case.
        metric : {"paper", "gcrs"}
            The metric (nothing added to the case).

        Returns
        -------
        dict
        """
        choice = metric_choice(metric)
        orbit = _radial_orbit(
            case, float(R_GALILEO_M), self.epoch, self.periods, float(self.rtol), self.spk, bool(self.prograde),
            choice,
        )  # fmt: skip
        return orbit.summary(0)

    def _radial_orbit(self, case: str, radius_m: float) -> OrbitResult:
        return _radial_orbit(
            case, float(radius_m), self.epoch, self.periods, float(self.rtol), self.spk, bool(self.prograde),
            self.metric,
        )  # fmt: skip

    def ephemeris_path(self) -> str:
        """The SPK kernel file the perturbed world lines read."""
        if self.spk is not None:
            return str(self.spk)
        return str(default_spk_path())

    def tag(self) -> str:
        """What identifies these solvers in a stage manifest (another tag never reuses a map)."""
        tag = f"rps_rs real solvers rtol={self.rtol:g} prograde={self.prograde}"
        if not self.metric.is_default:
            tag += f" metric={self.metric.metric} zonal={self.metric.zonal} bodies={','.join(self.metric.bodies)}"
        # the preset epoch is left out, so maps made before --epoch existed are still found complete
        return tag if self.epoch == PRESET_EPOCH_UTC else f"{tag} epoch={self.epoch}"


@functools.lru_cache(maxsize=32)
def _radial_orbit(
    case: str,
    radius_m: float,
    epoch: str,
    periods: float,
    rtol: float,
    spk: str | None,
    prograde: bool,
    metric: MetricChoice = PAPER,
) -> OrbitResult:
    # one integration serves both the figure's curve and the table's refined extrema
    return integrate_orbits(
        [1],
        case,
        "galileo",
        epoch,
        periods,
        rtol,
        radius_m=radius_m,
        spk=spk,
        prograde=prograde,
        **metric.kwargs(),
    )
