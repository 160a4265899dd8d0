"""``rps-rs info``: versions and build of this installation."""

from __future__ import annotations

import json


def register(sub) -> None:
    p = sub.add_parser(
        "info",
        help="versions and build of this installation",
        description="Print the versions of rps_rs, numpy and healpy, the Rust build profile, "
        "whether it was compiled for FMA (rust_fma), the CPU features the kernels detect and use "
        "at run time (cpu_fma, cpu_avx2, cpu_avx512f), the SIMD lanes XT and TX use (simd_lanes) "
        "and the thread count. Reads nothing, writes only to stdout.",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=run)


def run(args) -> int:
    from ...info import collect_info

    info = collect_info()
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    from rich.console import Console
    from rich.table import Table

    table = Table(title="rps-rs", show_header=False)
    for key, value in info.items():
        table.add_row(key, str(value))
    Console().print(table)
    return 0
