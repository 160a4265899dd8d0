#!/usr/bin/env python
"""Regenerate tests/reference_data/heyoka_orbits.json: the independent heyoka oracle.

The paper preset's perturbed satellite world lines (issue #3) integrated with
heyoka's Taylor method in real128 (113-bit) arithmetic, in the paper's joint
formulation (satellite and bodies together in proper time).  Nothing here is
shared with the Rust implementation; see scripts/heyoka_model.py.

Usage (from the repository root):
    python scripts/heyoka_reference.py [--out tests/reference_data/heyoka_orbits.json]
    python scripts/heyoka_reference.py --metric gcrs   # -> tests/reference_data/heyoka_gcrs_orbits.json

With ``--metric gcrs`` the satellite follows the geodesic of the GCRS metric of
IAU 2000 B1.3 (scripts/heyoka_model.py, ``build_gcrs_system``: the metric's
derivatives by heyoka's diff, geocentric satellite, the bodies moving with
it), for the Galileo radius and 5e4 km; the MPFR cross-check, the ephemeris
sensitivity and the timings are the paper metric's only.

Per orbit (Galileo satellite 1 and the 5e4, 1e5, 1.5e5 km radii) and case
(earth, moon, sun, moon+sun, j2, all) it records the geocentric state at
tau_end, u0 - gamma, R_max - R_min with the extrema's tau, and max |g(u,u)+1|;
each case is run at two tolerances and their difference is recorded.  The
"timings" section compares heyoka real128, heyoka float64 and SciPy DOP853
on Galileo satellite 1, case all.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import platform
import sys
import time

import mpmath as mp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import heyoka_model as model
import heyoka_runs as runs
import heyoka_timings as timings

#: The orbits of the GCRS reference (issue 12).
GCRS_ORBITS = ("galileo", "r50000km")
ORBITS = {
    "galileo": model.GALILEO_RADIUS_M,
    "r50000km": mp.mpf("5e7"),
    "r100000km": mp.mpf("1e8"),
    "r150000km": mp.mpf("1.5e8"),
}


def s40(x) -> str:
    """40 significant digits of an mpmath number."""
    return mp.nstr(mp.mpf(x), 40, strip_zeros=False, min_fixed=-(10**6), max_fixed=10**6) if x != 0 else "0"


def case_entry(nominal: dict, main: dict, check: dict) -> dict:
    c = model.C_M_PER_S
    f = main["final"]
    rng = main["r_max"] - main["r_min"]
    rng_check = check["r_max"] - check["r_min"]
    extrema = []
    for i, (tau, r, d_sgn) in enumerate(main["extrema"]):
        kind = {1: "min", -1: "max", 0: "start" if i == 0 else "end"}[d_sgn]
        extrema.append({"tau_s": float(tau / c), "tau_m_str": s40(tau), "r_m_str": s40(r), "kind": kind})
    values = sorted(r for _, r, _ in main["extrema"])
    u_diff = max(abs(a - b) for a, b in zip(f["u"], check["final"]["u"]))
    return {
        "gamma_str": s40(nominal["gamma"]),
        "omega_per_m_str": s40(nominal["omega_per_m"]),
        "tau_end_m_str": s40(nominal["tau_end_m"]),
        "tau_end_s": float(nominal["tau_end_m"] / c),
        "u0_str": s40(main["u0"]),
        "phi0_str": s40(main["phi0"]),
        "u0_minus_gamma": float(main["u0"] - nominal["gamma"]),
        "u0_minus_gamma_str": s40(main["u0"] - nominal["gamma"]),
        "state_tau_end": {
            "t_m": s40(f["t_m"]),
            "x_geo_m": [s40(v) for v in f["x_geo_m"]],
            "u": [s40(v) for v in f["u"]],
            "u_geo": [s40(v) for v in f["u_geo"]],
            "x_earth_m": [s40(v) for v in f["x_earth_m"]],
            "r_m": s40(f["r_m"]),
        },
        "r_max_m": float(main["r_max"]),
        "r_max_m_str": s40(main["r_max"]),
        "r_min_m": float(main["r_min"]),
        "r_min_m_str": s40(main["r_min"]),
        "r_max_minus_r_min_m": float(rng),
        "r_max_minus_r_min_m_str": s40(rng),
        "tau_r_max_s": float(main["tau_r_max"] / c),
        "tau_r_max_m_str": s40(main["tau_r_max"]),
        "tau_r_min_s": float(main["tau_r_min"] / c),
        "tau_r_min_m_str": s40(main["tau_r_min"]),
        "extrema": extrema,
        # how far the runner-up candidate is from the chosen extremum: when a
        # gap is below the accuracy the tau of that extremum is not defined
        "r_max_runner_up_gap_m": float(values[-1] - values[-2]),
        "r_min_runner_up_gap_m": float(values[1] - values[0]),
        "sampled_r_max_minus_r_min_m": float(main["sampled_r_max"] - main["sampled_r_min"]),
        "max_abs_constraint": main["max_abs_constraint"],
        "steps": main["steps"],
        "order": main["order"],
        "wall_s": main["wall_s"],
        "compile_s": main["compile_s"],
        "self_consistency": {
            "check_tol": float(check["tol"]),
            "position_diff_m": float(runs.position_difference_m(f, check["final"])),
            "t_diff_m": float(abs(f["t_m"] - check["final"]["t_m"])),
            "u_max_abs_diff": float(u_diff),
            "r_max_minus_r_min_diff_m": float(abs(rng - rng_check)),
        },
    }


def ephemeris_ulp_sensitivity(nominal: dict, de421: dict, ref: dict, tol: str) -> dict:
    """Change of the case-all result when one DE421 vector is scaled by (1 + 2^-52).

    Tells how much float64 rounding of the ephemeris (here or in another
    implementation) can move the satellite: position at tau_end and R range, metres.
    """
    quad = runs.FpType("real128")
    eps = mp.mpf(2) ** -52
    out = {}
    for body in ("moon", "sun"):
        for index, what in ((0, "position"), (1, "velocity")):
            perturbed = {b: (list(v[0]), list(v[1])) for b, v in de421.items()}
            perturbed[body][index][:] = [x * (1 + eps) for x in perturbed[body][index]]
            res = runs.run("all", nominal, perturbed, quad, tol=tol)
            out[f"{body}_{what}"] = {
                "position_diff_m": float(runs.position_difference_m(ref["final"], res["final"])),
                "r_max_minus_r_min_diff_m": float(abs((ref["r_max"] - ref["r_min"]) - (res["r_max"] - res["r_min"]))),
            }
    return out


def sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write(out: dict, path: str, started: float) -> int:
    """Write the reference file (with its total wall time); 0 for the exit status."""
    out["provenance"]["total_wall_s"] = time.perf_counter() - started
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as fh:
        json.dump(out, fh, indent=1)
        fh.write("\n")
    print(f"wrote {path} in {out['provenance']['total_wall_s']:.1f} s")
    return 0


def common_provenance(args, argv) -> dict:
    """Generator, command, date, versions, machine and tolerances of a reference file."""
    import heyoka
    import jplephem

    return {
        "generator": "scripts/heyoka_reference.py",
        "command": "python " + " ".join(["scripts/heyoka_reference.py"] + (argv or sys.argv[1:])),
        "generated_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "heyoka_version": heyoka.__version__,
        "jplephem_version": jplephem.__version__,
        "mpmath_version": mp.__version__,
        "python_version": platform.python_version(),
        "machine": f"{platform.machine()} {platform.system()} {os.cpu_count()} cpus",
        "fp_type": "real128",
        "precision_bits": 113,
        "tolerance": float(mp.mpf(args.tol)),
        "check_tolerance": float(mp.mpf(args.check_tol)),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--out", default=None, help="default tests/reference_data/heyoka_orbits.json (gcrs: heyoka_gcrs_orbits.json)"
    )
    ap.add_argument("--metric", choices=["paper", "gcrs"], default="paper", help="metric of the satellite geodesic")
    ap.add_argument("--tol", default="1e-32", help="heyoka real128 tolerance of the reference runs")
    ap.add_argument("--check-tol", default="1e-28", help="looser tolerance of the self-consistency runs")
    ap.add_argument("--mpfr-bits", type=int, default=160, help="MPFR precision of the cross-precision run")
    ap.add_argument("--no-timings", action="store_true", help="skip the timing comparison")
    args = ap.parse_args(argv)
    if args.out is None:
        name = "heyoka_orbits.json" if args.metric == "paper" else "heyoka_gcrs_orbits.json"
        args.out = os.path.join("tests", "reference_data", name)
    if args.metric == "gcrs":
        return main_gcrs(args, argv)

    import numpy
    import scipy

    started = time.perf_counter()
    de421 = model.de421_geocentric_states()
    quad = runs.FpType("real128")
    orbits = {}
    reference_all = None
    for key, radius in ORBITS.items():
        nominal = model.nominal_start(radius, model.GALILEO_THETA_DEG)
        cases = {}
        for case in model.CASES:
            main_run = runs.run(case, nominal, de421, quad, tol=args.tol)
            check_run = runs.run(case, nominal, de421, quad, tol=args.check_tol)
            cases[case] = case_entry(nominal, main_run, check_run)
            print(
                f"{key:10s} {case:9s} R_max-R_min = {cases[case]['r_max_minus_r_min_m']:.9f} m  "
                f"self-consistency {cases[case]['self_consistency']['position_diff_m']:.2e} m",
                flush=True,
            )
            if key == "galileo" and case == "all":
                reference_all = (nominal, main_run)
        orbits[key] = {
            "radius_m": float(radius),
            "theta_deg": 56.0,
            "psi_deg": 0.0,
            "a0_deg": 0.0,
            "satellite": 1,
            "cases": cases,
        }

    nominal, ref = reference_all
    mpfr = runs.run("all", nominal, de421, runs.FpType("mpfr", args.mpfr_bits), tol=mp.mpf(2) ** (-args.mpfr_bits + 8))
    cross_precision = {
        "case": "all",
        "orbit": "galileo",
        "mpfr_bits": args.mpfr_bits,
        "tol": float(mpfr["tol"]),
        "position_diff_m": float(runs.position_difference_m(ref["final"], mpfr["final"])),
        "r_max_minus_r_min_diff_m": float(abs((ref["r_max"] - ref["r_min"]) - (mpfr["r_max"] - mpfr["r_min"]))),
        "wall_s": mpfr["wall_s"],
    }
    print(f"MPFR {args.mpfr_bits}-bit cross-check: {cross_precision['position_diff_m']:.2e} m", flush=True)

    sensitivity = ephemeris_ulp_sensitivity(nominal, de421, ref, args.tol)
    timing = None if args.no_timings else timings.measure(nominal, de421, ref)

    out = {
        "description": "Independent heyoka (Taylor, real128) reference for the paper preset's perturbed "
        "world lines; satellite 1 of Galileo and the same angles at other radii.",
        "provenance": {
            **common_provenance(args, argv),
            "numpy_version": numpy.__version__,
            "scipy_version": scipy.__version__,
            "formulation": "joint system in proper time: satellite eqs. (41)-(44) + Newtonian bodies "
            "dx_P/dtau = v_P u0, dv_P/dtau = -sum GM_Q (x_P-x_Q)/|x_P-x_Q|^3 u0",
            "de421_file": "skyfield_data/data/de421.bsp",
            "de421_source": "skyfield-data package, read with jplephem (float64 Chebyshev, two-part JD)",
            "de421_sha256": sha256(model.de421_path()),
            "epoch_utc": model.EPOCH_UTC,
            "tdb_jd_two_part": [model.TDB_JD_WHOLE, model.TDB_JD_FRACTION],
            "extrema_method": "heyoka non-terminal event on (x-x_E).(u - v_E u0) = 0, R from dense output "
            "at the event, plus both end points",
            "constraint_sampling": "step ends and 16 dense-output points per step",
            "total_wall_s": time.perf_counter() - started,
        },
        "initial_bodies": {
            b: {"position_m": [s40(v) for v in de421[b][0]], "velocity_over_c": [s40(v) for v in de421[b][1]]}
            for b in ("moon", "sun")
        },
        "cross_precision_mpfr": cross_precision,
        "ephemeris_ulp_sensitivity": {
            "description": "Galileo case all: change when one DE421 vector is scaled by (1 + 2^-52)",
            **sensitivity,
        },
        "orbits": orbits,
    }
    if timing is not None:
        out["timings"] = timing
    return write(out, args.out, started)


def main_gcrs(args, argv) -> int:
    """The GCRS metric's reference: six cases at the Galileo radius and at 5e4 km."""
    started = time.perf_counter()
    de421 = model.de421_geocentric_states()
    quad = runs.FpType("real128")
    orbits = {}
    for key in GCRS_ORBITS:
        nominal = model.nominal_start(ORBITS[key], model.GALILEO_THETA_DEG)
        cases = {}
        for case in model.CASES:
            main_run = runs.run(case, nominal, de421, quad, tol=args.tol, metric="gcrs")
            check_run = runs.run(case, nominal, de421, quad, tol=args.check_tol, metric="gcrs")
            cases[case] = case_entry(nominal, main_run, check_run)
            print(
                f"gcrs {key:10s} {case:9s} R_max-R_min = {cases[case]['r_max_minus_r_min_m']:.9f} m  "
                f"self-consistency {cases[case]['self_consistency']['position_diff_m']:.2e} m  "
                f"max |g(u,u)+1| {cases[case]['max_abs_constraint']:.1e}",
                flush=True,
            )
        orbits[key] = {"radius_m": float(ORBITS[key]), "theta_deg": 56.0, "psi_deg": 0.0, "a0_deg": 0.0,
                       "satellite": 1, "cases": cases}  # fmt: skip
    out = {
        "description": "Independent heyoka (Taylor, real128) reference for the satellites' geodesics in the GCRS "
        "metric of IAU 2000 B1.3 (issue 12); satellite 1 of Galileo and the same angles at 5e4 km.",
        "provenance": {
            **common_provenance(args, argv),
            "formulation": "GCRS metric g00 = -1 + 2W - 2W^2, g0i = -4 W_i, gij = (1 + 2W) delta_ij, W = W_E + "
            "the tidal bracket of the case's Moon/Sun as written, W_i the Earth's spin dipole; Euler-Lagrange "
            "geodesic with every metric derivative by heyoka's diff (d/dT through the bodies' velocities), "
            "geocentric satellite; Newtonian bodies in proper time as in the paper's joint system",
            "de421_file": "skyfield_data/data/de421.bsp",
            "de421_sha256": sha256(model.de421_path()),
            "epoch_utc": model.EPOCH_UTC,
            "tdb_jd_two_part": [model.TDB_JD_WHOLE, model.TDB_JD_FRACTION],
            "extrema_method": "heyoka non-terminal event on x.u = 0 (geocentric), plus both end points",
            "constraint_sampling": "step ends and 16 dense-output points per step",
        },
        "orbits": orbits,
    }
    return write(out, args.out, started)


if __name__ == "__main__":
    raise SystemExit(main())
