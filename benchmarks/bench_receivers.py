"""Receivers benchmark (not a test): choosing among the satellites in view against a fixed tuple.

The users of a Nside 64 surface map (49 152 receivers on the WGS84 ellipsoid,
h = 0, at 19 h after the preset epoch), galileo-fs + gps-sps (48 satellites),
case all, direction paper. Timed alternately in one process, best of
``--repeats`` rounds (the fixed map, ~5x shorter, runs ``FIXED_RUNS`` times
per round), world lines built once beforehand (not timed):

* fixed: the paper's map kernel on four satellites (``u_errors``: XT on the
  nominal lines, TX on the perturbed ones) for the same users;
* max-j: ``position_in_view`` with the 10° mask, in the blocks of
  ``USERS_PER_CALL`` users that ``rps-rs map --surface`` uses: XT on all 48
  (those above 9° by the float64 pre-screen), visibility,
  the best visible 4-tuple by |J| (float64 screen, double-double confirmation),
  its U-error;
* all-in-view: the same XT and visibility, then least squares on every
  visible satellite.

Targets of the issue: max-j <= 10x fixed (whole map), all-in-view <= 5x fixed
per user. Prints one table and the machine.

    python benchmarks/bench_receivers.py [--nside 64] [--repeats 3] [--threads N]

The ratios (and ``met``) are of process CPU time, the wall times are printed
beside them. ``pairings(quick)`` returns the two ratios as rows of the shared benchmark
table (quantity, ours, peer, ratio, target, met).
"""

from __future__ import annotations

import argparse
import subprocess
import time

import healpy as hp
import numpy as np

from rps_rs import receiver_events, satellite_worldlines, u_errors
from rps_rs.maps.in_view import USERS_PER_CALL
from rps_rs.positioning.in_view import position_in_view
from rps_rs.receivers.timescales import utc_after
from rps_rs.receivers.visibility import VisibleFrom, elevation_screen

try:  # as part of the package (python -m benchmarks) or as a script
    from .timing import cpu_model
except ImportError:
    from timing import cpu_model  # type: ignore[no-redef]

EPOCH = "2018-12-13T17:00:00"
FIXED = "galileo-fs:A1,galileo-fs:B3,gps-sps:C1,gps-sps:E2"


def measure(
    nside: int, repeats: int, threads: int | None = None
) -> tuple[dict[str, float], dict[str, float], int, np.ndarray]:
    """Best wall and best process CPU time (s) of each job, alternated in one process; the users; their number
    in view. CPU time (all threads) is the cost the ratios use: on a shared machine a long job's wall time
    absorbs more of the other tenants' bursts than a short one's, CPU time much less."""
    npix = 12 * nside**2
    theta, phi = hp.pix2ang(nside, np.arange(npix))
    instant = utc_after(EPOCH, 19 * 3600.0, "epoch")
    rx = receiver_events(90 - np.degrees(theta), np.degrees(phi), 0.0, utc=instant, epoch=EPOCH)
    span = (19 * 3600.0 + 1.0) * 299_792_458.0
    lines = satellite_worldlines("galileo-fs,gps-sps", EPOCH, "all", span)
    four = satellite_worldlines(FIXED, EPOCH, "all", span)

    # the users in the blocks `rps-rs map --surface` positions them in (its receivers built beforehand,
    # as the fixed job's are)
    blocks = [
        receiver_events(90 - np.degrees(theta[lo:hi]), np.degrees(phi[lo:hi]), 0.0, utc=instant, epoch=EPOCH)
        for lo, hi in ((lo, min(npix, lo + USERS_PER_CALL)) for lo in range(0, npix, USERS_PER_CALL))
    ]

    def in_view(select):
        def job():
            return [
                position_in_view(
                    b.events_dd,
                    lines,
                    select=select,
                    visible_of=VisibleFrom(b, 10.0, threads),
                    candidates_of=elevation_screen(b, 10.0),  # float64 pre-screen: XT only above 9 degrees
                    threads=threads,
                )
                for b in blocks
            ]

        return job

    jobs = {
        FIXED_JOB: lambda: u_errors(rx.events_dd, four.nominal, four.perturbed, threads=threads),
        MAX_J_JOB: in_view("max-j"),
        ALL_JOB: in_view("all-in-view"),
    }
    best = {k: float("inf") for k in jobs}
    cpu = dict(best)
    for _ in range(repeats):
        for name, job in jobs.items():  # alternated in one process
            # the fixed map is ~5x shorter than the others: timed FIXED_RUNS times per round, so that
            # its best is taken over as much machine time as theirs (a short job's best of few runs is
            # the noisier; the more runs, the lower the best, the higher the ratios)
            for _ in range(FIXED_RUNS if name == FIXED_JOB else 1):
                t0, c0 = time.perf_counter(), time.process_time()
                res = job()
                best[name] = min(best[name], time.perf_counter() - t0)
                cpu[name] = min(cpu[name], time.process_time() - c0)
                del res
    n_vis = np.concatenate([r.n_visible for r in jobs[MAX_J_JOB]()])
    return best, cpu, npix, n_vis


FIXED_JOB = "fixed (u_errors, 4 satellites)"
MAX_J_JOB = "max-j (48 candidates, in view)"
ALL_JOB = "all-in-view (48 candidates)"
TARGETS = {MAX_J_JOB: 10.0, ALL_JOB: 5.0}
FIXED_RUNS = 5


def pairings(quick: bool = False) -> list[dict]:
    """The issue's two cost ratios (ours / the fixed-tuple map), Nside 64 (quick: Nside 16), best of 3 (quick: 2)."""
    nside, repeats = (16, 2) if quick else (64, 3)
    _, best, npix, _ = measure(nside, repeats)
    fixed = best[FIXED_JOB]
    rows = []
    for job, what in ((MAX_J_JOB, "max-j surface map"), (ALL_JOB, "all-in-view map")):
        ratio = best[job] / fixed
        rows.append(
            {
                "quantity": f"receivers: {what} vs the fixed-tuple map, Nside {nside}, "
                "galileo-fs + gps-sps, cost ratio ours/peer (CPU time per user)",
                "ours": f"{best[job] / npix * 1e6:.2f} µs CPU/user",
                "peer": f"{fixed / npix * 1e6:.2f} µs CPU/user",
                "ratio": ratio,
                "target": f"≤ {TARGETS[job]:g}×",
                "met": bool(ratio <= TARGETS[job]),
            }
        )
    return rows


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nside", type=int, default=64)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=None, help="thread-pool size (default: rayon's global pool)")
    args = p.parse_args()
    best, cpu, npix, n_vis = measure(args.nside, args.repeats, args.threads)
    fixed, fixed_cpu = best[FIXED_JOB], cpu[FIXED_JOB]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"commit {commit}; CPU {cpu_model()}; Nside {args.nside} ({npix} users); best of {args.repeats}")
    print(f"in view per user: min {n_vis.min()}, median {int(np.median(n_vis))}, max {n_vis.max()}")
    head = ("wall s", "us/user", "x fixed", "CPU s", "us/user", "x fixed", "target", "met")
    print(f"{'quantity':34s} " + " ".join(f"{h:>8s}" for h in head))
    for name, t in best.items():
        ratio, c = cpu[name] / fixed_cpu, cpu[name]
        target = TARGETS.get(name)
        met = "" if target is None else ("yes" if ratio <= target else "no")
        tgt = "" if target is None else f"<= {target:g}"
        us, cus = t / npix * 1e6, c / npix * 1e6
        print(f"{name:34s} {t:8.3f} {us:8.2f} {t / fixed:8.2f} {c:8.3f} {cus:8.2f} {ratio:8.2f} {tgt:>8s} {met:>8s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
