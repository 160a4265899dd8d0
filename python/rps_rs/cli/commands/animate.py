"""``rps-rs animate``: Mollweide frames of a sweep store over one axis, as GIF or MP4."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "animate",
        help="animate one variable of a sweep store over one axis (GIF, or MP4 with ffmpeg)",
        description="Reads a complete STORE.zarr made by `rps-rs sweep` and writes one Mollweide frame per value "
        "of the --over axis, with one colour scale fixed over all frames, grey above the config's cutoff_km (for "
        "delta_d_m) and where there is no value, and the frame's parameters in its title. --select fixes every "
        "other axis that has more than one value: --select AXIS=VALUE, once per axis (e.g. --select case=all "
        "--select radius_km=15000); it picks store coordinates, unlike `rps-rs map --select`, which is a "
        "selection rule. GIF is written through Pillow; MP4 needs ffmpeg on PATH.",
    )
    p.add_argument("store", metavar="STORE.zarr", help="a complete sweep store")
    p.add_argument("--var", default="delta_d_m", help="delta_d_m (default, shown in km), delta_t_m, jacobian, "
                   "tetra_volume, status or n_visible")  # fmt: skip
    p.add_argument(
        "--over",
        default="t",
        help="the axis of the frames: t (t_hours, default), epoch, radius_km (r), height_m (h), case, "
        "constellation or select",
    )
    p.add_argument(
        "--select",
        action="append",
        default=[],
        metavar="AXIS=VALUE",
        help="the value of another axis (repeat once per axis with several values)",
    )
    p.add_argument("--fps", type=float, default=2.0, help="frames per second (default 2)")
    p.add_argument("--out", required=True, metavar="FILE.gif|FILE.mp4", help="the animation")
    p.set_defaults(func=run)


def run(args) -> int:
    from ...sweep.animate import animate

    path = animate(args.store, args.var, args.over, args.out, select=args.select, fps=args.fps)
    print(f"{path}: written")
    return 0
