"""The benchmark runner's table (``python -m benchmarks``) on fake rows: no timing, no benchmark run.

Oracle: the rows themselves; every cell must appear in its column, notes
below the table, and a malformed row is refused with its name.
"""

from __future__ import annotations

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.runner import module_names
from benchmarks.table import COLUMNS, markdown
from benchmarks.timing import speedup_row

ROWS = [
    {"quantity": "XT + TX per user", "ours": "0.4 us", "peer": "1.6 us", "ratio": 4.0, "target": "≥ 3×", "met": True},
    {"quantity": "map a|b", "ours": "2 us", "peer": "1 us", "ratio": 2.0, "target": "≤ 1.2×", "met": False},
    {"quantity": "bench_orbit", "note": "not importable (No module named 'heyoka')"},
]


def test_table_has_one_line_per_row_and_the_header_facts():
    text = markdown(ROWS, {"commit": "abc1234", "CPU": "Test CPU"})
    lines = text.splitlines()
    assert "- commit: abc1234" in lines and "- CPU: Test CPU" in lines
    head = next(i for i, s in enumerate(lines) if s.startswith("| quantity"))
    assert lines[head] == "| " + " | ".join(COLUMNS) + " |"
    body = lines[head + 2 : head + 4]
    assert body[0] == "| XT + TX per user | 0.4 us | 1.6 us | 4× | ≥ 3× | yes |"
    assert body[1] == "| map a\\|b | 2 us | 1 us | 2× | ≤ 1.2× | no |"
    assert "- bench_orbit: not importable (No module named 'heyoka')" in lines


def test_an_information_row_shows_no_verdict():
    text = markdown([dict(ROWS[0], target="— (per core)", met=None)], {})
    assert "| XT + TX per user | 0.4 us | 1.6 us | 4× | — (per core) | — |" in text.splitlines()


def test_malformed_rows_are_refused_by_name():
    with pytest.raises(ValueError, match="'broken'.*missing keys"):
        markdown([{"quantity": "broken", "ours": "1 s"}], {})
    with pytest.raises(ValueError, match="met must be a bool"):
        markdown([dict(ROWS[0], met="yes")], {})


def test_speedup_row_is_peer_over_ours_per_element():
    row = speedup_row("x", ours_s=1e-3, peer_s=4e-3, per=1000, unit="us", target=3.0)
    assert row["ratio"] == pytest.approx(4.0)
    assert (row["ours"], row["peer"], row["met"]) == ("1 us", "4 us", True)


def test_modules_are_found_by_name():
    names = module_names()
    assert "bench_positioning" in names and all(n.startswith("bench_") for n in names)
