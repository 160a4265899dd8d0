"""``report.md`` of a paper run: every figure embedded, every table with the paper's value beside ours.

Only results go in (no wall times or run/skip states, which live in
provenance.json), so an interrupted-and-resumed run writes the same report
as an uninterrupted one.
"""

from __future__ import annotations

from . import appendix_a
from . import claims as paper_claims

__all__ = ["paper_report"]

PAPER = "Puchades, Arnau & Fullana (2020)"
_PHASING_NOTE = (
    "The Galileo phasing a0 and the direction of motion are the preset's conventions (the paper does not give "
    "its a0, and its formulas read literally describe retrograde orbits), and the maps depend on both: where "
    "the satellites are at a given time decides the user-satellite geometry, hence J and Δ_d. So the maps "
    "cannot match the paper's pixel by pixel; compare ranges, orders of magnitude and trends."
)


_DIRECTIONS = {
    "paper": "emission coordinates from the nominal world lines, location from the perturbed ones, "
    "as the paper computes Δ_d",
    "receiver": "emission coordinates from the perturbed world lines, location from the nominal ones",
}


def _cell(text) -> str:
    """Text for a Markdown table cell (a bare | would end the cell)."""
    return str(text).replace("\\|", "|").replace("|", "\\|")


def _fmt(x, digits=4) -> str:
    return "n/a" if x is None else f"{x:.{digits}g}"


def _not_run(r) -> list[str]:
    return [f"Not run: {r.reason}.", ""]


def _appendix(r) -> list[str]:
    rows = [
        appendix_a.Row(d["key"], d["quantity"], d["unit"], d["ours"], d["paper_text"], d["note"])
        for d in r.data["rows"]
    ]
    return [
        "Recomputed from the preset constants at the paper's geometry: satellite at (29655.3, 0, 0) km, Moon at "
        "(-384402, 0, 0) km, Sun at (-1, 0, 0) AU. 'agrees' means ours, rounded to the paper's last printed "
        "digit, equals the printed value.",
        "",
        appendix_a.as_markdown(rows),
        "The paper's J2 formula (printed as an acceleration) is the gradient of its metric potential "
        "phi = 2 (w0 + wL), which is twice the physical acceleration; its printed -6.793e-5 m/s^2 is that "
        "gradient, not the acceleration (-3.405e-5 m/s^2).",
        "",
    ]


def _radial_note(row) -> str:
    paper = row["paper_spread_m"]
    if paper is None:
        return "no number in the paper (see the claims below)"
    if paper_claims.rounds_to_paper(row["spread_m"], paper):
        return "agrees to the paper's one significant digit"
    return (
        f"differs: ours rounds to {round(row['spread_m'], -len(str(int(paper))) + 1):g} m. The Sun's tide on "
        "the orbit depends on the orbit plane's orientation to the Sun at the epoch (the preset's "
        "conventions: retrograde formulas, a0 phasing), which the paper does not pin down"
    )


def _radial(r, motion: str = "") -> list[str]:
    refined = all(row.get("refined") for row in r.data["spread"])
    out = [
        "| case | R0 (km) | R_max - R_min, ours (m) | sampled curve (m) | paper (m) | note |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for row in r.data["spread"]:
        paper = "" if row["paper_spread_m"] is None else f"about {row['paper_spread_m']:g}"
        out.append(
            f"| {row['case']} | {row['radius_km']:g} | {row['spread_m']:.1f} | "
            f"{row.get('sampled_spread_m', row['spread_m']):.1f} | {paper} | {_radial_note(row)} |"
        )
    n = r.data["spread"][0].get("n_samples", "?") if r.data["spread"] else "?"
    out += [
        "",
        (
            "'ours' is the integrator's own refined extrema (R_max and R_min located on the dense output); "
            if refined
            else "'ours' is taken from the sampled curve (no refined extrema were supplied); "
        )
        + f"'sampled curve' is max - min over the {n} plotted points, which misses the true extrema by up to "
        "metres at the larger radii. The paper quotes rounded values ('around 600 m', 'about 2 km') read "
        "from its figures, for the Galileo radius only.",
        "",
    ]
    out += _claims(paper_claims.radial_claims(r.data["spread"]))
    for number, stem, title in r.data["figures"]:
        out += [f"![Fig. {number}: {title}](figures/{stem}.png)", "", f"*Fig. {number}: {title}{_motion(motion)}.*", ""]
    return out


def _claims(rows) -> list[str]:
    if not rows:
        return []
    out = [
        "Claims of the paper checked against these numbers:",
        "",
        "| claim | where | ours | verdict |",
        "|---|---|---|---|",
    ]
    out += ["| " + " | ".join(_cell(x) for x in row) + " |" for row in rows]
    return out + [""]


def _map_note(m) -> str:
    spec, s = m["spec"], m["summary"]
    jmed = m.get("abs_j_median")
    if spec.figure in (8, 9):
        if s["delta_d_km_median"] is not None and s["delta_d_km_median"] < 20:
            return "km order, as the paper says"
        return (
            f"much larger than 'a few km': |J| is about {_fmt(jmed, 2)} over the whole sphere (typical "
            "elsewhere: 1 to 2), i.e. the four satellites nearly on one circle of every user's sky at this "
            "time in our phasing"
        )
    if spec.radius_km == 15000.0:
        lo, hi = paper_claims.PAPER_FIG10_RANGE_15000_KM
        return (
            f"paper {lo:g} to {hi:g} km, ours {_fmt(s['delta_d_km_min'], 3)} to {_fmt(s['delta_d_km_max'], 3)} km: "
            "the same order of magnitude, ours shifted up; the values depend on where the satellites are at "
            "19 h, i.e. on the phasing and direction conventions"
        )
    grey = s.get("n_above_cutoff")
    return (
        f"paper: grey above {spec.cutoff_km:g} km, no range given; ours: {grey} grey pixels"
        if spec.cutoff_km is not None
        else ""
    )


def _motion(motion: str) -> str:
    return f" ({motion} constellation)" if motion else ""


def _maps(r, paper_ranges: dict, motion: str = "") -> list[str]:
    out = [
        "| map | t (h) | R (km) | grey above (km) | Δ_d min (km) | median | max | median \\|J\\| | "
        "other root admissible | no real solution | failed | paper | note |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|",
    ]
    for m in r.data["maps"]:
        spec, s = m["spec"], m["summary"]
        cut = "" if spec.cutoff_km is None else f"{spec.cutoff_km:g}"
        out.append(
            f"| {spec.key} | {spec.t_hours:g} | {spec.radius_km:g} | {cut} | {_fmt(s['delta_d_km_min'])} | "
            f"{_fmt(s['delta_d_km_median'])} | {_fmt(s['delta_d_km_max'])} | {_fmt(m.get('abs_j_median'), 3)} | "
            f"{s['n_other_root_admissible']} | {s['n_no_real_solution']} | {s['n_failed']} | "
            f"{paper_ranges.get(spec.radius_km, '')} | {_cell(_map_note(m))} |"
        )
    out += ["", _PHASING_NOTE, ""]
    for m in r.data["maps"]:
        spec = m["spec"]
        out += [
            f"![{spec.key}]({m['png']})",
            "",
            f"*Fig. {spec.figure}: Δ_d at t = {spec.t_hours:g} h on the "
            f"{spec.radius_km:g} km sphere{_motion(motion)}.*",
            "",
        ]
    return out


def _fig11(r, motion: str = "") -> list[str]:
    d = r.data
    return [
        "| quantity | ours | paper |",
        "|---|---:|---:|",
        f"| HEALPix pixel (RING) | {d['pixel']} | not given |",
        f"| Δ_d (km) | {d['delta_d_km']:.4g} | 'one of the greatest' |",
        f"| J | {d['jacobian']:.3g} | {d['paper_jacobian']:.2g} |",
        f"| V_T (tetrahedron of unit vectors) | {d['tetra_volume_figure']:.3g} | not given |",
        f"| V_T / (\\|J\\| / 6) | {d['tetra_volume_figure'] / (abs(d['jacobian']) / 6):.4f} | 1 (V_T = \\|J\\|/6) |",
        "",
        "J differs because the user differs: ours is the largest-Δ_d pixel of our own 3e4 km map, whose "
        "satellite positions at 19 h follow the preset's phasing and direction conventions; the paper's user "
        "(pixel not given) is 'one of the greatest' of its map. Both are small against the |J| of 1 to 2 "
        "typical at R_earth, which is what the figure is meant to show. The paper's relation V_T = |J|/6 "
        "holds for ours (row above).",
        "",
        "Both J and V_T are near zero where the four satellite directions lie close to one circle of the user's "
        "celestial sphere; that is where the four circles through each triple nearly coincide.",
        "",
        "![Fig. 11](figures/fig11_celestial_sphere.png)",
        "",
        "*Fig. 11: satellites (black), user at the origin (blue cross), circles through each triple and their "
        f"centres (red, blue, green, purple){_motion(motion)}.*",
        "",
    ]


def paper_report(reports, config, description: str = "", motion: str = "", extra=None) -> str:
    """The Markdown report of a paper run from its :class:`~rps_rs.paper.pipeline.StageReport` list.

    ``extra``: Markdown lines of further sections appended after the paper's (e.g.
    :func:`rps_rs.paper.gcrs_section.section_lines`), or None.
    """
    lines = [
        f"# {PAPER}, reproduced with rps-rs",
        "",
        f"Satellites {', '.join(str(s) for s in config.satellites)}, perturbation case `{config.case}`, "
        f"direction `{config.direction}` ({_DIRECTIONS.get(config.direction, '')}), "
        f"HEALPix Nside {config.nside} (RING). Versions, git commit, parameters "
        "and wall times per stage: `provenance.json`.",
        "",
    ]
    if description:
        lines += [description, ""]
    if motion:
        lines += [
            f"Direction of motion: every figure here (Figs. 1-6, 8-11) uses the {motion} constellation "
            "(`rps-rs paper --prograde` for the other); the Appendix A table is a static geometry and does "
            "not depend on it.",
            "",
        ]
    lines += [
        "Claims about the maps are checked with stated thresholds: 'km order' means a median below 20 km, "
        "'almost alike' a correlation of log Δ_d above 0.7, 'J ≈ 0' a smallest |J| below 0.2 (against "
        "1 to 2 typical at R_earth).",
        "",
    ]
    lines += ["| stage | state |", "|---|---|"]
    for r in reports:
        state = "complete" if r.state in ("done", "skipped") else f"not run: {r.reason}"
        lines.append(f"| {r.title} | {state} |")
    lines.append("")
    t19_ranges = {15000.0: "0.2 to 10.1 km"}
    earth_ranges = {6378.137: "'a few km' (text)"}
    for r in reports:
        lines += [f"## {r.title}", ""]
        if r.state == "not run":
            lines += _not_run(r)
        elif r.name == "appendix-a":
            lines += _appendix(r)
        elif r.name == "radial-figures":
            lines += _radial(r, motion)
        elif r.name in ("maps-earth", "maps-t19"):
            lines += _maps(r, t19_ranges if r.name == "maps-t19" else earth_ranges, motion)
            if r.name == "maps-t19":
                earth = next((x for x in reports if x.name == "maps-earth" and x.state != "not run"), None)
                lines += _claims(
                    paper_claims.map_claims(
                        [] if earth is None else earth.data["maps"],
                        r.data["maps"],
                        None if earth is None else earth.data.get("corr_log_d_11h_25h"),
                    )
                )
        elif r.name == "fig11":
            lines += _fig11(r, motion)
    if extra:
        lines = [*lines, *extra]
    return "\n".join(lines).rstrip() + "\n"
