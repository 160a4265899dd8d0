#!/usr/bin/env python
"""Benchmark of the perturbed-orbit integration (issue #3, "Performance").

Not a test.  In one run, on Galileo satellite 1, case all, two periods:

* rps-rs (double-double Verner 9(8) with dense output) at --rtol, and an
  rtol ladder showing the position error against rtol;
* rps-rs with the Encke integrator (deviation from the nominal circle,
  float64 stages, double-double state) at --encke-rtol, timed alternated
  with the direct integration and heyoka real128 in one loop (issue 13:
  target >= 10x heyoka real128 at <= 1e-10 m), and its 27-satellite
  scaling (target <= 13.5x one satellite's time);
* heyoka real128 (Taylor) at --heyoka-tol, the tolerance that reaches the
  same accuracy (heyoka's tolerance is relative to the largest state
  component, the time coordinate ~3e13 m);
* heyoka float64 at its default tolerance;
* SciPy DOP853 (float64, right-hand side compiled by heyoka);

each with its position error at tau_end against the heyoka real128
reference at tolerance 1e-32 (tests/reference_data/heyoka_orbits.json,
independent of rps-rs), and the 27-satellite Galileo constellation, case
all, with rps-rs.  Prints a Markdown table and the ratios; --json FILE
also writes the numbers.

Wall times are the best of --repeats runs (medians and the best process CPU
times are printed too); rps-rs and heyoka real128 are timed alternately so
that both see the same load of a shared machine. The heyoka and SciPy rows
exclude JIT compilation and set-up; the rps-rs rows are the whole Rust call
(bodies, satellites with dense output, radius extrema), excluding the
ephemeris read.

Usage (repository root, the extension built, the `reference` extra installed):
    python benchmarks/bench_orbit.py [--rtol 1e-17] [--encke-rtol 1e-17] [--repeats 15] [--json out.json]

`pairings(quick)` returns the issue-13 rows for the common benchmark runner.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from decimal import Decimal, getcontext

import mpmath as mp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "scripts"))

import heyoka_model as model  # noqa: E402
import heyoka_runs as runs  # noqa: E402
import heyoka_timings as timings  # noqa: E402
from rps_rs import _core  # noqa: E402
from rps_rs.worldlines.ephemeris import PRESET_EPOCH_UTC, geocentric_states  # noqa: E402
from rps_rs.worldlines.orbits import OrbitResult  # noqa: E402

REF_PATH = os.path.join(ROOT, "tests", "reference_data", "heyoka_orbits.json")
CASE = "all"
LADDER = (1e-16, 3e-17, 1e-17, 1e-18, 1e-19, 1e-20)
getcontext().prec = 50
mp.mp.dps = 50


def load_reference() -> dict:
    """The real128 tol-1e-32 run of Galileo satellite 1, case all, as mpmath values."""
    with open(REF_PATH) as f:
        data = json.load(f)
    c = data["orbits"]["galileo"]["cases"][CASE]
    st = c["state_tau_end"]
    final = {"x_geo_m": [mp.mpf(v) for v in st["x_geo_m"]]}
    return {
        "final": final,
        "r_max": mp.mpf(c["r_max_m_str"]),
        "r_min": mp.mpf(c["r_min_m_str"]),
        "tau_r_max": mp.mpf(c["tau_r_max_m_str"]),
        "tau_r_min": mp.mpf(c["tau_r_min_m_str"]),
        "tolerance": data["provenance"]["tolerance"],
    }


def _dd(p) -> Decimal:
    return Decimal(float(p[0])) + Decimal(float(p[1]))


def rps_errors(res, ref: dict) -> tuple[float, float]:
    """(position error at tau_end, R_max - R_min error), metres, against the reference."""
    x, _, status = res.worldlines().evaluate(0, res.tau_end_dd(0))
    assert status[0] == 0
    err2 = sum((_dd(x[0, 1 + k]) - Decimal(mp.nstr(ref["final"]["x_geo_m"][k], 40))) ** 2 for k in range(3))
    rng = Decimal(res.summary(0)["r_max_minus_r_min_m_str"])
    ref_rng = Decimal(mp.nstr(ref["r_max"] - ref["r_min"], 40))
    return float(err2.sqrt()), float(abs(rng - ref_rng))


def rps_once(terms, satellites, rtol: float, integrator: str = "direct"):
    """One Rust call (bodies, satellites, extrema): (OrbitResult, wall_s, cpu_s)."""
    t0, c0 = time.perf_counter(), time.process_time()
    core = _core.orbit_integrate(terms, CASE, 2.0, float(rtol), satellites=list(satellites), integrator=integrator)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return OrbitResult(core, PRESET_EPOCH_UTC, None, wall), wall, cpu


def summarize_rps(res, walls: list) -> dict:
    s = res.summary(0)
    return {**timings._walls(walls), "steps": s["steps"], "rejected": s["rejected_steps"], "rhs_evals": s["rhs_evals"]}


def time_rps(terms, satellites, rtol: float, repeats: int) -> tuple:
    walls, res = [], None
    for _ in range(repeats):
        res, wall, cpu = rps_once(terms, satellites, rtol)
        walls.append((wall, cpu))
    return summarize_rps(res, walls), res


def rps_vs_real128(terms, rtol: float, nominal, de421, ref, tol: str, repeats: int) -> tuple:
    """rps-rs and heyoka real128 timed alternately, so that both see the same machine load."""
    rps_walls, quad_walls, res, final, steps = [], [], None, None, 0
    quad = runs.FpType("real128")
    for _ in range(repeats):
        res, wall, cpu = rps_once(terms, [1], rtol)
        rps_walls.append((wall, cpu))
        final, w, steps = runs.timed_final_state(CASE, nominal, de421, quad, tol=mp.mpf(tol), repeats=1)
        quad_walls.extend(w)
    quad_row = {
        "tol": float(mp.mpf(tol)),
        **timings._walls(quad_walls),
        "steps": steps,
        "position_error_m": float(runs.position_difference_m(final, ref["final"])),
    }
    return summarize_rps(res, rps_walls), res, quad_row


def encke_alternated(terms, nominal, de421, ref, rtol_direct: float, rtol_encke: float, tol: str, repeats: int):
    """Encke, direct and heyoka real128 (one satellite), then Encke with 27 satellites and one, all in one loop."""
    walls = {"encke": [], "direct": [], "real128": [], "encke27": [], "encke1": []}
    res, final, steps = {}, None, 0
    quad = runs.FpType("real128")
    for _ in range(repeats):
        for name, rtol in (("encke", rtol_encke), ("direct", rtol_direct)):
            res[name], wall, cpu = rps_once(terms, [1], rtol, name)
            walls[name].append((wall, cpu))
        final, w, steps = runs.timed_final_state(CASE, nominal, de421, quad, tol=mp.mpf(tol), repeats=1)
        walls["real128"].extend(w)
        _, wall, cpu = rps_once(terms, range(1, 28), rtol_encke, "encke")
        walls["encke27"].append((wall, cpu))
        _, wall, cpu = rps_once(terms, [1], rtol_encke, "encke")
        walls["encke1"].append((wall, cpu))
    out = {k: timings._walls(v) for k, v in walls.items()}
    for name in ("encke", "direct"):
        pos, rng = rps_errors(res[name], ref)
        s = res[name].summary(0)
        out[name].update({"position_error_m": pos, "r_max_minus_r_min_error_m": rng, "steps": s["steps"]})
    out["real128"].update({"position_error_m": float(runs.position_difference_m(final, ref["final"])), "steps": steps})
    out["rtol"] = {"encke": rtol_encke, "direct": rtol_direct, "heyoka_tol": tol}
    return out


def pairing_rows(m: dict) -> list[dict]:
    """The issue-13 rows from `encke_alternated`'s numbers."""
    e, q = m["encke"], m["real128"]
    ratio = q["wall_s"] / e["wall_s"]
    scale = m["encke27"]["wall_s"] / m["encke1"]["wall_s"]
    return [
        {
            "quantity": "orbit, Galileo 1 case all 2 periods: heyoka real128 (tol 3e-24) / rps-rs Encke, best wall",
            "ours": f"{e['wall_s'] * 1e3:.2f} ms, {e['position_error_m']:.1e} m",
            "peer": f"{q['wall_s'] * 1e3:.2f} ms, {q['position_error_m']:.1e} m",
            "ratio": ratio,
            "target": ">= 10x at <= 1e-10 m",
            "met": bool(ratio >= 10.0 and e["position_error_m"] <= 1e-10),
        },
        {
            "quantity": "27 Galileo satellites / 1 satellite, rps-rs Encke on 2 cores (cost ratio), best wall",
            "ours": f"{m['encke27']['wall_s'] * 1e3:.2f} ms",
            "peer": f"{m['encke1']['wall_s'] * 1e3:.2f} ms",
            "ratio": scale,
            "target": "<= 13.5x",
            "met": bool(scale <= 13.5),
        },
    ]


def pairings(quick: bool = False) -> list[dict]:
    """Issue 13 targets 1 and 2, ours and heyoka real128 alternated in one process (best of N)."""
    ref = load_reference()
    de421 = model.de421_geocentric_states()
    nominal = model.nominal_start(model.GALILEO_RADIUS_M, model.GALILEO_THETA_DEG)
    terms = geocentric_states(PRESET_EPOCH_UTC).terms_km
    rps_once(terms, [1], 1e-17, "encke")  # warm-up
    return pairing_rows(encke_alternated(terms, nominal, de421, ref, 1e-17, 1e-17, "3e-24", 5 if quick else 15))


def machine() -> str:
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    system = f"{platform.system()} {platform.machine()}"
    return f"{cpu}, {os.cpu_count()} logical CPUs, {system}, Python {platform.python_version()}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rtol", type=float, default=1e-17, help="rps-rs rtol of the main row (default 1e-17)")
    ap.add_argument("--heyoka-tol", default="3e-24", help="heyoka real128 tolerance (default 3e-24)")
    ap.add_argument("--encke-rtol", type=float, default=1e-17, help="rps-rs Encke rtol (default 1e-17)")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--json", default=None, help="also write the numbers to this file")
    args = ap.parse_args()

    load0 = os.getloadavg()[0]
    ref = load_reference()
    de421 = model.de421_geocentric_states()
    nominal = model.nominal_start(model.GALILEO_RADIUS_M, model.GALILEO_THETA_DEG)
    terms = geocentric_states(PRESET_EPOCH_UTC).terms_km  # read once, outside every timing
    rps_once(terms, [1], args.rtol)  # warm-up

    ladder = []
    for rtol in LADDER:
        t, res = time_rps(terms, [1], rtol, max(3, args.repeats // 3))
        pos, rng = rps_errors(res, ref)
        ladder.append({"rtol": rtol, **t, "position_error_m": pos, "r_max_minus_r_min_error_m": rng})
    main_row, res, quad = rps_vs_real128(terms, args.rtol, nominal, de421, ref, args.heyoka_tol, args.repeats)
    pos, rng = rps_errors(res, ref)
    main_row.update({"rtol": args.rtol, "position_error_m": pos, "r_max_minus_r_min_error_m": rng})
    constellation, _ = time_rps(terms, range(1, 28), args.rtol, max(3, args.repeats // 3))
    enc = encke_alternated(terms, nominal, de421, ref, args.rtol, args.encke_rtol, args.heyoka_tol, args.repeats)
    f64 = timings._float64_heyoka(nominal, de421, ref)
    dop = timings._scipy_dop853(nominal, de421, ref)
    load1 = os.getloadavg()[0]

    rows = [
        (
            f"rps-rs DD Verner 9(8), dense output, rtol {args.rtol:g}",
            main_row,
            main_row["position_error_m"],
            main_row["r_max_minus_r_min_error_m"],
            f"{main_row['steps']} steps, {main_row['rhs_evals']} RHS",
        ),
        (
            f"heyoka real128 Taylor, tol {args.heyoka_tol}",
            quad,
            quad["position_error_m"],
            None,
            f"{quad['steps']} steps",
        ),
        (
            "heyoka float64 Taylor, default tol",
            f64,
            f64["position_error_m"],
            f64["r_max_minus_r_min_error_m"],
            f"{f64['steps']} steps",
        ),
        (
            f"SciPy DOP853 float64, rtol {dop['rtol']:g}, atol {dop['atol']:g}",
            dop,
            dop["position_error_m"],
            dop["r_max_minus_r_min_error_m"],
            f"{dop['steps']} steps, {dop['nfev']} RHS",
        ),
    ]
    print(f"machine: {machine()}; load average {load0:.1f} (start) / {load1:.1f} (end)")
    print(f"reference: heyoka real128 at tol {ref['tolerance']:g} (tests/reference_data/heyoka_orbits.json)\n")
    print(
        "| integrator (Galileo sat. 1, case all, 2 periods) | best wall (ms) | median wall (ms) | best CPU (ms) "
        "| position error at tau_end (m) | R_max-R_min error (m) | work |"
    )
    print("|---|---:|---:|---:|---:|---:|---|")
    for name, t, e, er, work in rows:
        er_s = "—" if er is None else f"{er:.2e}"
        print(
            f"| {name} | {t['wall_s'] * 1e3:.2f} | {t['wall_median_s'] * 1e3:.2f} | {t['cpu_s'] * 1e3:.2f} "
            f"| {e:.2e} | {er_s} | {work} |"
        )
    c = constellation
    print(
        f"| rps-rs, 27 Galileo satellites, rtol {args.rtol:g} | {c['wall_s'] * 1e3:.1f} "
        f"| {c['wall_median_s'] * 1e3:.1f} | {c['cpu_s'] * 1e3:.1f} | — | — | rayon, {os.cpu_count()} CPUs |"
    )
    print("\nrps-rs rtol ladder (satellite 1):\n")
    print("| rtol | steps | best wall (ms) | best CPU (ms) | position error (m) | R_max-R_min error (m) |")
    print("|---:|---:|---:|---:|---:|---:|")
    for r in ladder:
        print(
            f"| {r['rtol']:g} | {r['steps']} | {r['wall_s'] * 1e3:.2f} | {r['cpu_s'] * 1e3:.2f} "
            f"| {r['position_error_m']:.2e} | {r['r_max_minus_r_min_error_m']:.2e} |"
        )
    ratio = quad["wall_s"] / main_row["wall_s"]
    ratio_med = quad["wall_median_s"] / main_row["wall_median_s"]
    ratio_cpu = quad["cpu_s"] / main_row["cpu_s"]
    print(
        f"\nheyoka real128 / rps-rs (best wall): {ratio:.1f}x; median walls: {ratio_med:.1f}x; "
        f"best CPU: {ratio_cpu:.1f}x"
    )
    print(
        f"heyoka float64 / rps-rs: {f64['wall_s'] / main_row['wall_s']:.2f}x; "
        f"SciPy DOP853 / rps-rs: {dop['wall_s'] / main_row['wall_s']:.2f}x"
    )
    print(f"27 satellites / 1 satellite (rps-rs): {constellation['wall_s'] / main_row['wall_s']:.1f}x")
    ee, ed, eq = enc["encke"], enc["direct"], enc["real128"]
    print(f"\nIssue 13 (Encke), alternated in one loop, {args.repeats} rounds, best walls:\n")
    print("| integrator | rtol / tol | best wall (ms) | median wall (ms) | position error (m) | steps |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, row, tol in (
        ("rps-rs Encke (float64 stages, DD state)", ee, args.encke_rtol),
        ("rps-rs direct DD Verner 9(8)", ed, args.rtol),
        ("heyoka real128 Taylor", eq, args.heyoka_tol),
    ):
        print(
            f"| {name} | {tol} | {row['wall_s'] * 1e3:.2f} | {row['wall_median_s'] * 1e3:.2f} "
            f"| {row['position_error_m']:.2e} | {row['steps']} |"
        )
    print(
        f"\n27 satellites (Encke): {enc['encke27']['wall_s'] * 1e3:.2f} ms, one satellite "
        f"{enc['encke1']['wall_s'] * 1e3:.2f} ms\n"
    )
    print("| quantity | ours | peer | ratio | target | met |")
    print("|---|---|---|---:|---|---|")
    for r in pairing_rows(enc):
        print(f"| {r['quantity']} | {r['ours']} | {r['peer']} | {r['ratio']:.1f}x | {r['target']} | {r['met']} |")
    if args.json:
        out = {
            "encke_alternated": enc,
            "machine": machine(),
            "load_average": [load0, load1],
            "command": " ".join(sys.argv),
            "rps_rs": main_row,
            "rps_rs_ladder": ladder,
            "constellation": constellation,
            "heyoka_real128": quad,
            "heyoka_float64": f64,
            "scipy_dop853": dop,
            "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
