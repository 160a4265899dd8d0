"""Flags shared by ``rps-rs orbit``, ``map`` and ``track``: the metric of the perturbed world lines."""

from __future__ import annotations


def add_metric(p) -> None:
    """``--metric``, ``--zonal`` and ``--bodies`` (validated by :func:`choice` before any work)."""
    p.add_argument(
        "--metric",
        default="paper",
        metavar="paper|gcrs",
        help="paper: the paper's g = eta + phi delta (default); gcrs: the GCRS metric of IAU 2000 B1.3 "
        "(Earth monopole + J2, exact tidal potential of the case's bodies, Earth spin), geocentric coordinates",
    )
    p.add_argument(
        "--zonal",
        type=int,
        default=2,
        metavar="N",
        help="with --metric gcrs: add the EGM2008 zonal harmonics J3..JN (N in 2..6; default 2: none) to the Earth",
    )
    p.add_argument(
        "--bodies",
        default=None,
        metavar="LIST",
        help="bodies added to the case's, comma-separated: moon, sun, venus, mars, jupiter (from the SPK "
        "kernel, always moving; venus, mars, jupiter with --metric gcrs only, as exact tidal potentials)",
    )


def choice(args):
    """The validated :class:`~rps_rs.worldlines.metric.MetricChoice` of the flags (ValueError if bad)."""
    from ...worldlines.metric import metric_choice

    return metric_choice(args.metric, args.zonal, args.bodies)
