"""Sweep benchmark (not a test): 48 maps at Nside 32 on 2 Dask workers against the same maps serially.

Grid: 2 epochs x 6 user times (1..6 h) x 2 radii (15 000, 26 000 km) x 2 cases
(all, moon+sun), satellites 2, 5, 20, 23, Nside 32 (12 288 users per map).

* ours: ``run_sweep`` on a LocalCluster of 2 worker processes (1 thread each,
  RAYON_NUM_THREADS = 1), started beforehand (its start-up is printed apart);
  each worker computes its maps and writes, reads back, verifies and marks
  them in the store itself;
* peer (the issue's): ``run_sweep(workers=0)``: the same maps computed and
  written one after the other in this process, the Rust kernels on every core
  (rayon's pool of this process: on 2 cores the 2 workers can only win the
  single-threaded Python share of a map);
* peer at 1 thread: the same serial run in a subprocess started with
  RAYON_NUM_THREADS = 1 (rayon's pool cannot be resized once built), timed
  there after a warm-up run: the same core count per map as one worker;
* peer of a user without ``sweep``: the same maps as 48 ``rps-rs map``
  commands run one after the other in this process (``rps_rs.cli.app.main``;
  each also writes its FITS file, PNG image and summary);

each into a fresh store, alternated, best of ``--repeats``. Every timed run
integrates its world lines, as a first run does (:func:`forget_world_lines`
before each: the warm-up runs are for imports and the ephemeris file).

Overhead per map: the share of the workers' time that is not computing,

    overhead = (W * T_ours - C) / C,    C = C_maps + C_lines,

with W = 2 workers, T_ours the sweep's wall time, C_maps the seconds the map
tasks spent computing their maps (``SweepRun.compute_s``: measured inside
each task around ``compute_map``, so the chunks' writing, read-back, hashing
and marker are not in it) and C_lines the world-line tasks' compute time
(the scheduler's task stream). So everything else a worker spends counts as
overhead: writing and verifying its maps, scheduling, transfers (config,
world lines, results), waiting (for the world lines, for the last map), and
the run's own start (store creation, connecting). The writing part alone is
printed as ``SweepRun.write_s / C``. The steady-state share leaves out each
worker's time before its first task and after its last (the run's start and
its tail, fixed costs that a longer sweep spreads over more maps):

    steady = (B + G - C) / C,

B the seconds inside tasks (the task stream's compute intervals: computing,
writing, reading back, waiting for the store) and G the gaps between one
worker's consecutive tasks (scheduling, transfers of results and world lines).
Targets of the issue: ours <= 0.6x the
serial run; overhead <= 10 % for maps of >= 12 288 users.

    python benchmarks/bench_sweep.py [--repeats 2] [--quick]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rps_rs.cli.app import main as rps_main
from rps_rs.sweep.config import parse_config
from rps_rs.sweep.grid import expand
from rps_rs.sweep.runner import local_cluster, run_sweep

try:  # as part of the package (python -m benchmarks) or as a script
    from .timing import cpu_model
except ImportError:
    from timing import cpu_model  # type: ignore[no-redef]

WORKERS = 2
_ENVIRON = dict(os.environ)  # this process's environment before a LocalCluster's nannies add to it


def grid(quick: bool) -> dict:
    return {
        "epochs": ["2018-12-13T17:00:00", "2024-03-20T00:00:00"],
        "t_hours": {"start": 1.0, "stop": 3.0 if quick else 6.0, "step": 1.0},
        "radius_km": [15000.0, 26000.0],
        "cases": ["all"] if quick else ["all", "moon+sun"],
        "satellites": [2, 5, 20, 23],
        "nside": 16 if quick else 32,
    }


def _task_times(client, since: float) -> tuple[float, float, float]:
    """(seconds the workers spent in world-line tasks, seconds inside any task, seconds between consecutive
    tasks of one worker) since ``since``, from the scheduler's task stream: the lines' compute, B and G of
    the steady state (a worker's time before its first task and after its last is in neither)."""
    lines_s, busy_s, spans = 0.0, 0.0, {}
    for task in client.get_task_stream(start=since):
        for ss in task.get("startstops", ()):
            if ss["action"] != "compute":
                continue
            busy_s += ss["stop"] - ss["start"]
            spans.setdefault(task.get("worker"), []).append((ss["start"], ss["stop"]))
            if str(task.get("key", "")).startswith("rps_lines-"):  # map tasks time their computing themselves
                lines_s += ss["stop"] - ss["start"]
    gaps = 0.0
    for intervals in spans.values():
        intervals.sort()
        end = intervals[0][1]
        for start, stop in intervals[1:]:
            gaps += max(0.0, start - end)
            end = max(end, stop)
    return lines_s, busy_s, gaps


def forget_world_lines() -> None:
    """Drop this process's integrated world lines (the map pipeline's and the sweep's caches).

    Every timed run, ours and the peers', integrates its world lines as a first run does: a warm-up run
    (imports, the ephemeris file) would otherwise leave them cached in the serial process, and in a
    worker only for the keys Dask happens to give it again."""
    from rps_rs.sweep import worker
    from rps_rs.worldlines.pair import worldline_pair

    worldline_pair.cache_clear()
    worker._LINES.clear()


def serial_s(quick: bool, work: Path) -> float:
    """Wall seconds of one serial sweep into a fresh store in ``work``, after a warm-up run (imports, caches;
    the world lines then forgotten)."""
    config = parse_config(grid(quick))
    run_sweep(config, work / "warm-serial.zarr", workers=0)
    forget_world_lines()
    t = time.perf_counter()
    run_sweep(config, work / "serial.zarr", workers=0)
    return time.perf_counter() - t


def serial_one_thread_s(quick: bool) -> float:
    """:func:`serial_s` in a subprocess whose Rust thread pool has 1 thread (RAYON_NUM_THREADS=1)."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-1t-") as work:
        argv = [sys.executable, os.path.abspath(__file__), "--serial-child", work, *(["--quick"] if quick else [])]
        env = {**_ENVIRON, "RAYON_NUM_THREADS": "1"}  # not the variables Dask's nannies put in os.environ
        out = subprocess.run(argv, capture_output=True, text=True, env=env, check=True).stdout
    child = json.loads(out.strip().splitlines()[-1])
    assert child["rayon_threads"] == 1, child
    return float(child["serial_s"])


def measure(quick: bool = False, repeats: int = 2) -> dict:
    """Best wall times of ours and the peer, the overhead share and the cluster's start-up, s."""
    from distributed import Client

    config = parse_config(grid(quick))
    t0 = time.perf_counter()
    # started as `rps-rs sweep` starts it, 1 Rust thread per worker
    cluster = local_cluster(WORKERS, dashboard=False, silence_logs=logging.CRITICAL, rust_threads=1)
    startup_s = time.perf_counter() - t0
    client = Client(cluster)
    client.get_task_stream(start=0)  # starts the task-stream recording
    best = {"ours": float("inf"), "peer": float("inf"), "peer_1t": float("inf"), "maps": float("inf")}
    overhead = write_share = steady = float("inf")
    work = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        run_sweep(config, work / "warm.zarr", scheduler=cluster.scheduler_address)  # imports, caches: not timed
        run_sweep(config, work / "warm-serial.zarr", workers=0)
        for r in range(repeats):
            client.run(forget_world_lines)
            since = time.time()
            t = time.perf_counter()
            run = run_sweep(config, work / f"ours-{r}.zarr", scheduler=cluster.scheduler_address)
            ours = time.perf_counter() - t
            time.sleep(1.0)  # the task stream's records arrive after the results
            lines_s, busy_s, gaps = _task_times(client, since)
            compute = run.compute_s + lines_s
            if ours < best["ours"]:
                best["ours"] = ours
                overhead = (WORKERS * ours - compute) / compute
                write_share = run.write_s / compute
                steady = (busy_s + gaps - compute) / compute
            forget_world_lines()
            t = time.perf_counter()
            run_sweep(config, work / f"peer-{r}.zarr", workers=0)
            best["peer"] = min(best["peer"], time.perf_counter() - t)
            forget_world_lines()
            t = time.perf_counter()
            with contextlib.redirect_stdout(io.StringIO()):  # one line per map otherwise
                for spec in expand(config):
                    rps_main(spec.map_argv(config, work / f"maps-{r}" / spec.key()))
            best["maps"] = min(best["maps"], time.perf_counter() - t)
            best["peer_1t"] = min(best["peer_1t"], serial_one_thread_s(quick))
    finally:
        client.close()
        cluster.close()
        shutil.rmtree(work, ignore_errors=True)
    return {
        "n_maps": config.n_maps(),
        "nside": config.nside,
        "ours_s": best["ours"],
        "peer_s": best["peer"],
        "maps_s": best["maps"],
        "peer_1t_s": best["peer_1t"],
        "overhead": overhead,
        "write_share": write_share,
        "steady": steady,
        "startup_s": startup_s,
    }


def pairings(quick: bool = False) -> list:
    """Rows for ``python -m benchmarks`` (cost ratios ours/peer)."""
    m = measure(quick=quick, repeats=1 if quick else 2)
    ratio = m["ours_s"] / m["peer_s"]
    ratio_1t = m["ours_s"] / m["peer_1t_s"]
    users = 12 * m["nside"] ** 2
    return [
        {
            "quantity": f"sweep of {m['n_maps']} maps Nside {m['nside']}, 2 workers (1 Rust thread each) vs serial "
            "in one process, its Rust kernels on both cores (cost ratio ours/peer)",
            "ours": f"{m['ours_s']:.2f} s",
            "peer": f"{m['peer_s']:.2f} s",
            "ratio": ratio,
            "target": "≤ 0.6×",
            "met": ratio <= 0.6,
        },
        {
            "quantity": f"sweep of {m['n_maps']} maps Nside {m['nside']}, 2 workers (1 Rust thread each) vs serial "
            "in one process with RAYON_NUM_THREADS=1 (a subprocess; cost ratio ours/peer)",
            "ours": f"{m['ours_s']:.2f} s",
            "peer": f"{m['peer_1t_s']:.2f} s",
            "ratio": ratio_1t,
            "target": "≤ 0.6×",
            "met": ratio_1t <= 0.6,
        },
        {
            "quantity": f"sweep of {m['n_maps']} maps, 2 workers vs as many `rps-rs map` runs in one process "
            "(cost ratio ours/peer)",
            "ours": f"{m['ours_s']:.2f} s",
            "peer": f"{m['maps_s']:.2f} s",
            "ratio": m["ours_s"] / m["maps_s"],
            "target": "≤ 0.6×",
            "met": m["ours_s"] / m["maps_s"] <= 0.6,
        },
        {
            "quantity": f"sweep overhead per map ({users} users): worker time not computing (writing, scheduling, "
            "transfer, waiting) / computing, (2 T - C) / C",
            "ours": f"{100 * m['overhead']:.1f} %",
            "peer": "0 % (ideal)",
            "ratio": m["overhead"],
            "target": "≤ 10 %",
            "met": m["overhead"] <= 0.10,
        },
        {
            "quantity": f"sweep overhead per map ({users} users), steady state: inside the tasks but not computing "
            "(writing, reading back, waiting) and between one worker's tasks (scheduling, transfers), / computing",
            "ours": f"{100 * m['steady']:.1f} %",
            "peer": "0 % (ideal)",
            "ratio": m["steady"],
            "target": "≤ 10 %",
            "met": m["steady"] <= 0.10,
        },
    ]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="12 maps at Nside 16")
    p.add_argument("--serial-child", metavar="DIR", help=argparse.SUPPRESS)  # serial_one_thread_s's subprocess
    args = p.parse_args()
    if args.serial_child:
        from rps_rs import _core

        print(
            json.dumps(
                {"serial_s": serial_s(args.quick, Path(args.serial_child)), "rayon_threads": _core.rayon_threads()}
            )
        )
        return 0
    m = measure(quick=args.quick, repeats=args.repeats)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"commit {commit}; CPU {cpu_model()}; {m['n_maps']} maps Nside {m['nside']}; best of {args.repeats}")
    print(f"LocalCluster start-up ({WORKERS} workers): {m['startup_s']:.2f} s (not in the times below)")
    print(f"ours (2 workers): {m['ours_s']:.2f} s; peer (serial, one process): {m['peer_s']:.2f} s")
    print(f"ratio ours/peer: {m['ours_s'] / m['peer_s']:.3f} (target <= 0.6)")
    one = m["peer_1t_s"]
    print(f"peer (serial, RAYON_NUM_THREADS=1, subprocess): {one:.2f} s; ratio {m['ours_s'] / one:.3f}")
    print(f"{m['n_maps']} x rps-rs map in one process: {m['maps_s']:.2f} s; ratio {m['ours_s'] / m['maps_s']:.3f}")
    print(f"overhead per map: {100 * m['overhead']:.1f} % of compute (target <= 10 %), of which writing, reading")
    print(f"  back, hashing and marking the maps: {100 * m['write_share']:.1f} %")
    print(f"overhead per map in the steady state (no run start, no tail): {100 * m['steady']:.1f} %")
    print(f"per map: ours {m['ours_s'] / m['n_maps']:.3f} s, peer {m['peer_s'] / m['n_maps']:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
