"""``rps-rs sweep-summary``: percentiles of Δ_d and |J| of a sweep store against its axes."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "sweep-summary",
        help="percentiles of Delta_d and abs(J) of a sweep store against its axes (CSV and figures)",
        description="Reads a complete STORE.zarr made by `rps-rs sweep`. Writes into DIR: maps.csv (one row per "
        "map: its coordinates, the 5/25/50/75/95th percentiles over its pixels of Delta_d in km and of abs(J), and "
        "the pixels without a value) and, for every axis with more than one value, <axis>.csv and <axis>.png "
        "(the same percentiles at each value of that axis, the other axes pooled).",
    )
    p.add_argument("store", metavar="STORE.zarr", help="a complete sweep store")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if missing)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ...sweep.summary import sweep_summary

    written = sweep_summary(args.store, args.out)
    print(f"{args.out}: {len(written)} files written ({', '.join(p.name for p in written)})")
    return 0
