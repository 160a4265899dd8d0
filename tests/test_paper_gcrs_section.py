"""The report section "The paper's model and the GCRS metric" of ``rps-rs paper`` (issue 12).

Oracles: every orbit number of the section is the one :func:`integrate_orbits` gives for that case
and metric (a separate call); the GCRS map behind the difference figure is the one the map pipeline
computes with the GCRS world lines (a separate ``uerror_map``), so the section's map statistics and
differences follow from the two maps' files; the section's S-error numbers are those of a separate
``uerror_map(quantity="s-error")`` on the GCRS world lines; the section is appended and everything before it is the
paper model's report (the same lines as a run without it). Nside 2, one map, to stay fast.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from rps_rs.maps import pipeline as maps
from rps_rs.maps.solvers import MAP_STATUS_CODES, RealSolvers
from rps_rs.paper import gcrs_section
from rps_rs.paper import pipeline as paper
from rps_rs.worldlines.metric import metric_choice
from rps_rs.worldlines.orbits import CASES, integrate_orbits

CONFIG = paper.PaperConfig(nside=2, earth_times_h=(), t19_spheres=((15000.0, None),), radial_figures=(), pdf=False)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("paper")
    paper.run_paper(d, paper.PaperSolvers.from_real(RealSolvers()), CONFIG, progress=False)
    return d


def test_section_orbit_numbers_are_integrate_orbits_own(run):
    data = json.loads((run / "tables/gcrs_metric.json").read_text())
    assert [r["case"] for r in data["orbits"]] == list(CASES)
    for row in data["orbits"]:
        for metric in ("paper", "gcrs"):
            s = integrate_orbits([1], case=row["case"], metric=metric).summary(0)
            for key in ("r_max_minus_r_min_m", "u0_minus_gamma", "max_abs_constraint"):
                assert row[f"{key}_{metric}"] == s[key], (row["case"], metric, key)
    text = (run / "report.md").read_text()
    all_row = next(r for r in data["orbits"] if r["case"] == "all")
    assert f"| all | {all_row['r_max_minus_r_min_m_paper']:.4f} | {all_row['r_max_minus_r_min_m_gcrs']:.4f} |" in text


def test_section_map_is_the_map_pipelines_gcrs_map(run, tmp_path):
    gcrs = dataclasses.replace(RealSolvers(), metric=metric_choice("gcrs"))
    m = maps.uerror_map(
        2, 15000.0, 19.0, (2, 5, 20, 23), "all", "paper", None, tmp_path / "g", gcrs.compute,
        build_worldlines=gcrs.build_worldlines, codes=MAP_STATUS_CODES,
    )  # fmt: skip
    d_gcrs = np.load(m.out_dir / "delta_d_m.npy")
    d_paper = np.load(run / "maps" / "t19_r15000km" / "delta_d_m.npy")
    data = json.loads((run / "tables/gcrs_metric.json").read_text())["map"]
    assert data["median_km_gcrs"] == float(np.nanmedian(d_gcrs) / 1000.0)
    assert data["max_abs_difference_m"] == float(np.nanmax(np.abs(d_gcrs - d_paper)))
    assert data["max_abs_difference_m"] > 0.0
    assert (run / gcrs_section.FIGURE).stat().st_size > 0


def test_section_s_error_is_the_map_pipelines_s_error_map(run, tmp_path):
    gcrs = dataclasses.replace(RealSolvers(), metric=metric_choice("gcrs"))
    m = maps.uerror_map(
        2, 15000.0, 19.0, (2, 5, 20, 23), "all", "paper", None, tmp_path / "s", gcrs.compute,
        build_worldlines=gcrs.build_worldlines, codes=MAP_STATUS_CODES, quantity="s-error",
    )  # fmt: skip
    s_err = np.load(m.out_dir / "delta_d_m.npy")
    data = json.loads((run / "tables/gcrs_metric.json").read_text())["s_error"]
    assert data["median_mm"] == float(np.nanmedian(s_err) * 1000.0)
    assert data["max_mm"] == float(np.nanmax(s_err) * 1000.0)
    # the Earth's Shapiro delay is 14-20 mm from the ground to Galileo; the S-error is of its size, not zero
    assert 1.0 < data["median_mm"] < 200.0
    assert (run / gcrs_section.S_ERROR_FIGURE).stat().st_size > 0
    assert "S-error" in (run / "report.md").read_text()


def test_section_is_appended_to_the_paper_models_report(run, tmp_path):
    bare = dataclasses.replace(paper.PaperSolvers.from_real(RealSolvers()), orbit_summary=None)
    paper.run_paper(tmp_path / "bare", bare, CONFIG, progress=False)
    without = (tmp_path / "bare" / "report.md").read_text()
    with_section = (run / "report.md").read_text()
    head, sep, tail = with_section.partition(f"\n## {gcrs_section.TITLE}\n")
    assert sep and head.rstrip() == without.rstrip()
    assert "u0 − γ" in tail and "gcrs_delta_d_difference.png" in tail
    assert "gcrs-metric" not in (run / "provenance.json").read_text()
