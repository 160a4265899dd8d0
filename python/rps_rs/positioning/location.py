"""Location (TX): events from four emission proper times.

The closed formula of Coll, Ferrando & Morales-Lladosa (2010), in
double-double relative to the fourth emission event. Both roots are always
returned; ``roots[:, 0]`` is the root with J > 0 (satellites seen with
positive orientation), ``roots[:, 1]`` the one with J < 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from ..dd import to_float
from .batches import BLOCK_USERS, FIX_LAYOUT, blockwise, flat
from .light import as_light
from .validation import as_dd_rows, check_execution, check_lines

__all__ = ["Location", "locate", "locate_events"]

#: Rules that pick one root when both are admissible (see :func:`locate`).
CHOICES = ("orientation", "nearest")


@dataclass(frozen=True)
class Location:
    """TX result for N users.

    Attributes
    ----------
    event : numpy.ndarray, shape (N, 4, 2)
        Chosen event (t, x, y, z), metres; NaN when none.
    roots : numpy.ndarray, shape (N, 2, 4, 2)
        Both roots (J > 0 first), NaN where not real.
    admissible : numpy.ndarray of bool, shape (N, 2)
        Root in the future of all four emissions.
    chi_class : numpy.ndarray of int8, shape (N,)
        -1 chi timelike (unique), 0 null/zero, +1 spacelike.
    status : numpy.ndarray of int8, shape (N,)
        :class:`~rps_rs.positioning.status.Status` codes.
    """

    event: np.ndarray
    roots: np.ndarray
    admissible: np.ndarray
    chi_class: np.ndarray
    status: np.ndarray

    @property
    def event_m(self) -> np.ndarray:
        """Chosen events rounded to float64, shape (N, 4), metres."""
        return to_float(self.event)


def location_from_core(n: int, chosen, roots, admissible, chi_class, status) -> Location:
    """A :class:`Location` from the flat TX output columns of N users (reshaped, not copied)."""
    return Location(chosen.reshape(n, 4, 2), roots.reshape(n, 2, 4, 2), admissible.reshape(n, 2), chi_class, status)


def locate(
    tau,
    lines,
    *,
    choose: str = "orientation",
    orientation=None,
    reference=None,
    chunk: int = 64,
    threads: int | None = None,
    block: int = BLOCK_USERS,
    light=None,
) -> Location:
    """TX: the events whose emission coordinates on ``lines`` are ``tau``.

    Parameters
    ----------
    tau : array_like
        (N, 4) float64 or (N, 4, 2) double-double proper times, metres.
    lines : rps_rs.WorldLines
        Exactly four distinct satellites.
    choose : {"orientation", "nearest"}, optional
        How to pick when both roots are admissible: "orientation" keeps the root whose
        sign of J equals ``orientation`` (the criterion of Coll, Ferrando &
        Morales-Lladosa, PRD 86, 084036); "nearest" the root nearest ``reference`` in
        space, as in simulations where the true event is known.
    orientation : array_like or float or None, optional
        (N,) or scalar +1/-1; 0, NaN or None mean unknown (status AMBIGUOUS when both
        roots are admissible). Only with ``choose="orientation"``.
    reference : array_like or None, optional
        (N, 4) or (N, 4, 2) events, metres. Only with ``choose="nearest"``.
    chunk, threads, block : optional
        Execution only, as in :func:`~rps_rs.positioning.emission.emission_coordinates`.
    light : str or rps_rs.positioning.light.Light or None, optional
        ``"minkowski"`` (default: the closed CFM10 roots) or Shapiro light: both CFM10 roots
        corrected by Newton steps onto the Shapiro light cones (a failed correction is the
        element's status: NO_CONVERGENCE, RANK_DEFICIENT or NOT_FINITE, NaN).

    Returns
    -------
    Location
        Per-element failures are statuses (NaN values).

    Raises
    ------
    ValueError
        For shapes, wrong choose/orientation/reference values, a line count other than 4,
        repeated satellites, an unknown light model.
    TypeError
        If ``lines`` is not a WorldLines.
    """
    check_lines("lines", lines, exactly=4)
    check_execution(chunk, threads)
    core_light = as_light(light).core()
    t = as_dd_rows("tau", tau, 4)
    n = t.shape[0]
    orient, ref = root_rule_arrays(n, choose, orientation, reference)
    rule = (orient, ref, chunk, threads, core_light)
    return _tx_blocks(n, block, rule, _core.tx_locate, lambda lo, hi: (flat(t[lo:hi]), lines))


def locate_events(
    emissions,
    *,
    choose: str = "orientation",
    orientation=None,
    reference=None,
    chunk: int = 64,
    threads: int | None = None,
    block: int = BLOCK_USERS,
    light=None,
) -> Location:
    """TX from the four emission events themselves, without world lines.

    Parameters
    ----------
    emissions : array_like
        (N, 4, 4) float64 or (N, 4, 4, 2) double-double: for each user the four emission
        events (t, x, y, z), metres, satellite along axis 1.
    choose, orientation, reference : optional
        As in :func:`locate`.
    chunk, threads, block : optional
        Execution only.
    light : optional
        As in :func:`locate`.

    Returns
    -------
    Location

    Raises
    ------
    ValueError
        For shapes, bad rule arguments, an unknown light model.
    """
    check_execution(chunk, threads)
    core_light = as_light(light).core()
    g = np.asarray(emissions)
    if g.dtype.kind not in "fiu":
        raise ValueError(f"emissions: expected a float64 array, got dtype {g.dtype}")
    g = g.astype(np.float64, copy=False)
    if g.ndim == 3:
        g = np.stack([g, np.zeros_like(g)], axis=-1)
    if g.ndim != 4 or g.shape[1:] != (4, 4, 2):
        raise ValueError(f"emissions: expected shape (N, 4, 4) or (N, 4, 4, 2), got {np.shape(emissions)}")
    n = g.shape[0]
    orient, ref = root_rule_arrays(n, choose, orientation, reference)
    rule = (orient, ref, chunk, threads, core_light)
    return _tx_blocks(
        n, block, rule, _core.tx_from_events, lambda lo, hi: (np.ascontiguousarray(g[lo:hi].reshape(-1, 2)),)
    )


def _tx_blocks(n: int, block: int, rule, kernel, inputs) -> Location:
    """A TX kernel over user blocks: ``kernel(*inputs(lo, hi), fix, orientation, reference, chunk, threads, light)``."""
    orient, ref, chunk, threads, light = rule

    def call(lo, hi, fix):
        kernel(
            *inputs(lo, hi),
            tuple(fix),
            block_rows(orient, lo, hi, 1),
            block_rows(ref, lo, hi, 4),
            chunk,
            threads,
            light,
        )

    return location_from_core(n, *blockwise(n, FIX_LAYOUT, call, block))


def block_rows(a, lo: int, hi: int, per_user: int):
    return None if a is None else np.ascontiguousarray(a[lo * per_user : hi * per_user])


def root_rule_arrays(n: int, choose: str, orientation, reference):
    """Validated (orientation int8 (n,) or None, reference (n*4, 2) or None)."""
    if choose not in CHOICES:
        raise ValueError(f"choose: expected one of {CHOICES}, got {choose!r}")
    if choose == "orientation":
        if reference is not None:
            raise ValueError("reference: only used with choose='nearest'")
        o = np.zeros(n, dtype=np.int8) if orientation is None else np.asarray(orientation)
        if o.dtype.kind == "f":
            o = np.where(np.isnan(o), 0, o)  # NaN (e.g. the sign of a failed J): unknown
        o = np.broadcast_to(o, (n,)) if o.ndim == 0 else o
        if o.shape != (n,) or not np.isin(o, (-1, 0, 1)).all():
            raise ValueError(f"orientation: expected {n} values in {{-1, 0, +1}} (or one scalar), got {o!r:.80}")
        return np.ascontiguousarray(o, dtype=np.int8), None
    if reference is None:
        raise ValueError("reference: choose='nearest' needs reference events of shape (N, 4)")
    if orientation is not None:
        raise ValueError("orientation: only used with choose='orientation'")
    r = as_dd_rows("reference", reference, 4)
    if r.shape[0] != n:
        raise ValueError(f"reference: expected {n} rows (one per user), got {r.shape[0]}")
    return None, flat(r)
