"""Benchmark of the positioning kernels (not a test; results -> BENCHMARKS.md).

    python benchmarks/bench_positioning.py [--repeats 30] [--skip-256] [--radius-km 30000]

1. Nside 16 U-error map (3072 users, R = 30 000 km, t = 19 h, Galileo
   2, 5, 20, 23): XT on the nominal world lines + TX on the real perturbed
   world lines (case all, integrated once before timing by
   RealSolvers().build_worldlines), the paper's direction.
2. Per user, on the same 3072 events: three comparisons, each timed (best
   wall and mean CPU, per user) and checked against the true events (the
   largest error of the four components, over users with |J| > 1e-3):
   a. XT+TX on both sides: our double-double XT on the nominal world lines
      + TX (``dd_xt_tx_*``, ``dd_max_error_*``) against an independent
      vectorised numpy float64 XT (a fixed number of Newton steps on the
      nominal circles, all (user, satellite) pairs at once) + the float64
      Bancroft solver (``numpy_xt_tx_*``);
   b. TX only on both sides, from the emission events of our XT: our
      double-double TX from those events (``dd_tx_only_*``) against the
      Bancroft solver on the same events rounded to float64
      (``numpy_bancroft_*``, ``f64_*``);
   c. the older, unequal pairing, kept for continuity: our XT+TX against
      the Bancroft solver alone (``dd_xt_tx_per_user_us`` against
      ``numpy_bancroft_tx_only_per_user_us``), which credits numpy with no
      XT at all;
   d. a receiver's job: our TX from the four proper times, the world-line
      evaluations included (``dd_tx_from_tau_*``), against the Bancroft
      solver, which is handed the emission events.
3. Nside 256 map (786 432 users): wall time and peak resident memory,
   measured in a child process so that the figure is that run's alone.

``pairings(quick)`` gives the runner's rows (``python -m benchmarks``) for
issue 13's targets 3 and 4: pairing a at Nside 16 and 64, alternated with
the numpy pipeline; the map's time per user at Nside 256 against Nside 64
(the same kernel, alternated, world lines built once); the peak resident
memory of ``rps-rs map --nside 256`` in a child process.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

import healpy as hp
import numpy as np

from rps_rs import _core
from rps_rs.maps.solvers import RealSolvers
from rps_rs.positioning.emission import emission_coordinates
from rps_rs.positioning.location import locate, locate_events
from rps_rs.positioning.u_error import u_errors

try:  # as part of the package (python -m benchmarks) or as a script
    from .timing import alternated, row, speedup_row
except ImportError:
    from timing import alternated, row, speedup_row  # type: ignore[no-redef]

C = 299_792_458.0
GM_EARTH_M3_S2 = 3.986004418e14
SATS = [2, 5, 20, 23]
# Newton steps of the numpy XT (light time s = t - t_A from s = 0). Measured
# at t = 19 h, users at R_earth, 15 000, 30 000 and 50 000 km: after 1 step s
# is off by up to 0.6 to 12 mm, after 2 by <= 5e-8 m (the float64 rounding of
# the phase), and a 3rd step changes no bit of any emission event. The
# light-cone residual |t - t_A - |xvec - x_A|| of the events is then 1.95 mm,
# half an ulp of t_A ~ 2e13 m: the float64 floor.
NEWTON_STEPS = 2


def paper_users(nside: int, radius_m: float = 3e7, hours: float = 19.0) -> np.ndarray:
    n = np.array(hp.pix2vec(nside, np.arange(hp.nside2npix(nside)))).T
    ev = np.zeros((len(n), 4, 2))
    ev[:, 0, 0] = hours * 3600 * C  # exact in float64 (an integer below 2^53)
    # R * n in double-double (Dekker product; R is exact)
    ev[:, 1:, 0] = radius_m * n
    ev[:, 1:, 1] = _two_prod_lo(radius_m, n, ev[:, 1:, 0])
    return ev


def _two_prod_lo(a, b, hi):
    split = 134217729.0
    ah = a * split - (a * split - a)
    al = a - ah
    bh = b * split - (b * split - b)
    bl = b - bh
    return ((ah * bh - hi) + ah * bl + al * bh) + al * bl


def bancroft_f64(g: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Vectorised float64 Bancroft location, re-centred near the emission
    events (the best float64 can do with times of 1e13 m): origin = their
    mean moved 3e7 m back in time (the mean itself makes the system
    singular). g: (N, 4, 4) emission events; returns (N, 4) events, the root
    nearest ``reference``."""
    o = g.mean(axis=1)
    o[:, 0] -= 3e7
    h = g - o[:, None, :]
    eta = np.array([-1.0, 1.0, 1.0, 1.0])
    m = h * eta  # rows: lowered emission events
    a = 0.5 * np.einsum("nak,nak->na", h * eta, h)
    p = np.linalg.solve(m, a[..., None])[..., 0]
    q = np.linalg.solve(m, np.ones_like(a)[..., None])[..., 0]
    qq = np.einsum("nk,nk->n", q * eta, q)
    pq = np.einsum("nk,nk->n", p * eta, q)
    pp = np.einsum("nk,nk->n", p * eta, p)
    b = pq - 1.0
    disc = np.sqrt(np.maximum(b * b - qq * pp, 0.0))
    lam = np.stack([(-b + disc) / qq, (-b - disc) / qq], axis=1)
    x = p[:, None, :] + lam[..., None] * q[:, None, :] + o[:, None, :]
    d = np.linalg.norm(x[..., 1:] - reference[:, None, 1:], axis=2)
    return x[np.arange(len(x)), d.argmin(axis=1)]


class CirclesF64:
    """The preset's nominal (retrograde) circles of ``sats`` in float64,
    recomputed from the preset as rust/src/worldline/nominal.rs does (Galileo Walker
    56:27/3/1: p = (A-1) // 9, k = (A-1) % 9, psi = 120 deg p,
    a0 = 40 deg k + 360/27 deg p, Theta = 56 deg, R = 29 600 318 m):
    x(a) = R (cos a e1 + sin a e2) with a = a0 - Omega gamma tau
    = a0 - Omega t (t = gamma tau). Arrays along the satellite axis."""

    def __init__(self, sats, radius_m: float = 29_600_318.0):
        i = np.asarray(sats) - 1
        p, k = i // 9, i % 9
        theta, psi = np.deg2rad(56.0), np.deg2rad(120.0 * p)
        self.a0 = np.deg2rad(40.0 * k + 360.0 / 27.0 * p)
        self.radius_m = radius_m
        self.omega_per_m = np.sqrt(GM_EARTH_M3_S2 / C**2 / radius_m**3)  # per metre of coordinate time
        zero = np.zeros_like(psi)
        self.e1 = np.stack([np.cos(psi), -np.sin(psi), zero], axis=-1)
        self.e2 = np.stack([np.sin(psi) * np.cos(theta), np.cos(psi) * np.cos(theta), zero - np.sin(theta)], axis=-1)

    def position(self, a):
        """x_A and dx_A/da at phases a (N, 4): two (N, 4, 3) arrays, metres."""
        s, c = np.sin(a)[..., None], np.cos(a)[..., None]
        return self.radius_m * (c * self.e1 + s * self.e2), self.radius_m * (c * self.e2 - s * self.e1)


def xt_f64(x: np.ndarray, wl: CirclesF64, steps: int = NEWTON_STEPS) -> np.ndarray:
    """Vectorised float64 XT: for events x (N, 4) the emission events
    (N, 4, 4) on the circles ``wl`` (satellite along axis 1).

    ``steps`` Newton steps on t - t_A(tau) = |xvec - x_A(tau)| for all (user,
    satellite) pairs at once, from the emission at the user's time. The
    unknown is the light time s = t - t_A = t - gamma tau (~1e7 m, so held to
    ~1e-8 m): the phase is a = (a0 - Omega t) + Omega s and the only rounding
    of an absolute time is the final t_A = t - s."""
    t, xv = x[:, None, 0], x[:, None, 1:]
    a_t = wl.a0 - wl.omega_per_m * t  # phase at the user's time, (N, 4)
    s = np.zeros_like(a_t)
    for _ in range(steps):
        pos, dpos = wl.position(a_t + wl.omega_per_m * s)
        d = xv - pos
        r = np.sqrt(np.einsum("nak,nak->na", d, d))
        # f(s) = s - |d(s)|, f'(s) = 1 + Omega d . dx_A/da / |d|
        s = s - (s - r) / (1.0 + wl.omega_per_m * np.einsum("nak,nak->na", d, dpos) / r)
    g = np.empty(s.shape + (4,))
    g[..., 0] = t - s
    g[..., 1:] = wl.position(a_t + wl.omega_per_m * s)[0]
    return g


def light_cone_residual_m(x: np.ndarray, g: np.ndarray) -> float:
    """Largest |t - t_A - |xvec - x_A||, metres, over users and satellites."""
    return float(np.abs((x[:, None, 0] - g[..., 0]) - np.linalg.norm(x[:, None, 1:] - g[..., 1:], axis=2)).max())


def error_f64_m(x: np.ndarray, ev: np.ndarray) -> np.ndarray:
    """(N,) largest |component| of float64 events x (N, 4) minus the DD truth ev (N, 4, 2), metres."""
    return np.abs((x - ev[..., 0]) - ev[..., 1]).max(axis=1)


def error_dd_m(e: np.ndarray, ev: np.ndarray) -> np.ndarray:
    """(N,) the same for DD events e (N, 4, 2)."""
    return np.abs((e[..., 0] - ev[..., 0]) + (e[..., 1] - ev[..., 1])).max(axis=1)


def timed(f, repeats):
    """(result, best wall s, median wall s, mean CPU s over all threads)."""
    ts = []
    c0 = time.process_time()
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t0)
    cpu = (time.process_time() - c0) / repeats
    return out, min(ts), float(np.median(ts)), cpu


def world_lines():
    """(nominal, perturbed) world lines of SATS, case all, covering t = 19 h."""
    pair = RealSolvers().build_worldlines(satellites=tuple(SATS), case="all", t_hours=19.0)
    return pair.nominal, pair.perturbed


def nside16(repeats: int, radius_m: float) -> dict:
    nominal, other = world_lines()
    ev = paper_users(16, radius_m)
    n = len(ev)
    u_errors(ev, nominal, other)  # warm up
    u, best, med, cpu = timed(lambda: u_errors(ev, nominal, other), repeats)

    # a. XT+TX: ours (DD) vs numpy XT + Bancroft (f64), from the same user events
    def ours():
        xt = emission_coordinates(ev, nominal)
        return locate(xt.tau, nominal, choose="nearest", reference=ev)

    loc, ours_best, _, ours_cpu = timed(ours, repeats)
    truth64 = ev[..., 0] + ev[..., 1]
    circles = CirclesF64(SATS)
    xnp, npxt_best, _, npxt_cpu = timed(lambda: bancroft_f64(xt_f64(truth64, circles), truth64), repeats)
    g_np = xt_f64(truth64, circles)
    # b. TX only, both on the emission events of our XT
    xt = emission_coordinates(ev, nominal)
    g = np.empty((n, 4, 4, 2))
    for a in range(4):
        g[:, a] = nominal.evaluate(a, np.ascontiguousarray(xt.tau[:, a]))[0]
    g64 = g[..., 0] + g[..., 1]
    if np.abs(g_np - g64).max() > 0.05:  # guards the numpy circles against a different preset
        raise RuntimeError(f"numpy XT events differ from ours by {np.abs(g_np - g64).max():.3g} m")
    tx, tx_best, _, tx_cpu = timed(lambda: locate_events(g, choose="nearest", reference=ev), repeats)
    # d. a receiver's TX: from the proper times, world-line evaluation included
    rx, rx_best, _, rx_cpu = timed(lambda: locate(xt.tau, nominal, choose="nearest", reference=ev), repeats)
    tx_on_g64 = locate_events(g64, choose="nearest", reference=ev)
    x64, np_best, _, np_cpu = timed(lambda: bancroft_f64(g64, truth64), repeats)
    # errors against the true events, metres (all four components)
    err_dd = error_dd_m(loc.event, ev)
    err_64 = error_f64_m(x64, ev)
    j_ok = np.abs(u.jacobian) > 1e-3
    return {
        "users": n,
        "threads": _core.rayon_threads(),
        "u_error_map_best_ms": best * 1e3,
        "u_error_map_median_ms": med * 1e3,
        "u_error_map_cpu_ms": cpu * 1e3,
        "u_error_statuses": {str(k): int(v) for k, v in zip(*np.unique(u.status, return_counts=True))},
        "delta_d_max_m": float(np.nanmax(u.delta_d_m)),
        "dd_xt_tx_per_user_us": ours_best / n * 1e6,
        "numpy_bancroft_tx_only_per_user_us": np_best / n * 1e6,
        "dd_xt_tx_cpu_per_user_us": ours_cpu / n * 1e6,
        "numpy_bancroft_cpu_per_user_us": np_cpu / n * 1e6,
        "dd_max_error_m_abs_j_gt_1e-3": float(err_dd[j_ok].max()),
        "f64_max_error_m_abs_j_gt_1e-3": float(err_64[j_ok].max()),
        "dd_median_error_m": float(np.median(err_dd)),
        "f64_median_error_m": float(np.median(err_64)),
        "numpy_xt_newton_steps": NEWTON_STEPS,
        "numpy_xt_max_light_cone_residual_m": light_cone_residual_m(truth64, g_np),
        "numpy_xt_tx_per_user_us": npxt_best / n * 1e6,
        "numpy_xt_tx_cpu_per_user_us": npxt_cpu / n * 1e6,
        "numpy_xt_tx_max_error_m_abs_j_gt_1e-3": float(error_f64_m(xnp, ev)[j_ok].max()),
        "numpy_xt_tx_median_error_m": float(np.median(error_f64_m(xnp, ev))),
        "dd_tx_only_per_user_us": tx_best / n * 1e6,
        "dd_tx_only_cpu_per_user_us": tx_cpu / n * 1e6,
        "dd_tx_only_max_error_m_abs_j_gt_1e-3": float(error_dd_m(tx.event, ev)[j_ok].max()),
        "dd_tx_only_f64_inputs_max_error_m_abs_j_gt_1e-3": float(error_dd_m(tx_on_g64.event, ev)[j_ok].max()),
        "dd_tx_from_tau_per_user_us": rx_best / n * 1e6,
        "dd_tx_from_tau_cpu_per_user_us": rx_cpu / n * 1e6,
        "dd_tx_from_tau_max_error_m_abs_j_gt_1e-3": float(error_dd_m(rx.event, ev)[j_ok].max()),
        "dd_tx_only_statuses": {str(k): int(v) for k, v in zip(*np.unique(tx.status, return_counts=True))},
    }


def nside256_child(radius_m: float) -> None:
    nominal, other = world_lines()
    ev = paper_users(256, radius_m)
    t0, c0 = time.perf_counter(), time.process_time()
    u = u_errors(ev, nominal, other)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rss_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        json.dumps(
            {
                "users": len(ev),
                "threads": _core.rayon_threads(),
                "wall_s": wall,
                "cpu_s": cpu,
                "peak_rss_mib": rss_mib,
                "ok": int((u.status == 0).sum()),
            }
        )
    )


#: Users' radius of the runner's pairings, km (the map default of the paper's Fig. 6 runs).
PAIRING_RADIUS_KM = 15_000.0
GIB = 2**30


def xt_tx_pairing(nside: int, repeats: int, nominal, threads: int | None = None) -> dict:
    """Pairing a at ``nside``: our double-double XT + TX against numpy float64 Newton XT + Bancroft
    (numpy as it runs: its elementwise work on one thread, its batched solves through OpenBLAS with its default
    threads; ours on ``threads``, None: the global pool, all cores)."""
    ev = paper_users(nside, PAIRING_RADIUS_KM * 1e3)
    truth64 = ev[..., 0] + ev[..., 1]
    circles = CirclesF64(SATS)

    def ours():
        xt = emission_coordinates(ev, nominal, threads=threads)
        return locate(xt.tau, nominal, choose="nearest", reference=ev, threads=threads)

    def peer():
        return bancroft_f64(xt_f64(truth64, circles), truth64)

    t_ours, t_peer = alternated(ours, peer, repeats)
    # the same work: both reach the true events (ours to ~1e-18 m, numpy to ~1e-2 m)
    err = np.nanmedian(error_dd_m(ours().event, ev))
    if not err < 1e-9:
        raise RuntimeError(f"Nside {nside}: our XT + TX misses the true events by {err:.3g} m (median)")
    if threads is None:
        return speedup_row(f"XT + TX per user, Nside {nside} (pairing a)", t_ours, t_peer, len(ev), "us", 3.0)
    r = speedup_row(
        f"XT + TX per user, Nside {nside}, ours on {threads} thread (pairing a)", t_ours, t_peer, len(ev), "us", 3.0
    )
    r.update(target="— (per core, for information)", met=None)
    return r


def map_scaling_pairing(small: int, large: int, repeats: int) -> dict:
    """The U-error map kernel's time per user at Nside ``large`` over Nside ``small`` (cost ratio, alternated)."""
    nominal, other = world_lines()
    ev_s = paper_users(small, PAIRING_RADIUS_KM * 1e3)
    ev_l = paper_users(large, PAIRING_RADIUS_KM * 1e3)
    t_l, t_s = alternated(lambda: u_errors(ev_l, nominal, other), lambda: u_errors(ev_s, nominal, other), repeats)
    per_l, per_s = t_l / len(ev_l), t_s / len(ev_s)
    ratio = per_l / per_s
    quantity = f"U-error map time per user, Nside {large} / Nside {small} (ours/peer)"
    return row(
        quantity,
        f"{per_l * 1e6:.3g} us (Nside {large})",
        f"{per_s * 1e6:.3g} us (Nside {small})",
        ratio,
        "≤ 1.2×",
        ratio <= 1.2,
    )


def map_memory_pairing(nside: int) -> dict:
    """Peak resident memory of ``rps-rs map --nside N`` (the whole command, files written) in a child process."""
    with tempfile.TemporaryDirectory() as out:
        code = (
            "import json, resource, sys\n"
            "from rps_rs.cli import main\n"
            "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
            "print(json.dumps(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss))\n"
        )
        args = ["map", "--satellites", ",".join(map(str, SATS)), "--t-hours", "19"]
        args += ["--radius-km", str(PAIRING_RADIUS_KM), "--nside", str(nside), "--no-progress", "--out", out]
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
    rss = int(r.stdout.strip().splitlines()[-1]) * 1024
    quantity = f"peak resident memory, rps-rs map --nside {nside} (ours/limit)"
    return row(
        quantity, f"{rss / 2**20:.0f} MiB ({wall:.1f} s wall)", "1024 MiB (limit)", rss / GIB, "≤ 1×", rss <= GIB
    )


def pairings(quick: bool = False) -> list[dict]:
    """Issue 13 targets 3 and 4 as runner rows (quick: Nside 16 and a Nside 64 / 16 map, few repeats)."""
    repeats = 3 if quick else 15
    nominal, _ = world_lines()
    rows = [xt_tx_pairing(16, repeats, nominal)]
    if not quick:
        rows.append(xt_tx_pairing(64, max(3, repeats // 3), nominal))
    # numpy runs mostly on one core: the same pairing with ours on one thread too
    rows.append(xt_tx_pairing(64 if not quick else 16, max(3, repeats // 3), nominal, threads=1))
    small, large = (16, 64) if quick else (64, 256)
    rows.append(map_scaling_pairing(small, large, 2 if quick else 3))
    rows.append(map_memory_pairing(large))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--skip-256", action="store_true")
    ap.add_argument("--radius-km", type=float, default=30_000.0, help="users' radius, km")
    ap.add_argument("--child-256", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_256:
        nside256_child(args.radius_km * 1e3)
        return
    out = {
        "machine": f"{platform.machine()} {os.cpu_count()} cpus, load {os.getloadavg()[0]:.2f}",
        "tx_world_lines": "perturbed Galileo, case all (RealSolvers defaults), XT on nominal",
        "users_radius_km": args.radius_km,
        "nside16": nside16(args.repeats, args.radius_km * 1e3),
    }
    if not args.skip_256:
        r = subprocess.run(
            [sys.executable, __file__, "--child-256", "--radius-km", str(args.radius_km)],
            capture_output=True,
            text=True,
            check=True,
        )
        out["nside256"] = json.loads(r.stdout)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
