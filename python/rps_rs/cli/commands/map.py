"""``rps-rs map``: one U-error map of users on a HEALPix sphere."""

from __future__ import annotations

import json

from ..progress import with_progress
from .light_args import add_light, light_from
from .metric_args import add_metric, choice


def register(sub) -> None:
    p = sub.add_parser(
        "map",
        help="U-error map of users on a HEALPix sphere (files into --out DIR)",
        description="Users at the HEALPix pixel centres (RING) of a sphere of radius --radius-km around the "
        "geocentre, at coordinate time --t-hours after the epoch. Their emission coordinates come from XT on "
        "one set of world lines and their location from TX on the other (--direction paper: XT nominal, TX "
        "perturbed; receiver: the reverse). Reads the DE421 kernel shipped with skyfield-data. Writes into DIR: "
        "delta_d_m.npy (float64, metres, RING order), delta_t_m.npy (t' - t, metres of light travel), "
        "jacobian.npy (J = det d tau/d x, dimensionless), tetra_volume.npy (V_T of the user-satellite unit "
        "vectors), status.npy (per-user status codes, docs/errors.md), delta_d_km.fits (healpy map, km), "
        "map.png (Mollweide, grey above --cutoff-km) and summary.json (statistics in km, counts, wall times "
        "in s). A rerun with the same parameters skips a complete, intact map.",
    )
    p.add_argument(
        "--satellites",
        default=None,
        help="four distinct satellites: Galileo preset numbers 1..27 (e.g. 2,5,20,23) or names such as "
        "gps-sps:A1 (with --select fixed, the default; the other rules choose among --constellations)",
    )
    p.add_argument("--t-hours", type=float, required=True, help="user coordinate time after the epoch, hours")
    p.add_argument(
        "--epoch",
        default=None,
        metavar="ISO_UTC",
        help="UTC epoch of the world lines' t = 0 (tau = 0), e.g. 2024-03-20T00:00:00 (default the preset's "
        "2018-12-13T17:00:00); the Moon and Sun are taken from DE421 at this epoch",
    )
    p.add_argument("--radius-km", type=float, default=None, help="radius of the users' sphere, km")
    p.add_argument(
        "--surface",
        choices=["wgs84"],
        default=None,
        help="users on the WGS84 ellipsoid at --height-m instead of a sphere: pixel centres read as geodetic "
        "latitude and longitude, fixed to the rotating Earth at the UTC instant epoch + --t-hours; writes "
        "n_visible.npy and chosen.npy too",
    )
    p.add_argument("--height-m", type=float, default=0.0, help="with --surface: ellipsoidal height, m (default 0)")
    p.add_argument(
        "--constellations",
        default=None,
        help="candidate constellations for --select max-j|min-dd|min-gdop|all-in-view, comma-separated: "
        "galileo, gps, galileo-fs, gps-sps, walker:I/T/P/F/A_KM",
    )
    p.add_argument(
        "--select",
        default=None,
        help="fixed (the four --satellites, default), max-j, min-dd, min-gdop or all-in-view",
    )
    p.add_argument("--mask-deg", type=float, default=10.0, help="with --surface: elevation mask, degrees (default 10)")
    p.add_argument(
        "--visibility",
        action="store_true",
        help="sphere users: satellites hidden by the Earth are not in view (default: every satellite is, as "
        "in the paper)",
    )
    p.add_argument("--nside", type=int, default=16, help="HEALPix Nside, a power of two (default 16: 3072 users)")
    p.add_argument(
        "--case",
        default="all",
        help="perturbation case of the perturbed world lines: nominal, earth, "
        "moon, sun, moon+sun, j2, all (default all; nominal gives the XT->TX round-trip error)",
    )
    add_metric(p)
    p.add_argument("--direction", default="paper", help="paper (XT nominal, TX perturbed) or receiver (the reverse)")
    p.add_argument("--cutoff-km", type=float, default=50.0, help="grey pixels above this Delta_d, km (default 50)")
    p.add_argument(
        "--rtol",
        type=float,
        default=None,
        help="relative tolerance of the orbit integration (default: the orbits module's, <= 1e-10 m error)",
    )
    p.add_argument(
        "--prograde",
        action="store_true",
        help="prograde constellation (a = a0 + Omega gamma tau) instead of the preset's literal retrograde formulas",
    )
    p.add_argument(
        "--quantity",
        default="u-error",
        help="u-error (default: XT and TX on the two sets of world lines) or s-error (Delta_d of a receiver that "
        "locates itself with Minkowski light from emission coordinates made with Shapiro light, both on the "
        "case's world lines; the same files, summary.json adds quantity, light and shapiro_bodies)",
    )
    add_light(p, "the default for the U-error; the S-error requires shapiro, its default")
    p.add_argument("--pdf", action="store_true", help="also write map.pdf")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print summary.json to stdout when done")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if missing)")
    p.set_defaults(func=run)


def _in_view(args) -> bool:
    return bool(args.surface or args.constellations or args.select or args.visibility)


def _light(args):
    """(quantity, Light) from the flags, validated before any work."""
    from ...maps.pipeline import validate_quantity
    from ...positioning.light import Light

    light = light_from(args, shapiro_implied=args.quantity == "s-error")
    quantity, light = validate_quantity(args.quantity, light)
    return quantity, Light(light.model, args.shapiro_bodies)


def _run_in_view(args) -> int:
    from ...maps.in_view import in_view_map

    quantity, light = _light(args)
    if quantity != "u-error" or not light.is_minkowski:
        raise ValueError(
            "--quantity s-error and --light shapiro are not available with --surface, --select, "
            "--constellations or --visibility yet; use a sphere map with --satellites"
        )

    select = args.select or "fixed"
    if args.surface is None and args.radius_km is None:
        raise ValueError("--radius-km is required unless --surface is given")
    if args.surface is not None and args.radius_km is not None:
        raise ValueError("--radius-km and --surface exclude each other")
    if select != "fixed" and args.satellites is not None:
        raise ValueError(f"--satellites is only used with --select fixed, not with --select {select}")
    if select != "fixed" and args.constellations is None:
        raise ValueError(f"--select {select} needs --constellations, e.g. galileo-fs,gps-sps")
    call = dict(
        surface=args.surface,
        height_m=args.height_m,
        radius_km=args.radius_km,
        mask_deg=args.mask_deg,
        visibility_on=args.visibility,
        satellites=args.satellites,
        pdf=args.pdf,
        epoch=_epoch(args),
        **choice(args).kwargs(),
    )
    positional = (
        args.nside,
        args.t_hours,
        args.constellations,
        select,
        args.case,
        args.direction,
        args.cutoff_km,
        args.out,
    )
    run_ = with_progress(
        "positioning users",
        12 * args.nside**2,
        lambda on: in_view_map(*positional, on_chunk=on, **call),
        quiet=args.no_progress,
    )
    return _report(args, run_)


def _epoch(args) -> str:
    """``--epoch`` checked before any work (ISO UTC inside the ephemeris), or the preset's."""
    from ...worldlines.ephemeris import PRESET_EPOCH_UTC, validate_epoch

    return PRESET_EPOCH_UTC if args.epoch is None else validate_epoch(args.epoch)


def _report(args, run_) -> int:
    s = run_.summary
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        state = "already complete, skipped" if run_.skipped else "written"
        stats = (s["delta_d_km_min"], s["delta_d_km_median"], s["delta_d_km_max"])
        shown = " / ".join("none" if v is None else f"{v:.6g}" for v in stats)
        print(
            f"{run_.out_dir}: {state}; Delta_d min/median/max = {shown} km; failed {s['n_failed']}, "
            f"other root admissible {s['n_other_root_admissible']}, no real solution {s['n_no_real_solution']}; "
            f"positioning {s['wall_s']:.3f} s, world lines {s['worldlines_wall_s']:.3f} s"
        )
    return 0


def run(args) -> int:
    if _in_view(args):
        return _run_in_view(args)
    if args.satellites is None:
        raise ValueError("--satellites is required (four Galileo numbers, e.g. 2,5,20,23)")
    if args.radius_km is None:
        raise ValueError("--radius-km is required unless --surface is given")
    from ...maps import pipeline as maps
    from ...maps.solvers import MAP_STATUS_CODES, RealSolvers
    from ...worldlines.ephemeris import PRESET_EPOCH_UTC
    from ...worldlines.orbits import DEFAULT_RTOL

    satellites = maps.parse_satellites(args.satellites)
    epoch = _epoch(args)
    quantity, light = _light(args)
    rtol = DEFAULT_RTOL if args.rtol is None else args.rtol
    solvers = RealSolvers(epoch=epoch, rtol=rtol, prograde=args.prograde, metric=choice(args))
    solvers = solvers.covering(args.t_hours, maps.validate_case(args.case))  # the span follows the request
    solvers.validate_t_hours(args.t_hours, args.case)  # before any work
    kwargs = dict(
        build_worldlines=solvers.build_worldlines,
        codes=MAP_STATUS_CODES,
        pdf=args.pdf,
        chunk_size=maps.CHUNK_USERS,
        solver_tag=solvers.tag(),
        epoch=None if epoch == PRESET_EPOCH_UTC else epoch,
        quantity=quantity,
        light=light,
    )
    positional = (
        args.nside,
        args.radius_km,
        args.t_hours,
        satellites,
        args.case,
        args.direction,
        args.cutoff_km,
        args.out,
        solvers.compute,
    )
    run_ = with_progress(
        "positioning users",
        12 * args.nside**2,
        lambda on: maps.uerror_map(*positional, on_chunk=on, **kwargs),
        quiet=args.no_progress,
    )
    return _report(args, run_)
