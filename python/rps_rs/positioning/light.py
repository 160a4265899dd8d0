"""Light models of XT and TX: Minkowski (the paper's) or Shapiro.

``"minkowski"``: signals on the flat light cones, time of flight ``|x - x_A|``
(c = 1, metres). ``"shapiro"``: the light cones of the GCRS metric to first
order, time of flight ``|x - x_A| + Delta`` with the Earth's Shapiro delay
``Delta_E = 2 GM_E ln((r_A + r + rho) / (r_A + r - rho))`` (r_A, r the
geocentric distances of emitter and receiver, rho theirs) and, with ``"sun"``
among the bodies, the Sun's tidal delay (the GCRS holds the Sun only through
its tidal potential; formula in ``rust/src/position/shapiro.rs`` and
``docs/design.md``), the Sun's geocentric position from DE421 at one time.
GM: the paper preset's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .. import _core
from ..constants import C_M_S

__all__ = ["LIGHT_MODELS", "SHAPIRO_BODIES", "Light", "parse_shapiro_bodies", "as_light", "light_model"]

#: Light models, the first the default.
LIGHT_MODELS = ("minkowski", "shapiro")
#: Bodies of the Shapiro delay (``--shapiro-bodies``); the default is the Earth alone.
SHAPIRO_BODIES = ("earth", "sun")


def parse_shapiro_bodies(bodies) -> tuple:
    """``"earth,sun"`` or a sequence of names -> a validated tuple; ValueError naming a bad one."""
    names = [b.strip() for b in bodies.split(",")] if isinstance(bodies, str) else list(bodies)
    if not names or any(not isinstance(b, str) for b in names):
        raise ValueError(f"shapiro bodies: expected names from {', '.join(SHAPIRO_BODIES)}, got {bodies!r}")
    for i, b in enumerate(names):
        if b not in SHAPIRO_BODIES:
            raise ValueError(f"unknown shapiro body {b!r}; valid: {', '.join(SHAPIRO_BODIES)} (e.g. earth,sun)")
        if b in names[:i]:
            raise ValueError(f"shapiro body {b!r} given twice in {bodies!r}")
    return tuple(names)


@dataclass(frozen=True)
class Light:
    """A light model.

    Attributes
    ----------
    model : {"minkowski", "shapiro"}
        Flat light cones, or those of the GCRS metric to first order.
    bodies : tuple of str
        With ``"shapiro"``: the bodies of the delay, from :data:`SHAPIRO_BODIES` (default the Earth).
    sun_position_m : tuple of float or None
        The Sun's geocentric position, metres, when ``"sun"`` is among the bodies
        (:func:`light_model` reads it from DE421).
    """

    model: str = "minkowski"
    bodies: tuple = ("earth",)
    sun_position_m: Optional[tuple] = None

    def __post_init__(self):
        if self.model not in LIGHT_MODELS:
            raise ValueError(f"unknown light model {self.model!r}; valid: {', '.join(LIGHT_MODELS)}")
        object.__setattr__(self, "bodies", parse_shapiro_bodies(self.bodies))

    @property
    def is_minkowski(self) -> bool:
        return self.model == "minkowski"

    def core(self) -> Optional[_core.ShapiroLight]:
        """The Rust light of the kernels (None for Minkowski); ValueError if the Sun lacks its position."""
        if self.is_minkowski:
            return None
        if "sun" in self.bodies and self.sun_position_m is None:
            raise ValueError("shapiro body 'sun' needs the Sun's position: build the light with light_model(..., t_s=)")
        return _core.ShapiroLight(list(self.bodies), self.sun_position_m)

    def describe(self) -> dict:
        """JSON-ready ``{"light": ..., "shapiro_bodies": [...]}`` (no bodies for Minkowski)."""
        if self.is_minkowski:
            return {"light": self.model}
        return {"light": self.model, "shapiro_bodies": list(self.bodies)}


@dataclass(frozen=True)
class _CoreLight(Light):
    """A :class:`Light` wrapping a ready ``_core.ShapiroLight`` (for instance with another GM)."""

    kernel: Optional[_core.ShapiroLight] = None

    def __init__(self, kernel: _core.ShapiroLight):
        object.__setattr__(self, "model", "shapiro")
        object.__setattr__(self, "bodies", tuple(kernel.bodies))
        object.__setattr__(self, "sun_position_m", None)
        object.__setattr__(self, "kernel", kernel)

    def core(self) -> Optional[_core.ShapiroLight]:
        return self.kernel


def as_light(light) -> Light:
    """A :class:`Light` from None, a model name, a Light or a ``_core.ShapiroLight``; ValueError otherwise."""
    if light is None:
        return Light()
    if isinstance(light, Light):
        return light
    if isinstance(light, _core.ShapiroLight):  # a kernel light with its own GM (tests, studies)
        return _CoreLight(light)
    if isinstance(light, str):
        return Light(light)
    raise ValueError(f"light: expected one of {', '.join(LIGHT_MODELS)} or a Light, got {light!r}")


def light_model(model: str = "minkowski", bodies="earth", *, t_s=None, epoch=None, spk=None) -> Light:
    """A validated :class:`Light`, the Sun's geocentric position read from the ephemeris when needed.

    Parameters
    ----------
    model : {"minkowski", "shapiro"}
    bodies : str or sequence of str
        ``"earth"`` (default) or ``"earth,sun"`` (any of :data:`SHAPIRO_BODIES`).
    t_s : float or None
        With the Sun: the time, s after ``epoch``, of its position (the Sun moves < 3 km during
        a GNSS signal's flight, which changes its tidal delay by < 1e-15 m). None: no position
        yet (the map solvers read it at their users' time; XT and TX need it).
    epoch : str or None
        ISO UTC epoch of t = 0 (None: the paper preset's).
    spk : str or None
        SPK kernel (None: DE421 from skyfield-data).

    Returns
    -------
    Light

    Raises
    ------
    ValueError
        For an unknown model or body, or a ``t_s`` that is not a finite number.
    """
    light = Light(model, parse_shapiro_bodies(bodies))
    if light.is_minkowski or "sun" not in light.bodies:
        return light
    import math

    from ..worldlines.ephemeris import PRESET_EPOCH_UTC, cached_ephemeris

    if t_s is None:
        return light  # the map solvers read the Sun at their users' time
    if isinstance(t_s, bool) or not isinstance(t_s, (int, float)) or not math.isfinite(float(t_s)):
        raise ValueError(f"shapiro body 'sun': t_s must be a finite time in s after the epoch, got {t_s!r}")
    pos = cached_ephemeris(spk).sun_geocentric_after(epoch or PRESET_EPOCH_UTC, float(t_s))[0]
    return Light(model, light.bodies, tuple(float(v) for v in pos))


def event_time_s(events_dd) -> float:
    """The coordinate time, s, of the first event of (N, 4, 2) rows (where the Sun is read)."""
    return float(events_dd[0, 0, 0] + events_dd[0, 0, 1]) / C_M_S if len(events_dd) else 0.0
