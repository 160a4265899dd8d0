"""Alternated timing of ours and a peer in one process (best of N), and the row it gives.

The machines are shared and their speed swings within minutes, so a figure
is only ever a ratio of ours and the peer timed turn about in one run.
"""

from __future__ import annotations

import platform
import re
import time
from typing import Callable


def alternated(ours: Callable[[], object], peer: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Best wall seconds of ``ours`` and of ``peer``, called in turn ``repeats`` times (after one warm-up each)."""
    ours()
    peer()
    best_ours = best_peer = float("inf")
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        ours()
        t1 = time.perf_counter()
        peer()
        t2 = time.perf_counter()
        best_ours, best_peer = min(best_ours, t1 - t0), min(best_peer, t2 - t1)
    return best_ours, best_peer


def row(quantity: str, ours: str, peer: str, ratio: float, target: str, met: bool) -> dict:
    """One row of the runner's table (see :mod:`benchmarks.table`)."""
    return {"quantity": quantity, "ours": ours, "peer": peer, "ratio": ratio, "target": target, "met": bool(met)}


def speedup_row(quantity: str, ours_s: float, peer_s: float, per: float, unit: str, target: float) -> dict:
    """A row whose ratio is peer / ours (ours faster when > 1), met when the ratio reaches ``target``;
    times are shown divided by ``per`` (e.g. per user) in ``unit`` ("us" or "ms")."""
    scale = {"us": 1e6, "ms": 1e3, "s": 1.0}[unit]
    ratio = peer_s / ours_s
    ours, peer = f"{ours_s / per * scale:.3g} {unit}", f"{peer_s / per * scale:.3g} {unit}"
    return row(f"{quantity} (peer/ours)", ours, peer, ratio, f"≥ {target:g}×", ratio >= target)


def cpu_model() -> str:
    """The CPU's model name (Linux), else what the platform module knows."""
    try:
        with open("/proc/cpuinfo") as f:
            found = re.search(r"^model name\s*:\s*(.+)$", f.read(), re.MULTILINE)
    except OSError:
        found = None
    return found.group(1).strip() if found else (platform.processor() or platform.machine())
