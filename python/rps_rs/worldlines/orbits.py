"""Perturbed satellite world lines (the paper's Appendix C), integrated in Rust.

The Earth–Moon–Sun motion is integrated once (Newtonian, coordinate time,
dense output) from the geocentric DE421 states at the epoch; each satellite's
geodesic of g = eta + phi delta is then integrated in proper time against it,
the 27 Galileo satellites in parallel. All lengths and times are metres
(c = 1) unless a name says ``_s`` or ``_km``; double-double values are
``(hi, lo)`` pairs.

``metric="gcrs"`` integrates the GCRS metric of IAU 2000 B1.3 instead
(rust/src/dynamics/gcrs.rs), in geocentric coordinates; ``zonal`` and
``bodies`` add EGM2008 harmonics and further bodies (:mod:`.metric`).

``integrator="encke"`` integrates, in the paper's metric, the deviation from
the nominal circular world line with float64 stages and a double-double
state (rust/src/worldline/encke.rs) instead of the full state in
double-double: about 5x faster, the same model and accuracy budget
(docs/design.md, "Encke integration").

Raises ValueError for bad arguments (unknown case, metric, integrator, body, constellation or
satellite; a satellite repeated or not an integer; circular orbits that are
not 4 finite numbers; radius not finite or <= R_earth; rtol outside 1e-28..1e-12;
periods outside (0, 100]; epoch outside the ephemeris) and
:class:`~rps_rs.errors.EphemerisError` for a missing or corrupt SPK file.
"""

from __future__ import annotations

import time

import numpy as np

from .. import _core
from ..constants import C_M_S
from ..dd import format_decimal, to_float
from .ephemeris import PRESET_EPOCH_UTC, Ephemeris, geocentric_states, planet_terms
from .metric import MAX_ZONAL, METRICS, metric_choice

__all__ = [
    "CASES",
    "METRICS",
    "MAX_ZONAL",
    "INTEGRATORS",
    "GCRS_CONSTRAINT_NOTE",
    "DEFAULT_RTOL",
    "OrbitResult",
    "integrate_orbits",
    "perturbed_worldlines",
    "CONSTRAINT_NOTE",
    "SUMMARY_DIGITS",
]

#: The paper's six perturbation cases.
CASES = ("earth", "moon", "sun", "moon+sun", "j2", "all")
#: Default relative tolerance. Measured by convergence against rtol 1e-25
#: (docs/design.md, "Satellite world lines"): the position error at tau_end
#: after two periods is ~5.9e-12 m for Galileo (every case), 1.0e-11 m at
#: 5e4 km and 5.5e-11 m at 1.5e5 km, so <= 1e-10 m everywhere in the paper;
#: rtol 1e-17 would give 5.4e-11 m for Galileo but 5e-10 m at 1.5e5 km.
DEFAULT_RTOL = 1e-18
#: How the geodesics are integrated: the full state in double-double (default) or, in the paper's
#: metric, the Encke deviation from the nominal circle with float64 stages and a double-double state.
INTEGRATORS = ("direct", "encke")
#: What g(u,u) + 1 does in this model (said in every output).
CONSTRAINT_NOTE = (
    "g(u,u)+1 is not conserved beyond ~1e-11 with the Sun on: the paper's metric "
    "treats the moving bodies' potential as static; accuracy is checked by convergence instead"
)

#: What g(u,u) + 1 does in the GCRS metric (said in every output of that metric).
GCRS_CONSTRAINT_NOTE = (
    "g(u,u)+1 is a first integral of the GCRS geodesic equations (time derivatives of the tidal "
    "potential included): its drift measures the integrator"
)


#: Significant digits of the ``_str`` twins of the double-double measurements.
SUMMARY_DIGITS = 32


def _dd_str(pair, scale: float = 1.0) -> str:
    return format_decimal(pair[0], pair[1], digits=SUMMARY_DIGITS, scale=scale)


def _dd_float(pair) -> float:
    return float(to_float(np.asarray(pair, dtype=np.float64)))


class OrbitResult:
    """Integrated satellites of one case: measurements, R(tau), world lines.

    Returned by :func:`integrate_orbits`; ``len(result)`` is the number of satellites.

    Attributes
    ----------
    core : rps_rs._core.OrbitSet
        The Rust integration (dense output of every satellite and of the bodies).
    epoch : str or datetime.datetime
        UTC epoch of tau = 0.
    spk : str or None
        SPK kernel file (None: DE421 from skyfield-data).
    wall_s : float
        Wall time of the Rust integration call (bodies + satellites + extrema), s,
        excluding ephemeris loading.
    """

    def __init__(self, core, epoch, spk, wall_s: float):
        self.core = core
        self.epoch = epoch
        self.spk = spk
        self.wall_s = wall_s

    def __len__(self) -> int:
        return len(self.core)

    @property
    def integrator(self) -> str:
        """How the geodesics were integrated: ``'direct'`` or ``'encke'``."""
        return self.core.integrator

    @property
    def labels(self) -> list:
        """Satellite labels, e.g. ``['galileo-1']``, in the order of the indices."""
        return self.core.labels

    def summary(self, index: int = 0) -> dict:
        """Measurements of one satellite as plain floats, with 32-digit ``_str`` twins of the double-doubles.

        Parameters
        ----------
        index : int, optional
            Which satellite (default 0).

        Returns
        -------
        dict
            ``satellite``, ``case``, ``metric``; ``r_max_m``, ``r_min_m``, ``r_max_minus_r_min_m`` (m) and
            ``u0_minus_gamma``; ``tau_r_max_s``, ``tau_r_min_s``, ``tau_end_s`` (proper time, s); each
            with its ``_str`` twin; ``gamma_str``, ``max_abs_constraint``, ``steps``, ``rejected_steps``,
            ``rhs_evals`` and ``satellite_wall_s`` (s).

        Raises
        ------
        ValueError
            For an index outside ``0 .. len(self) - 1``.
        """
        s = self.core.summary(index)
        out = {"satellite": s["label"], "case": self.core.case, "metric": self.core.metric}
        for key in ("r_max_m", "r_min_m", "r_max_minus_r_min_m", "u0_minus_gamma"):
            out[key] = _dd_float(s[key])
            out[key + "_str"] = _dd_str(s[key])
        for key in ("tau_r_max", "tau_r_min", "tau_end"):
            p = s[key + "_m"]
            out[key + "_s"] = _dd_float(p) / C_M_S
            out[key + "_s_str"] = _dd_str(p, scale=C_M_S)
        out["gamma_str"] = _dd_str(s["gamma"])
        out["max_abs_constraint"] = s["max_abs_constraint"]
        out["steps"] = s["steps"]
        out["rejected_steps"] = s["rejected_steps"]
        out["rhs_evals"] = s["rhs_evals"]
        out["satellite_wall_s"] = s["wall_s"]
        return out

    def tau_end_m(self, index: int = 0) -> float:
        """End of the proper-time span, metres, rounded to float64 (may exceed the span by < 1 ulp).

        Parameters
        ----------
        index : int, optional
            Which satellite (default 0).

        Returns
        -------
        float
        """
        return _dd_float(self.core.summary(index)["tau_end_m"])

    def tau_end_dd(self, index: int = 0) -> np.ndarray:
        """End of the proper-time span as double-double.

        Parameters
        ----------
        index : int, optional
            Which satellite (default 0).

        Returns
        -------
        numpy.ndarray, shape (1, 2)
            (hi, lo), metres.
        """
        return np.array([self.core.summary(index)["tau_end_m"]], dtype=np.float64)

    def radius_m(self, index: int, tau_m) -> np.ndarray:
        """Geocentric radius R(tau) of one satellite.

        Parameters
        ----------
        index : int
            Which satellite.
        tau_m : array_like of float
            Proper times, metres (float64, flattened to N).

        Returns
        -------
        numpy.ndarray, shape (N,)
            R in metres, rounded to float64.

        Raises
        ------
        ValueError
            If a proper time lies outside the integrated span.
        """
        tau = np.asarray(tau_m, dtype=np.float64).reshape(-1)
        r, status = self.core.radius(index, np.stack([tau, np.zeros_like(tau)], axis=1))
        if np.any(status != 0):
            bad = tau[status != 0][0]
            raise ValueError(f"tau = {bad} m outside the integrated span: valid 0 .. {self.tau_end_m(index)} m")
        return to_float(r[:, 0])

    def radius_curve(self, index: int = 0, n: int = 2001) -> tuple:
        """R(tau) sampled uniformly over the whole span.

        Parameters
        ----------
        index : int, optional
            Which satellite (default 0).
        n : int, optional
            Number of samples (default 2001).

        Returns
        -------
        tau_s : numpy.ndarray, shape (n,)
            Proper times, seconds.
        r_m : numpy.ndarray, shape (n,)
            Geocentric radius, metres.
        """
        tau_m = self.tau_grid_m(index, n)
        return tau_m / C_M_S, self.radius_m(index, tau_m)

    def tau_grid_m(self, index: int = 0, n: int = 2001) -> np.ndarray:
        """Uniformly spaced proper times inside the span [0, tau_end].

        Parameters
        ----------
        index : int, optional
            Which satellite (default 0).
        n : int, optional
            Number of times (default 2001).

        Returns
        -------
        numpy.ndarray, shape (n,)
            Proper times, metres (the last one nudged inside the span when tau_end's lo part is negative).
        """
        hi, lo = self.tau_end_dd(index)[0]
        tau_m = np.linspace(0.0, hi, n)
        if lo < 0:
            tau_m[-1] = np.nextafter(hi, 0.0)
        return tau_m

    def worldlines(self):
        """The geocentric perturbed world lines, for positioning.

        Returns
        -------
        rps_rs.WorldLines
            One line per satellite, labelled ``<label>:<case>``, with the finite span [0, tau_end]
            (evaluation outside it gives status 3).
        """
        return self.core.worldlines()

    def moon_vs_de421(self, n: int = 49, spk=None) -> dict:
        """The propagated geocentric Moon (Moon - Earth) against the ephemeris kernel over the bodies' span.

        Parameters
        ----------
        n : int, optional
            Number of coordinate times compared (default 49).
        spk : str or None, optional
            SPK kernel to compare with (default: the one integrated from).

        Returns
        -------
        dict
            ``max_diff_m`` (float, m), ``t_s`` (n,) coordinate times (s) and ``diff_m`` (n,) distances (m).

        Raises
        ------
        ValueError
            When the Moon is not part of this case.
        """
        names = self.core.body_names
        if "moon" not in names:
            raise ValueError(f"case {self.core.case!r} has no Moon: valid cases with the Moon: moon, moon+sun, all")
        im = names.index("moon")
        t_end_m = max(self.tau_end_m(i) * _dd_float(self.core.summary(i)["gamma"]) for i in range(len(self)))
        t_m = np.linspace(0.0, t_end_m, n)
        st, status = self.core.bodies_state(np.stack([t_m, np.zeros_like(t_m)], axis=1))
        if np.any(status != 0):
            raise RuntimeError("bodies dense output failed inside its span")
        pos = to_float(st)
        ours = pos[:, 6 * im : 6 * im + 3] - pos[:, 0:3]
        eph = Ephemeris(spk if spk is not None else self.spk)
        ref = eph.moon_geocentric_after(self.epoch, t_m / C_M_S)
        d = np.linalg.norm(ours - ref, axis=1)
        return {"max_diff_m": float(d.max()), "t_s": t_m / C_M_S, "diff_m": d}


def integrate_orbits(
    satellites=(1,),
    case: str = "all",
    constellation: str = "galileo",
    epoch=PRESET_EPOCH_UTC,
    periods: float = 2.0,
    rtol: float = DEFAULT_RTOL,
    radius_m=None,
    circular=None,
    spk=None,
    prograde: bool = False,
    metric: str = "paper",
    zonal: int = 2,
    bodies=(),
    integrator: str = "direct",
) -> OrbitResult:
    """Integrate perturbed satellites (geodesics of the paper's or the GCRS metric) and measure R(tau).

    Parameters
    ----------
    satellites : sequence of int or None, optional
        1-based numbers in ``constellation`` ('galileo' 1..27, 'gps' 1..24), each at most once;
        None to integrate only ``circular`` orbits. Default ``(1,)``.
    case : str, optional
        Perturbations: one of :data:`CASES` (default ``"all"``: J2, Moon and Sun).
    constellation : {"galileo", "gps"}, optional
        Walker constellation of ``satellites``.
    epoch : str or datetime.datetime, optional
        ISO-8601 UTC epoch of tau = 0 (default the preset's, 2018-12-13T17:00:00).
    periods : float, optional
        Nominal proper-time periods to integrate, 0 < periods <= 100 (default 2).
    rtol : float, optional
        Relative tolerance, 1e-28 <= rtol <= 1e-12 (default :data:`DEFAULT_RTOL`).
    radius_m : float or None, optional
        Replaces the constellation's orbit radius, m (finite, > R_earth).
    circular : sequence of (radius_m, Theta_deg, psi_deg, a0_deg) or None, optional
        Further circular orbits: radius in metres, plane angles and phase in degrees.
    spk : str or None, optional
        Another SPK kernel file (default DE421 from skyfield-data).
    prograde : bool, optional
        Prograde motion instead of the preset's literal (retrograde) formulas.
    metric : {"paper", "gcrs"}, optional
        The metric whose geodesics are integrated (:data:`METRICS`): the paper's (default) or the GCRS
        metric of IAU 2000 B1.3 (geocentric coordinates, tidal Moon and Sun, Earth spin).
    zonal : int, optional
        With ``metric="gcrs"``: the highest zonal degree N in 2..6; J3..JN of EGM2008 (Pavlis et al.
        2012, tide-free, reference radius 6378136.3 m) are added to the case's Earth (default 2: none).
    bodies : str or sequence of str, optional
        Bodies added to the case's perturbers (:data:`~rps_rs.worldlines.metric.BODIES`: moon, sun,
        venus, mars, jupiter; comma-separated in a string), integrated with the others from the kernel's
        states at the epoch (always moving); venus, mars and jupiter with ``metric="gcrs"`` only, where
        every body enters through its exact tidal potential. Default none.
    integrator : {"direct", "encke"}, optional
        :data:`INTEGRATORS`: the full state in double-double (default), or with ``metric="paper"`` the
        deviation from the nominal circle (Encke) with float64 stages and a double-double state, the
        same model within the same error budget at a fraction of the cost.

    Returns
    -------
    OrbitResult

    Raises
    ------
    ValueError
        For bad arguments (see the module docstring) or an epoch outside the ephemeris.
    rps_rs.EphemerisError
        For a missing or corrupt SPK file.
    RuntimeError
        If an integration fails.
    """
    choice = metric_choice(metric, zonal, bodies)
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise ValueError(f"unknown integrator {integrator!r}: valid {', '.join(INTEGRATORS)}")
    if integrator == "encke" and choice.metric != "paper":
        raise ValueError(
            f"integrator 'encke' with metric '{choice.metric}' invalid: the Encke integrator is available with metric "
            "'paper' only"
        )
    sats = None if satellites is None else _satellite_numbers(satellites, constellation)
    circ = None if circular is None else _circular_orbits(circular)
    periods = _number("periods", periods, "0 < periods <= 100")
    rtol = _number("rtol", rtol, "1e-28 <= rtol <= 1e-12")
    if radius_m is not None:
        radius_m = _number("radius_m", radius_m, "finite radius > R_earth = 6378137 m")
    terms = geocentric_states(epoch, spk).terms_km
    planets = [b for b in choice.bodies if b not in ("moon", "sun")]
    if planets:
        terms = np.concatenate([terms, planet_terms(planets, epoch, spk)])
    start = time.perf_counter()
    core = _core.orbit_integrate(
        terms,
        case,
        periods,
        rtol,
        constellation=constellation,
        satellites=sats,
        circular=circ,
        radius_m=radius_m,
        prograde=bool(prograde),
        metric=choice.metric,
        zonal=choice.zonal,
        bodies=list(choice.bodies) or None,
        integrator=integrator,
    )
    wall = time.perf_counter() - start
    return OrbitResult(core, epoch, spk, wall)


def _number(name: str, value, valid: str) -> float:
    """``value`` as a float (NaN and inf pass through to the range checks); ValueError if not a real number."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} {value!r} invalid: expected a number, valid {valid}")
    return float(value)


def _satellite_numbers(satellites, constellation) -> list:
    """Distinct integer satellite numbers; ValueError for a non-integer, a negative number or a repeat."""
    sats = []
    for s in np.atleast_1d(np.asarray(satellites, dtype=object)).tolist():
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)):
            raise ValueError(
                f"satellite number {s!r} invalid: expected an integer, valid 1..27 (galileo) or 1..24 (gps)"
            )
        size = {"galileo": 27, "gps": 24}.get(constellation)
        if s < 1 and size is not None:
            raise ValueError(f"unknown {constellation} satellite number {s}: valid 1..{size}")
        if int(s) in sats:
            raise ValueError(f"satellite {s} appears twice: each satellite may appear once")
        sats.append(int(s))
    return sats


def _circular_orbits(circular) -> list:
    """(radius_m, Theta_deg, psi_deg, a0_deg) tuples of finite numbers; ValueError otherwise."""
    out = []
    for i, c in enumerate(circular):
        try:
            row = tuple(float(v) for v in c)
        except (TypeError, ValueError):
            raise ValueError(
                f"circular[{i}] = {c!r} invalid: expected 4 numbers (radius_m, Theta_deg, psi_deg, a0_deg)"
            ) from None
        if len(row) != 4:
            raise ValueError(f"circular[{i}] has {len(row)} values: expected 4 (radius_m, Theta_deg, psi_deg, a0_deg)")
        if not all(np.isfinite(row[1:])):
            raise ValueError(f"circular[{i}] angles {row[1:]} invalid: valid finite angles in degrees")
        out.append(row)
    return out


def perturbed_worldlines(
    satellites,
    case="all",
    constellation="galileo",
    epoch=PRESET_EPOCH_UTC,
    periods=2.0,
    rtol=DEFAULT_RTOL,
    radius_m=None,
    spk=None,
    prograde=False,
    metric="paper",
    zonal=2,
    bodies=(),
    integrator="direct",
):
    """Geocentric perturbed world lines of ``satellites``, for positioning.

    Parameters
    ----------
    satellites, case, constellation, epoch, periods, rtol, radius_m, spk, prograde, metric, zonal, bodies, integrator
        As :func:`integrate_orbits`.

    Returns
    -------
    rps_rs.WorldLines
        Each line has a finite span [0, tau_end] (metres); evaluation outside it gives status 3.

    Raises
    ------
    ValueError, rps_rs.EphemerisError
        As :func:`integrate_orbits`.
    """
    return integrate_orbits(
        satellites,
        case,
        constellation,
        epoch,
        periods,
        rtol,
        radius_m,
        None,
        spk,
        prograde,
        metric,
        zonal,
        bodies,
        integrator,
    ).worldlines()
