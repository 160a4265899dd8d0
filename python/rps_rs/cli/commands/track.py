"""``rps-rs track``: one Earth-fixed receiver positioned over a span with the satellites in view."""

from __future__ import annotations

import json

from .light_args import add_light, light_from
from .metric_args import add_metric, choice


def register(sub) -> None:
    p = sub.add_parser(
        "track",
        help="position an Earth-fixed receiver over a span with the satellites in view (files into --out DIR)",
        description="A WGS84 receiver (--lat, --lon degrees, --height-m ellipsoidal metres) fixed to the rotating "
        "Earth (IAU 2006/2000A, UT1-UTC and polar motion from the IERS table of astropy-iers-data) at the UTC "
        "epochs --start + k --step-s within --hours. At each epoch the satellites of --constellations above "
        "--mask-deg (and not hidden by the WGS84 ellipsoid) are in view; --select picks the four it uses "
        "(fixed: --satellites; max-j: largest abs(J), J = det d tau/d x; min-dd: smallest Delta_d; "
        "min-gdop: smallest GDOP) or "
        "all-in-view (least squares on every visible satellite). Emission coordinates come from XT on one set "
        "of world lines and the location from the other (--direction paper: XT nominal, location perturbed). "
        "Writes into DIR: track.csv (utc, t_s seconds after --start in TT, n_visible, satellites used, j, gdop, "
        "delta_d_m and delta_t_m in metres, status code), track.png and summary.json (statistics, wall_s in s).",
    )
    p.add_argument("--lat", type=float, required=True, help="WGS84 geodetic latitude, degrees in [-90, 90]")
    p.add_argument("--lon", type=float, required=True, help="longitude, degrees (east positive)")
    p.add_argument("--height-m", type=float, default=0.0, help="ellipsoidal height, m, >= -1000 (default 0)")
    p.add_argument("--start", required=True, help="first epoch, ISO 8601 UTC, e.g. 2024-03-20T00:00:00Z")
    p.add_argument("--hours", type=float, required=True, help="span, hours (0 < H <= 240)")
    p.add_argument("--step-s", type=float, required=True, help="epoch spacing, s (0 < S <= 86400)")
    p.add_argument(
        "--constellations",
        default="galileo-fs,gps-sps",
        help="candidate constellations, comma-separated: galileo, gps, galileo-fs, gps-sps, walker:I/T/P/F/A_KM "
        "(default galileo-fs,gps-sps)",
    )
    p.add_argument("--select", default="max-j", help="fixed, max-j, min-dd, min-gdop or all-in-view (default max-j)")
    p.add_argument("--satellites", default=None, help="with --select fixed: four satellites, e.g. gps-sps:A1,...")
    p.add_argument(
        "--case", default="all", help="perturbation case: nominal, earth, moon, sun, moon+sun, j2, all (default all)"
    )
    add_metric(p)
    p.add_argument("--mask-deg", type=float, default=10.0, help="elevation mask, degrees in [0, 90) (default 10)")
    p.add_argument("--direction", default="paper", help="paper (XT nominal, TX perturbed) or receiver (the reverse)")
    add_light(p, "the default; shapiro with --select fixed, max-j or min-gdop")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print summary.json to stdout when done")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if missing)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ...receivers.track import receiver_track
    from ..progress import with_progress

    call = dict(
        latitude_deg=args.lat,
        longitude_deg=args.lon,
        height_m=args.height_m,
        start=args.start,
        hours=args.hours,
        step_s=args.step_s,
        constellations=args.constellations,
        select=args.select,
        case=args.case,
        out_dir=args.out,
        mask_deg=args.mask_deg,
        direction=args.direction,
        satellites=args.satellites,
        light=light_from(args),
        **choice(args).kwargs(),
    )
    run_ = with_progress(
        "positioning epochs", None, lambda on: receiver_track(**call, on_progress=on), quiet=args.no_progress
    )
    s = run_.summary
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        state = "already complete, skipped" if run_.skipped else "written"
        dd = (s["delta_d_m_min"], s["delta_d_m_median"], s["delta_d_m_max"])
        shown = " / ".join("none" if v is None else f"{v:.6g}" for v in dd)
        print(
            f"{run_.out_dir}: {state}; {s['n_epochs']} epochs, Delta_d min/median/max = {shown} m; "
            f"in view {s['n_visible_min']}..{s['n_visible_max']}; {s['wall_s']:.2f} s"
        )
    return 0
