"""``rps-rs sweep``: a grid of U-error maps on Dask distributed into one Zarr store."""

from __future__ import annotations

import sys

from ..progress import with_progress


def register(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="a grid of U-error maps (epochs x times x radii or surfaces x cases ...) on Dask into a Zarr store",
        description="Reads the grid from CONFIG.toml (keys: epochs, t_hours, radius_km or surfaces, cases, "
        "satellites, constellations, select, mask_deg, nside, direction, cutoff_km; see README.md) and computes "
        "every map exactly as `rps-rs map` does, on a Dask LocalCluster of worker processes (--workers, default "
        "the cores; 0: no Dask, this process) or on a running scheduler (--scheduler). Writes STORE.zarr: one "
        "xarray Dataset, dimensions epoch, t_hours, radius_km (or height_m), case (constellation, select when "
        "swept), pixel (RING); variables delta_d_m, delta_t_m (m), jacobian, tetra_volume, status (n_visible, "
        "chosen for in-view maps); one chunk per map. A rerun with the same config skips every map written "
        "whole and verified, so an interrupted sweep resumes; a store from another config is refused unless "
        "--overwrite.",
    )
    p.add_argument("config", metavar="CONFIG.toml", help="the sweep grid (TOML)")
    p.add_argument("--out", required=True, metavar="STORE.zarr", help="the Zarr store (created, or resumed)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="a running Dask scheduler (`dask scheduler`, with `dask worker` processes); default: a LocalCluster",
    )
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="LocalCluster worker processes (default the cores; 0: every map in this process, no Dask)",
    )
    p.add_argument(
        "--connect-timeout-s",
        type=float,
        default=10.0,
        help="seconds to wait for --scheduler before giving up (default 10)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace a store made from another config")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from ...sweep.config import load_config
    from ...sweep.runner import run_sweep

    config = load_config(args.config)
    if not (args.connect_timeout_s > 0):
        raise ValueError(f"--connect-timeout-s {args.connect_timeout_s!r}: expected a positive number of seconds")

    def dashboard(link: str) -> None:
        print(f"Dask dashboard: {link}", file=sys.stderr, flush=True)

    try:
        result = with_progress(
            "maps",
            None,
            lambda on: run_sweep(
                config,
                args.out,
                scheduler=args.scheduler,
                workers=args.workers,
                overwrite=args.overwrite,
                connect_timeout_s=args.connect_timeout_s,
                on_progress=on,
                on_dashboard=dashboard,
            ),
            quiet=args.no_progress,
        )
    except KeyboardInterrupt:
        print(
            f"rps-rs sweep: interrupted; {args.out} keeps every map written whole; rerun the same command to "
            f"complete it",
            file=sys.stderr,
        )
        return 130
    print(
        f"{result.path}: {result.n_maps} maps, {result.n_computed} computed, {result.n_skipped} already complete "
        f"(skipped); {result.wall_s:.1f} s"
    )
    return 0
