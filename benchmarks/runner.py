"""``python -m benchmarks [--quick] [--only NAME]``: every pairing of every benchmark module, one table.

Modules are found by name (``benchmarks/bench_*.py``), so a new one is run
without touching this file. Each module's ``pairings(quick)`` times ours and
the peer alternated in this one process and returns rows for
:mod:`benchmarks.table`; a module without ``pairings`` or whose imports are
missing (e.g. heyoka for the orbit pairing) is listed as not run, with why.
The header gives the commit, the CPU model and the SIMD features the
kernels dispatch on.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import subprocess
import sys
import time

from .table import markdown
from .timing import cpu_model

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def module_names() -> list[str]:
    """The benchmark modules of this package, by name."""
    here = os.path.dirname(os.path.abspath(__file__))
    return sorted(m.name for m in pkgutil.iter_modules([here]) if m.name.startswith("bench_"))


def commit() -> str:
    """Short commit of the repository, "+dirty" when the work tree differs from it."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT, capture_output=True)
    except OSError:
        return "unknown"
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "") if head.returncode == 0 else "unknown"


def header() -> dict[str, str]:
    from rps_rs import _core

    features = ", ".join(k for k, on in sorted(_core.cpu_features().items()) if on) or "none"
    simd = os.environ.get("RPS_RS_SIMD", "")
    return {
        "commit": commit(),
        "CPU": f"{cpu_model()} ({os.cpu_count()} logical CPUs, load {os.getloadavg()[0]:.1f})",
        "SIMD features (run time)": features
        + f"; XT/TX lanes: {_core.simd_lanes()}"
        + (f"; RPS_RS_SIMD={simd}" if simd else ""),
        "threads (rayon)": str(_core.rayon_threads()),
        "date (UTC)": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
    }


def run_module(name: str, quick: bool) -> list[dict]:
    """The module's rows, or one note row saying why it did not run."""
    try:
        mod = importlib.import_module(f"benchmarks.{name}")
    except ImportError as e:
        return [{"quantity": name, "note": f"not importable ({e})"}]
    if not hasattr(mod, "pairings"):
        return [{"quantity": name, "note": "has no pairings(); run it alone: python benchmarks/" + name + ".py"}]
    try:
        return list(mod.pairings(quick=quick))
    except Exception as e:  # a benchmark's failure is reported, the others still run
        return [{"quantity": name, "note": f"failed: {type(e).__name__}: {e}"}]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes and few repeats: a smoke run")
    ap.add_argument("--only", action="append", default=None, help="only this module (repeatable): bench_positioning")
    args = ap.parse_args(argv)
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    rows: list[dict] = []
    for name in module_names():
        if args.only and name not in args.only:
            continue
        print(f"running {name} ...", file=sys.stderr, flush=True)
        rows += run_module(name, args.quick)
    print(markdown(rows, header()))
    return 0
