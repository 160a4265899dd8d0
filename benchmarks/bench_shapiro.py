"""Shapiro-light benchmark (not a test): the cost of positioning on Shapiro light.

Ours: U-errors (XT nominal + TX perturbed, case all, satellites 2, 5, 20, 23,
R = 15 000 km, t = 19 h, Nside 16: 3072 users) and XT alone on Shapiro light
(the Earth's delay); peer: the same on Minkowski light. Timed alternately in
one process, best of N each. The ratios are cost ratios ours / peer (the
target, <= 10x, is this benchmark's own: the issue sets none).

    python benchmarks/bench_shapiro.py [--quick]
"""

from __future__ import annotations

import argparse
import time


def _best(f, n: int) -> float:
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def pairings(quick: bool = False) -> list[dict]:
    from rps_rs import RealSolvers, emission_coordinates, healpix_users, u_errors

    pair = RealSolvers().build_worldlines(satellites=(2, 5, 20, 23), case="all", t_hours=19.0)
    ev = healpix_users(8 if quick else 16, 1.5e7, 19.0).events_dd
    jobs = {
        "U-errors": lambda light: u_errors(ev, pair.nominal, pair.perturbed, light=light),
        "XT": lambda light: emission_coordinates(ev, pair.perturbed, light=light),
    }
    rows = []
    for name, job in jobs.items():
        ours, peer = float("inf"), float("inf")
        for _ in range(2 if quick else 3):  # alternated
            ours = min(ours, _best(lambda job=job: job("shapiro"), 2))
            peer = min(peer, _best(lambda job=job: job("minkowski"), 2))
        ratio = ours / peer
        rows.append(
            {
                "quantity": f"{name} of {len(ev)} users, Shapiro / Minkowski light (cost ratio ours/peer)",
                "ours": f"{ours * 1e3:.1f} ms",
                "peer": f"{peer * 1e3:.1f} ms",
                "ratio": ratio,
                "target": "≤ 10×",
                "met": ratio <= 10.0,
            }
        )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="Nside 8, fewer repeats")
    args = ap.parse_args()
    for r in pairings(args.quick):
        print(f"{r['quantity']}: ours {r['ours']}, peer {r['peer']}, ratio {r['ratio']:.2f} (target {r['target']})")


if __name__ == "__main__":
    main()
