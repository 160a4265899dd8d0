"""The maps of a sweep: one per point of the grid, in store order, each with its ``rps-rs map`` command line."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from .config import SweepConfig

__all__ = ["MapSpec", "expand"]


@dataclass(frozen=True)
class MapSpec:
    """One map of the grid.

    Attributes
    ----------
    index : tuple of int
        Its position along each axis of :meth:`SweepConfig.axes` (the store chunk it fills).
    coords : tuple of (str, value)
        The axis names and values, in axis order.
    """

    index: tuple
    coords: tuple

    def value(self, name: str):
        """The value of one axis (None if the grid has no such axis)."""
        return dict(self.coords).get(name)

    def key(self) -> str:
        """A name for the map, unique in its sweep (its chunk index), e.g. ``"0.2.1.0"``."""
        return ".".join(str(i) for i in self.index)

    def label(self) -> str:
        """The coordinates as text, e.g. ``"epoch=2018-12-13T17:00:00 t_hours=19 ..."``."""
        return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in self.coords)

    def map_argv(self, config: SweepConfig, out) -> list:
        """The ``rps-rs map`` arguments that compute the same map into ``out`` (the sweep's oracle)."""
        argv = ["map", "--epoch", self.value("epoch"), "--t-hours", repr(self.value("t_hours"))]
        if config.radius_km is not None:
            argv += ["--radius-km", repr(self.value("radius_km"))]
        else:
            argv += ["--surface", "wgs84", "--height-m", repr(self.value("height_m"))]
            argv += ["--mask-deg", repr(config.mask_deg)]
        argv += ["--case", self.value("case"), "--nside", str(config.nside), "--direction", config.direction]
        argv += ["--cutoff-km", repr(config.cutoff_km)]
        if config.metric != "paper":
            argv += ["--metric", config.metric]
        if config.zonal != 2:
            argv += ["--zonal", str(config.zonal)]
        if config.bodies:
            argv += ["--bodies", ",".join(config.bodies)]
        if config.satellites is not None:
            argv += ["--satellites", ",".join(str(s) for s in config.satellites)]
        if self.value("select") is not None:
            argv += ["--select", self.value("select")]
        if self.value("constellation") is not None:
            argv += ["--constellations", self.value("constellation")]
        return [*argv, "--no-progress", "--out", str(out)]


def expand(config: SweepConfig) -> list:
    """Every map of the grid, in C order of the axes (the last axis varies fastest)."""
    axes = config.axes()
    names = [n for n, _ in axes]
    ranges = [range(len(v)) for _, v in axes]
    return [
        MapSpec(index=idx, coords=tuple((n, axes[a][1][i]) for a, (n, i) in enumerate(zip(names, idx))))
        for idx in itertools.product(*ranges)
    ]
