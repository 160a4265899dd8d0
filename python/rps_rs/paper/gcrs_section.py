"""The report section "The paper's model and the GCRS metric" (issue 12).

Beside every number of the paper's model (``metric="paper"``) the same number in the GCRS metric
of IAU 2000 B1.3: R_max - R_min of Galileo satellite 1 for the six cases, the clock rate u0 - gamma
and the constraint drift max |g(u,u) + 1| (the runs are the radial stage's own for the paper's
metric, cached, plus six GCRS orbits), and the 19 h / 15 000 km Delta_d map of the paper's four
satellites in both metrics with a figure of their difference (the paper-metric map is the
``maps-t19`` stage's file; the GCRS map is computed here, a few hundred ms at Nside 16), and on
the same GCRS world lines the S-error map: the Delta_d of receivers that locate themselves with
Minkowski light from emission coordinates made with the Earth's Shapiro delay.

Files (new, in their own stage ``gcrs-metric``): ``tables/gcrs_metric.json``,
``figures/gcrs_delta_d_difference.png`` and ``figures/gcrs_s_error.png``. The stage is not part of
``provenance.json``'s stage list, so every file of the paper's model keeps its bytes; ``report.md``
only gains the section.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..io import stages
from ..maps import files, users
from ..positioning.light import light_model
from ..worldlines.orbits import CASES
from . import style

__all__ = ["STAGE", "TITLE", "FIGURE", "S_ERROR_FIGURE", "run_gcrs_stage", "section_lines"]

STAGE = "gcrs-metric"
TITLE = "The paper's model and the GCRS metric"
FIGURE = "figures/gcrs_delta_d_difference.png"
S_ERROR_FIGURE = "figures/gcrs_s_error.png"
#: The map of the comparison: the paper's Fig. 10 sphere.
T_HOURS, RADIUS_KM = 19.0, 15000.0


def run_gcrs_stage(job, config, orbit_summary: Callable, build_gcrs_worldlines: Callable, compute: Callable, tag):
    """Compute (or reuse) the comparison; its data dict, or None without the paper's 19 h / 15 000 km map.

    Parameters
    ----------
    job : rps_rs.io.stages.JobDir
        The paper's output directory.
    config : rps_rs.paper.pipeline.PaperConfig
    orbit_summary : callable
        ``orbit_summary(case, metric) -> dict``: :meth:`~rps_rs.worldlines.orbits.OrbitResult.summary` of
        Galileo satellite 1.
    build_gcrs_worldlines, compute : callable
        As the map pipeline's, with GCRS world lines.
    tag : str
        Identifies the solvers in the stage manifest.
    """
    spec = next((s for s in config.maps() if s.t_hours == T_HOURS and s.radius_km == RADIUS_KM), None)
    if spec is None or not (job.path / "maps" / spec.key / "delta_d_m.npy").exists():
        return None
    paper_map = job.path / "maps" / spec.key / "delta_d_m.npy"
    params = {"map": stages.sha256_file(paper_map), "solver": tag, "case": config.case, "direction": config.direction}
    params["s_error"] = "shapiro earth"

    def body(st):
        rows = []
        for case in CASES:
            p, g = orbit_summary(case, "paper"), orbit_summary(case, "gcrs")
            rows.append({"case": case, **{f"{k}_{m}": s[k] for m, s in (("paper", p), ("gcrs", g)) for k in _KEYS}})
        crowd = users.healpix_users(config.nside, RADIUS_KM * 1000.0, T_HOURS)
        lines = build_gcrs_worldlines(satellites=tuple(config.satellites), case=config.case, t_hours=T_HOURS)
        d_gcrs = np.asarray(compute(crowd.events_dd, lines, config.direction)["delta_d_m"], dtype=np.float64)
        d_paper = np.load(paper_map)
        s_err = compute(crowd.events_dd, lines, config.direction, quantity="s-error", light=light_model("shapiro"))
        s_err = np.asarray(s_err["delta_d_m"], dtype=np.float64)
        diff = d_gcrs - d_paper
        where = (
            f"t = {T_HOURS:g} h   R = {RADIUS_KM:g} km   satellites "
            f"{', '.join(str(s) for s in config.satellites)}   case {config.case}"
        )
        _write_map(st, FIGURE, diff, f"Δ_d(GCRS) − Δ_d(paper) (m)   {where}", "m")
        _write_map(st, S_ERROR_FIGURE, s_err * 1000.0, f"S-error Δ_d, GCRS, Earth's Shapiro delay (mm)   {where}", "mm")
        st.write_json(
            "tables/gcrs_metric.json",
            {
                "orbits": rows,
                "map": {
                    "t_hours": T_HOURS,
                    "radius_km": RADIUS_KM,
                    "nside": config.nside,
                    **{f"{q}_km_{m}": _stat(d, q) for m, d in (("paper", d_paper), ("gcrs", d_gcrs)) for q in _STATS},
                    "max_abs_difference_m": float(np.nanmax(np.abs(diff))),
                    "median_abs_difference_m": float(np.nanmedian(np.abs(diff))),
                },
                "s_error": {
                    "light": "shapiro",
                    "shapiro_bodies": "earth",
                    **{f"{q}_mm": float(f(s_err) * 1000.0) for q, f in _S_STATS},
                },
            },
        )

    job.run_stage(STAGE, params, body)
    import json

    return json.loads((job.path / "tables/gcrs_metric.json").read_text())


def _write_map(st, name: str, values, title: str, unit: str) -> None:
    with style.figure_style():
        fig, _ = files.mollweide_figure(values, title=title, unit=unit)
        try:
            st.write(name, lambda tmp: style.save_png(fig, tmp))
        finally:
            style.pyplot().close(fig)


_KEYS = ("r_max_minus_r_min_m", "u0_minus_gamma", "max_abs_constraint")
_S_STATS = (("min", np.nanmin), ("median", np.nanmedian), ("max", np.nanmax))
_STATS = ("median", "max")


def _stat(d_m, q: str) -> float:
    f = np.nanmedian if q == "median" else np.nanmax
    return float(f(d_m) / 1000.0)


def section_lines(data) -> list[str]:
    """The Markdown section (heading included) from :func:`run_gcrs_stage`'s data."""
    lines = [f"## {TITLE}", ""]
    if data is None:
        return lines + [f"*Not run: no complete {T_HOURS:g} h / {RADIUS_KM:g} km map of the paper's model.*", ""]
    lines += [
        "The same satellites, cases, constants, start and span in the GCRS metric of IAU 2000 Resolution B1.3 "
        "(`--metric gcrs`: the bodies' exact tidal potentials, their time dependence, the Earth's spin), "
        "each number beside the paper's model's. Galileo satellite 1, two periods:",
        "",
        "| case | R_max − R_min (m), paper | GCRS | u0 − γ, paper | GCRS | max abs(g(u,u)+1), paper | GCRS |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in data["orbits"]:
        lines.append(
            f"| {r['case']} | {r['r_max_minus_r_min_m_paper']:.4f} | {r['r_max_minus_r_min_m_gcrs']:.4f} | "
            f"{r['u0_minus_gamma_paper']:.3e} | {r['u0_minus_gamma_gcrs']:.3e} | "
            f"{r['max_abs_constraint_paper']:.1e} | {r['max_abs_constraint_gcrs']:.1e} |"
        )
    m = data["map"]
    lines += [
        "",
        "u0 − γ is the clock rate the start adds to the nominal world line: the paper's full solar potential "
        "gives 1.0e-8 with the Sun on, the GCRS metric only the Earth's J2 and the tides. g(u,u) + 1 drifts in "
        "the paper's model with the moving bodies' potentials treated as static; in the GCRS metric it is a "
        "first integral and stays at double-double rounding.",
        "",
        f"Δ_d map at t = {m['t_hours']:g} h on the {m['radius_km']:g} km sphere (Nside {m['nside']}): median "
        f"{m['median_km_paper']:.4f} km (paper's model) and {m['median_km_gcrs']:.4f} km (GCRS), largest "
        f"{m['max_km_paper']:.4f} km and {m['max_km_gcrs']:.4f} km; the two maps differ by "
        f"{m['median_abs_difference_m']:.3g} m (median) and at most {m['max_abs_difference_m']:.3g} m:",
        "",
        f"![Δ_d(GCRS) − Δ_d(paper)]({FIGURE})",
        "",
    ]
    if "s_error" in data:
        e = data["s_error"]
        lines += [
            "The S-error on the same sphere and GCRS world lines: receivers that locate themselves with Minkowski "
            "light (the paper's TX) from emission coordinates made with the Earth's Shapiro delay "
            f"(`rps-rs map --quantity s-error --metric gcrs`): Δ_d from {e['min_mm']:.1f} mm to {e['max_mm']:.1f} mm, "
            f"median {e['median_mm']:.1f} mm. The paper's model has no Shapiro delay (its S-error is 0 by "
            "construction); a delay common to the four satellites would only shift the located time, so the "
            "position error comes from the differences between the four delays, amplified by the geometry:",
            "",
            f"![S-error]({S_ERROR_FIGURE})",
            "",
        ]
    return lines
