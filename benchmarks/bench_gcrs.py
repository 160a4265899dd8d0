#!/usr/bin/env python
"""Benchmark of the GCRS metric's orbit cost against the paper metric's (issue 12, "Performance").

Not a test. Galileo satellite 1, case all, two periods, the default rtol: the whole Rust call
(bodies, satellite with dense output, radius extrema; the ephemeris read excluded) with
``metric="gcrs"`` and with ``metric="paper"``, timed alternately in one process (best of
--repeats), and the cost ratio gcrs / paper (target <= 2). Also the right-hand-side evaluations of
each (the integrator's step counts are the metric's, not the machine's).

Usage (repository root, the extension built):
    python benchmarks/bench_gcrs.py [--repeats 15] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

from rps_rs import _core
from rps_rs.worldlines.ephemeris import PRESET_EPOCH_UTC, geocentric_states
from rps_rs.worldlines.orbits import DEFAULT_RTOL

CASE = "all"
TARGET = 2.0


def _call(terms, metric: str):
    t0 = time.perf_counter()
    core = _core.orbit_integrate(terms, CASE, 2.0, DEFAULT_RTOL, satellites=[1], metric=metric)
    return time.perf_counter() - t0, core


def measure(repeats: int) -> dict:
    """Best wall times (s) of both metrics, alternated, and their right-hand-side counts."""
    terms = geocentric_states(PRESET_EPOCH_UTC).terms_km
    for metric in ("paper", "gcrs"):  # warm up (page faults, the CPU-feature dispatch)
        _call(terms, metric)
    best = {"paper": float("inf"), "gcrs": float("inf")}
    evals = {}
    for _ in range(repeats):
        for metric in ("gcrs", "paper"):
            wall, core = _call(terms, metric)
            best[metric] = min(best[metric], wall)
            evals[metric] = core.summary(0)["rhs_evals"]
    return {"best_wall_s": best, "rhs_evals": evals, "ratio": best["gcrs"] / best["paper"], "repeats": repeats}


def pairings(quick: bool = False) -> list[dict]:
    """One row: the GCRS orbit's cost over the paper's (cost ratio ours / peer, lower is better)."""
    m = measure(3 if quick else 15)
    return [
        {
            "quantity": "orbit cost, metric gcrs / metric paper (Galileo 1, case all, two periods; cost ratio)",
            "ours": f"{m['best_wall_s']['gcrs'] * 1e3:.2f} ms (gcrs, {m['rhs_evals']['gcrs']} rhs)",
            "peer": f"{m['best_wall_s']['paper'] * 1e3:.2f} ms (paper, {m['rhs_evals']['paper']} rhs)",
            "ratio": m["ratio"],
            "target": f"≤ {TARGET:g}×",
            "met": m["ratio"] <= TARGET,
        }
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--json", default=None, metavar="FILE")
    args = ap.parse_args(argv)
    m = measure(args.repeats)
    m["cpu"] = platform.processor() or platform.machine()
    m["cpus"] = os.cpu_count()
    print("| metric | best wall (ms) | rhs evaluations |")
    print("|---|---|---|")
    for metric in ("paper", "gcrs"):
        print(f"| {metric} | {m['best_wall_s'][metric] * 1e3:.2f} | {m['rhs_evals'][metric]} |")
    print(f"\ncost ratio gcrs / paper = {m['ratio']:.2f} (target <= {TARGET:g}, best of {args.repeats}, alternated)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(m, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
