"""Which metric the satellites' geodesics follow, with its Earth harmonics and extra bodies.

One value, :class:`MetricChoice`, carries the choice from the CLI flags (``--metric``, ``--zonal``,
``--bodies``) and the Python keywords (``metric=``, ``zonal=``, ``bodies=``) to the integration
(:func:`~rps_rs.worldlines.orbits.integrate_orbits`), validated once by :func:`metric_choice`.

``paper`` (the default) is the paper's g = eta + phi delta with the case's Earth, Moon and Sun;
``gcrs`` the GCRS metric of IAU 2000 B1.3 (rust/src/dynamics/gcrs.rs) with, on top of the case's
perturbers, EGM2008's J3..JN (``zonal`` N) and the exact tidal potential of further ``bodies``
(moon, sun, venus, mars, jupiter from the SPK kernel, always moving).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["METRICS", "BODIES", "MAX_ZONAL", "PAPER", "MetricChoice", "metric_choice", "parse_bodies"]

#: The metrics of the satellites' geodesics: the paper's g = eta + phi delta (default) and the
#: GCRS metric of IAU 2000 Resolution B1.3 (Soffel et al. 2003), Earth monopole + J2, the exact
#: tidal potential of the Moon and the Sun, the Earth's gravitomagnetic potential.
METRICS = ("paper", "gcrs")
#: Bodies ``bodies=`` / ``--bodies`` may add to a case, in the order they are integrated.
BODIES = ("moon", "sun", "venus", "mars", "jupiter")
#: Highest zonal degree of the GCRS metric's Earth (EGM2008 J3..J6; rust/src/constants.rs).
MAX_ZONAL = 6
#: The bodies the paper's metric can carry (the planets enter the GCRS metric only).
_PAPER_BODIES = ("moon", "sun")


@dataclass(frozen=True)
class MetricChoice:
    """A validated metric with its Earth harmonics and added bodies.

    Attributes
    ----------
    metric : str
        One of :data:`METRICS`.
    zonal : int
        Highest zonal degree, 2..6 (2: the case's J2 only).
    bodies : tuple of str
        Bodies added to the case's perturbers, in :data:`BODIES` order, each once.
    """

    metric: str = "paper"
    zonal: int = 2
    bodies: tuple = ()

    @property
    def is_default(self) -> bool:
        """True for the paper's metric with nothing added (the outputs of the paper preset)."""
        return self == PAPER

    def kwargs(self) -> dict:
        """``metric``, ``zonal``, ``bodies`` as :func:`~rps_rs.worldlines.orbits.integrate_orbits` takes them."""
        return {"metric": self.metric, "zonal": self.zonal, "bodies": self.bodies}

    def summary_items(self) -> dict:
        """Keys a map or track summary records: none for the default, else ``metric``, ``zonal``, ``bodies``."""
        if self.is_default:
            return {}
        return {"metric": self.metric, "zonal": self.zonal, "bodies": list(self.bodies)}

    def title_suffix(self) -> str:
        """What a figure title adds: nothing for the default, e.g. ``"   metric gcrs, J2..J6, +venus"``."""
        if self.is_default:
            return ""
        parts = [f"metric {self.metric}"]
        if self.zonal > 2:
            parts.append(f"J2..J{self.zonal}")
        parts += [f"+{b}" for b in self.bodies]
        return "   " + ", ".join(parts)


#: The paper's metric with nothing added (the default everywhere).
PAPER = MetricChoice()


def parse_bodies(bodies) -> tuple:
    """Body names from a comma-separated string or a sequence, in :data:`BODIES` order.

    Raises
    ------
    ValueError
        For an unknown name, a repeated one, or something that is not a string or a sequence of strings.
    """
    if bodies is None:
        return ()
    if isinstance(bodies, str):
        names = [b.strip().lower() for b in bodies.split(",") if b.strip()]
    else:
        try:
            items = list(bodies)
        except TypeError:
            raise ValueError(f"bodies {bodies!r} invalid: expected names from {', '.join(BODIES)}") from None
        if not all(isinstance(b, str) for b in items):
            raise ValueError(f"bodies {bodies!r} invalid: expected names from {', '.join(BODIES)}")
        names = [b.strip().lower() for b in items]
    seen: list = []
    for n in names:
        if n not in BODIES:
            raise ValueError(f"unknown body {n!r}: valid {', '.join(BODIES)}")
        if n in seen:
            raise ValueError(f"body {n!r} appears twice: each body may appear once")
        seen.append(n)
    return tuple(b for b in BODIES if b in seen)


def metric_choice(metric="paper", zonal=2, bodies=()) -> MetricChoice:
    """Validate a metric, a zonal degree and added bodies (before any work).

    Parameters
    ----------
    metric : {"paper", "gcrs"}
    zonal : int
        2..6; above 2 with ``"gcrs"`` only.
    bodies : str or sequence of str
        Names from :data:`BODIES` (comma-separated in a string); the planets with ``"gcrs"`` only.

    Returns
    -------
    MetricChoice

    Raises
    ------
    ValueError
        Naming the bad value and the valid range.
    """
    if not isinstance(metric, str) or metric not in METRICS:
        raise ValueError(f"unknown metric {metric!r}: valid {', '.join(METRICS)}")
    if isinstance(zonal, bool) or not isinstance(zonal, (int, np.integer)) or not 2 <= int(zonal) <= MAX_ZONAL:
        raise ValueError(f"zonal degree {zonal!r} invalid: valid 2..{MAX_ZONAL}")
    if int(zonal) > 2 and metric != "gcrs":
        raise ValueError(f"zonal degree {zonal}: the EGM2008 zonal terms are available with metric 'gcrs' only")
    names = parse_bodies(bodies)
    planets = [b for b in names if b not in _PAPER_BODIES]
    if planets and metric != "gcrs":
        raise ValueError(
            f"body {planets[0]!r} enters the GCRS metric only: valid with metric 'paper' moon, sun "
            f"(or give metric 'gcrs')"
        )
    return MetricChoice(metric, int(zonal), names)
