"""Which satellites a receiver sees: elevation mask and Earth occultation.

The Rust kernel (``rust/src/visibility.rs``, float64) rotates every
emission point into the Earth-fixed frame with the receiver's C2T matrix,
takes its elevation above the receiver's ellipsoidal horizon (east-north-up
frame of the geodetic latitude and longitude; up = the WGS84 normal) and
tests the straight segment from the emission point to the receiver against
the WGS84 ellipsoid (scaled to a unit sphere), ignoring the 1 mm of the
segment next to the receiver (the float64 rounding of a receiver on the
surface; it lets through only rays within 5e-9 degrees below the horizon).
A receiver below the ellipsoid is tested against the homothetic ellipsoid
through itself. Light travels in straight lines (no refraction, no
Shapiro bending: below 1 mm for the occultation of GNSS rays).
"""

from __future__ import annotations

from dataclasses import dataclass

import erfa
import numpy as np

from .. import _core
from ..positioning.validation import check_execution
from .events import ReceiverEvents

__all__ = [
    "Visibility",
    "visibility",
    "visible",
    "occultation",
    "elevation_screen",
    "ElevationScreen",
    "VisibleFrom",
    "WGS84_A_M",
    "WGS84_B_M",
    "RECEIVER_TOL_M",
]

#: WGS84 semi-axes and the receiver neighbourhood ignored by the occultation test, m (from the Rust kernel).
WGS84_A_M, WGS84_B_M, RECEIVER_TOL_M = _core.visibility_constants()


@dataclass(frozen=True)
class Visibility:
    """Visibility of K emission points from each receiver event (shape P).

    Attributes
    ----------
    elevation_deg : numpy.ndarray, shape P + (K,)
        Elevation above the ellipsoidal horizon, degrees (NaN for non-finite inputs).
    azimuth_deg : numpy.ndarray, shape P + (K,)
        Azimuth from north through east, degrees in [0, 360).
    clears : numpy.ndarray of bool, shape P + (K,)
        The segment emission point -> receiver clears the WGS84 ellipsoid.
    visible : numpy.ndarray of bool, shape P + (K,)
        ``clears`` and, with a mask, elevation >= mask.
    status : numpy.ndarray of int8, shape P + (K,)
        :class:`~rps_rs.positioning.status.Status`: OK, or NOT_FINITE (a NaN/inf input; not visible).
    mask_deg : float or None
        The elevation mask (None: occultation only).
    """

    elevation_deg: np.ndarray
    azimuth_deg: np.ndarray
    clears: np.ndarray
    visible: np.ndarray
    status: np.ndarray
    mask_deg: float | None


def _positions(name: str, a, lead: tuple[int, ...]) -> np.ndarray:
    """(P..., K, 3) float64 from (..., K, 3) positions, (..., K, 4) events or (..., K, 4, 2) double-double."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == len(lead) + 3 and arr.shape[-2:] == (4, 2):
        arr = arr[..., 1:, 0] + arr[..., 1:, 1]
    elif arr.ndim == len(lead) + 2 and arr.shape[-1] == 4:
        arr = arr[..., 1:]
    if not (arr.ndim == len(lead) + 2 and arr.shape[-1] == 3 and arr.shape[: len(lead)] == lead):
        raise ValueError(
            f"{name}: expected shape {lead} + (K, 3) positions, (K, 4) events or (K, 4, 2) double-double, "
            f"got {np.shape(a)}"
        )
    return arr


def _run(itrs, geodetic_rad, c2t, emission, mask_deg, chunk, threads, lead) -> Visibility:
    check_execution(chunk, threads)
    p = int(np.prod(lead, dtype=np.int64))
    k = emission.shape[-2]
    outs = (np.empty(p * k), np.empty(p * k), np.empty(p * k, bool), np.empty(p * k, bool), np.empty(p * k, np.int8))
    _core.visibility_kernel(
        np.ascontiguousarray(itrs.reshape(p, 3)),
        np.ascontiguousarray(geodetic_rad.reshape(p, 2)),
        np.ascontiguousarray(c2t.reshape(p, 9)),
        np.ascontiguousarray(emission.reshape(p * k, 3)),
        *outs,
        mask_deg=mask_deg,
        chunk=chunk,
        threads=threads,
    )
    el, az, cl, vi, st = (o.reshape(lead + (k,)) for o in outs)
    return Visibility(el, az, cl, vi, st, mask_deg)


def visibility(
    receivers: ReceiverEvents, emission, *, mask_deg: float = 0.0, chunk: int = 64, threads: int | None = None
) -> Visibility:
    """Elevation, azimuth and visibility of emission points from Earth-fixed receivers.

    Parameters
    ----------
    receivers : ReceiverEvents
        From :func:`~rps_rs.receivers.events.receiver_events`, shape P = S + T.
    emission : array_like
        Per receiver event, K emission points in the world lines' frame (GCRS axes), metres:
        shape P + (K, 3) positions, P + (K, 4) events (t, x, y, z) or P + (K, 4, 2) double-double.
    mask_deg : float, optional
        Elevation mask, degrees in [−90, 90] (default 0): visible = clears and elevation >= mask.
    chunk : int, optional
        Minimum pairs per parallel task divided by K, 1..2**31.
    threads : int or None, optional
        Thread-pool size 1..256 (None: the global pool). Results depend on neither.

    Returns
    -------
    Visibility
        Arrays of shape P + (K,).

    Raises
    ------
    ValueError
        For a wrong shape, a mask outside [−90, 90] or bad chunk/threads.
    TypeError
        If ``receivers`` is not a ReceiverEvents.
    """
    _check_receivers(receivers)
    m = _mask(mask_deg)
    em = _positions("emission", emission, receivers.shape)
    return _run(*_receiver_arrays(receivers), em, m, chunk, threads, receivers.shape)


def _check_receivers(receivers) -> None:
    if not isinstance(receivers, ReceiverEvents):
        raise TypeError(
            f"receivers: expected a ReceiverEvents (rps_rs.receiver_events), got {type(receivers).__name__}"
        )


def _mask(mask_deg) -> float:
    m = float(mask_deg)
    if not (np.isfinite(m) and -90.0 <= m <= 90.0):
        raise ValueError(f"mask_deg: {mask_deg!r} is outside [-90, 90] degrees")
    return m


def _receiver_arrays(receivers: ReceiverEvents) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ITRS positions, geodetic (latitude, longitude) in radians and C2T matrices, broadcast to shape P = S + T."""
    lead = receivers.shape
    s, t = receivers.sites, receivers.c2t
    sshape, tshape = s.shape, t.shape[:-2]
    geo = np.deg2rad(np.stack([s.latitude_deg, s.longitude_deg], axis=-1))
    # broadcast sites over instants and instants over sites: S + T
    itrs = np.broadcast_to(s.itrs_m.reshape(sshape + (1,) * len(tshape) + (3,)), lead + (3,))
    geo = np.broadcast_to(geo.reshape(sshape + (1,) * len(tshape) + (2,)), lead + (2,))
    return itrs, geo, np.broadcast_to(t, lead + (3, 3))


def occultation(users, emission, *, c2t=None, chunk: int = 64, threads: int | None = None) -> Visibility:
    """Earth occultation only, for users anywhere (off the Earth): visible = the segment clears.

    Parameters
    ----------
    users : array_like, shape (P, 3) or (P, 4)
        User positions (or events (t, x, y, z)) in the world lines' frame (GCRS axes), metres.
    emission : array_like
        Shape (P, K, 3), (P, K, 4) or (P, K, 4, 2): K emission points per user, metres.
    c2t : array_like, optional
        (3, 3) or (P, 3, 3) celestial-to-terrestrial matrices orienting the WGS84 ellipsoid;
        default the identity (ellipsoid axis along the frame's z; the true pole is within
        ~0.2 degrees of it for 2000-2030, moving the surface by < 100 m).
    chunk, threads : optional
        As in :func:`visibility`.

    Returns
    -------
    Visibility
        ``mask_deg`` None; elevation and azimuth relative to the geodetic horizon of each user.

    Raises
    ------
    ValueError
        For wrong shapes or bad chunk/threads.
    """
    u = np.asarray(users, dtype=np.float64)
    if u.ndim != 2 or u.shape[1] not in (3, 4):
        raise ValueError(f"users: expected shape (P, 3) or (P, 4), got {u.shape}")
    u = u[:, -3:]
    lead = (u.shape[0],)
    em = _positions("emission", emission, lead)
    mats = np.eye(3) if c2t is None else np.asarray(c2t, dtype=np.float64)
    if mats.shape not in ((3, 3), (lead[0], 3, 3)):
        raise ValueError(f"c2t: expected shape (3, 3) or ({lead[0]}, 3, 3), got {mats.shape}")
    mats = np.broadcast_to(mats, lead + (3, 3))
    itrs = np.einsum("pij,pj->pi", mats, u)
    with np.errstate(invalid="ignore"):
        finite = np.isfinite(itrs).all(axis=1)
        geo = np.full(lead + (2,), np.nan)
        if finite.any():
            lon, lat, _ = erfa.gc2gd(1, itrs[finite])
            geo[finite] = np.stack([lat, lon], axis=-1)
    return _run(itrs, geo, mats, em, None, chunk, threads, lead)


#: Margin of :func:`elevation_screen`, degrees.
SCREEN_MARGIN_DEG = 1.0


def elevation_screen(
    receivers: ReceiverEvents, mask_deg: float, margin_deg: float = SCREEN_MARGIN_DEG
) -> ElevationScreen:
    """A ``candidates_of`` for :func:`~rps_rs.positioning.in_view.position_in_view`.

    Marks the satellites whose approximate position has elevation >= ``mask_deg -
    margin_deg`` (occultation ignored, NaN marked). Every satellite that
    ``visibility(receivers, emission, mask_deg=mask_deg).visible`` finds in view is
    marked: the approximate positions (proper time tau = t) are within the light time's
    motion of the emission points, < 1 km at >= 19 000 km from a receiver on the Earth
    for GNSS, i.e. < 0.004 degrees of elevation, 250 times below the 1 degree margin.
    """
    return ElevationScreen(receivers, float(mask_deg) - float(margin_deg))


@dataclass(frozen=True)
class ElevationScreen:
    """The pre-screen of :func:`elevation_screen`: ``screen(approx) -> (P, K) bool`` from (P, K, 4)
    approximate points; the one-pass all-in-view kernel reads ``receivers`` and ``min_deg`` instead."""

    receivers: ReceiverEvents
    min_deg: float

    def __call__(self, approx: np.ndarray) -> np.ndarray:
        a = np.asarray(approx)
        lead = self.receivers.shape
        em = _kernel_points("approx", a.reshape(lead + a.shape[-2:]), lead)
        out = np.empty(em.shape[0], dtype=bool)
        _core.elevation_screen_kernel(_receiver_rows(self.receivers), em, out, self.min_deg)
        return out.reshape(a.shape[:-1])


@dataclass(frozen=True)
class VisibleFrom:
    """A ``visible_of`` for :func:`~rps_rs.positioning.in_view.position_in_view`: ``visible(receivers,
    emission, mask_deg=mask_deg)``. The rule ``all-in-view`` reads ``receivers`` and ``mask_deg`` and runs
    its one-pass kernel (the same results as calling it)."""

    receivers: ReceiverEvents
    mask_deg: float
    #: Thread-pool size of a call (None: the global pool); no result depends on it.
    threads: int | None = None

    def __post_init__(self) -> None:
        # visible()'s check, up front: the one-pass kernel reads mask_deg without calling visible()
        object.__setattr__(self, "mask_deg", _mask(self.mask_deg))

    def __call__(self, emission) -> np.ndarray:
        return visible(self.receivers, emission, mask_deg=self.mask_deg, threads=self.threads)

    def kernel_rows(self) -> np.ndarray:
        """The receivers as the kernels read them: (P, 14) rows (ITRS position, latitude, longitude, C2T)."""
        return _receiver_rows(self.receivers)


def _receiver_rows(receivers: ReceiverEvents) -> np.ndarray:
    """One row of 14 per receiver, (P, 14): ITRS position, geodetic latitude and longitude (rad), C2T."""
    p = int(np.prod(receivers.shape, dtype=np.int64))
    parts = _receiver_arrays(receivers)
    return np.ascontiguousarray(np.concatenate([a.reshape(p, w) for a, w in zip(parts, (3, 2, 9))], axis=1))


def _kernel_points(name: str, a, lead: tuple[int, ...]) -> np.ndarray:
    """``_positions`` as the (P * K, 3) or (P * K, 4) C-contiguous rows the kernels read (events uncopied)."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == len(lead) + 2 and arr.shape[-1] == 4 and arr.shape[: len(lead)] == lead and arr.flags.c_contiguous:
        return arr.reshape(-1, 4)
    return np.ascontiguousarray(_positions(name, arr, lead).reshape(-1, 3))


def visible(
    receivers: ReceiverEvents, emission, *, mask_deg: float = 0.0, chunk: int = 64, threads: int | None = None
) -> np.ndarray:
    """``visibility(receivers, emission, mask_deg=mask_deg).visible`` alone, the same bools, faster.

    The elevation is compared through its sine (up / distance) except within 1e-7 degrees of the
    mask, for masks beyond +-89.99 degrees and for points at the receiver or at float64's extremes,
    where it is taken by atan2 exactly as :func:`visibility` does; the occultation is tested only
    above the mask; no angles are returned. Parameters, shapes and errors as
    :func:`visibility`; the result has shape P + (K,).
    """
    _check_receivers(receivers)
    m = _mask(mask_deg)
    check_execution(chunk, threads)
    lead = receivers.shape
    em = _kernel_points("emission", emission, lead)
    k = np.shape(emission)[len(lead)]
    out = np.empty(em.shape[0], dtype=bool)
    _core.visible_kernel(_receiver_rows(receivers), em, out, m, chunk=chunk, threads=threads)
    return out.reshape(lead + (k,))
