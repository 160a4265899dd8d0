"""``rps-rs orbit``: integrate one perturbed satellite and report R(tau)."""

from __future__ import annotations

import json

from .metric_args import add_metric, choice


def register(sub) -> None:
    p = sub.add_parser(
        "orbit",
        help="integrate one perturbed satellite world line and report R_max - R_min",
        description="Integrate the geodesic of one satellite in the paper's metric or (--metric gcrs) the GCRS metric "
        "(Earth monopole plus the "
        "chosen perturbations) for a number of nominal periods, starting on its nominal circular world line at "
        "the epoch, with the Moon and Sun from DE421 (or --spk). Prints the geocentric radius extrema (metres), "
        "where they occur (proper time, seconds), u0 - gamma, the constraint g(u,u)+1, step counts and, with "
        "the Moon on, the propagated Moon's largest distance from the kernel's over the span (metres). "
        "Reads the SPK kernel; writes only stdout and the --plot file.",
    )
    p.add_argument("--satellite", type=int, default=1, help="satellite number (galileo 1..27, gps 1..24); default 1")
    p.add_argument("--constellation", choices=["galileo", "gps"], default="galileo")
    p.add_argument("--case", default="all", help="earth|moon|sun|moon+sun|j2|all (default all)")
    add_metric(p)
    p.add_argument(
        "--integrator",
        default="direct",
        metavar="direct|encke",
        help="direct: the full state in double-double (default); encke: with --metric paper, the deviation from "
        "the nominal circle with float64 stages and a double-double state, same accuracy budget, ~5x faster "
        "(--json then says integrator)",
    )
    p.add_argument("--radius-km", type=float, default=None, help="replace the orbit radius (km)")
    p.add_argument("--periods", type=float, default=2.0, help="nominal proper-time periods (default 2)")
    p.add_argument("--epoch", default=None, help="ISO UTC epoch (default the preset's 2018-12-13T17:00:00)")
    p.add_argument("--rtol", type=float, default=None, help="relative tolerance, 1e-28..1e-12")
    p.add_argument("--spk", default=None, help="SPK kernel file (default: de421.bsp from skyfield-data)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", default=None, metavar="FILE", help="write the R(tau) figure (.png or .pdf)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ...worldlines.ephemeris import PRESET_EPOCH_UTC
    from ...worldlines.orbits import CONSTRAINT_NOTE, DEFAULT_RTOL, GCRS_CONSTRAINT_NOTE, integrate_orbits

    epoch = args.epoch or PRESET_EPOCH_UTC
    rtol = DEFAULT_RTOL if args.rtol is None else args.rtol
    if args.plot is not None and not args.plot.lower().endswith((".png", ".pdf")):
        raise ValueError(f"--plot {args.plot!r}: valid file names end in .png or .pdf")
    radius_m = None if args.radius_km is None else args.radius_km * 1000.0
    metric = choice(args)
    res = integrate_orbits(
        [args.satellite],
        case=args.case,
        constellation=args.constellation,
        epoch=epoch,
        periods=args.periods,
        rtol=rtol,
        radius_m=radius_m,
        spk=args.spk,
        **metric.kwargs(),
        integrator=args.integrator,
    )
    note = CONSTRAINT_NOTE if args.metric == "paper" else GCRS_CONSTRAINT_NOTE
    out = res.summary(0)
    out.update(
        {
            "constellation": args.constellation,
            "zonal": args.zonal,
            "epoch_utc": epoch,
            "periods": args.periods,
            "rtol": rtol,
            "wall_s": res.wall_s,
            "bodies_wall_s": res.core.bodies_wall_s,
            "constraint_note": note,
        }
    )
    if metric.bodies:
        out["bodies"] = list(metric.bodies)
    if args.integrator != "direct":
        # only when chosen: the default output keeps the keys it always had
        out["integrator"] = args.integrator
    if "moon" in res.core.body_names:
        # propagated geocentric Moon against the kernel over the span (after the timing)
        out["moon_vs_ephemeris_max_m"] = res.moon_vs_de421(n=49)["max_diff_m"]
    if args.plot:
        from ...paper.radial_figures import plot_radius

        plot_radius(res, args.plot)
        out["plot"] = args.plot
    if args.json:
        print(json.dumps(out))
        return 0
    from rich.console import Console
    from rich.table import Table

    title = f"rps-rs orbit: {out['satellite']}, case {out['case']}, metric {out['metric']}"
    table = Table(title=title, show_header=False)
    for key in (
        "r_max_m_str",
        "r_min_m_str",
        "r_max_minus_r_min_m_str",
        "tau_r_max_s",
        "tau_r_min_s",
        "tau_end_s",
        "u0_minus_gamma_str",
        "max_abs_constraint",
        "steps",
        "rejected_steps",
        "wall_s",
        "moon_vs_ephemeris_max_m",
    ):
        if key in out:
            table.add_row(key.removesuffix("_str"), str(out[key]))
    console = Console()
    console.print(table)
    console.print(f"note: {note}")
    return 0
