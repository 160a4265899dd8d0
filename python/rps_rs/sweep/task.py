"""One map as a Dask task: computed on the worker, written there when the worker sees the store.

:func:`map_task` computes a map (:func:`rps_rs.sweep.worker.compute_map`) and,
if the worker can see this run's store, writes its chunks whole, reads them
back, verifies them and writes the marker itself
(:meth:`rps_rs.sweep.store.SweepStore.write_map`); the driver then receives
only a small result (the marker's digests and the task's timings), never the
arrays. "Sees this run's store" means the run's token file
(:meth:`~rps_rs.sweep.store.SweepStore.begin_run`) exists in the store
directory as the worker sees it: true for workers on the driver's machine or
on a shared file system, false for workers on other machines without one
(or a different directory of the same name there). Those return the arrays,
and the driver writes them, as before workers wrote.

:func:`maps_task` runs several maps of one world-line key in one task, one after
the other: Dask's cost per task (scheduling, the result's round trip, the
driver's bookkeeping, ~4 ms of the driver's CPU on the cores the workers share
on one machine) is then paid once for the batch. The maps and their chunks are
those of one task per map.

Every map's chunks are distinct, so workers never write the same chunk, except
a task Dask reruns after its worker died: the rerun writes the chunks whole
again (the same bytes) before it writes the marker.
"""

from __future__ import annotations

import functools
import time
from pathlib import Path
from typing import Optional

from .config import SweepConfig
from .grid import MapSpec
from .store import SweepStore
from .worker import compute_map

__all__ = ["map_task", "maps_task"]


@functools.lru_cache(maxsize=4)
def _store(config: SweepConfig, path: str, token: str) -> SweepStore:
    """This run's store, opened once per worker process and run."""
    return SweepStore(Path(path), config)


def map_task(
    config: SweepConfig, spec: MapSpec, lines, path: Optional[str], token: Optional[str], ready: Optional[str] = None
) -> dict:
    """Compute one map; write and mark it here if this process sees the run's store.

    Parameters
    ----------
    config, spec, lines
        As :func:`rps_rs.sweep.worker.compute_map`.
    path : str or None
        The store as the driver names it (None: never write here).
    token : str or None
        The run's token (:meth:`SweepStore.begin_run`).
    ready : str or None
        The name of the Dask event that says the store exists (see :func:`maps_task`).

    Returns
    -------
    dict
        ``compute_s`` and ``write_s`` (seconds in this task), and either ``marker`` (written here:
        index, coords, SHA-256 per variable) or ``arrays`` (not written: the driver writes them).
    """
    return maps_task(config, (spec,), lines, path, token, ready)[0]


def _deliver(config: SweepConfig, spec: MapSpec, arrays: dict, compute_s: float, path, token) -> dict:
    """Write and mark a computed map if this process sees the run's store, else hand its arrays back."""
    t = time.perf_counter()
    if path is None or token is None or not (store := _store(config, path, token)).in_run(token):
        return {"arrays": arrays, "compute_s": compute_s, "write_s": 0.0}
    marker = store.write_map(spec, arrays, run=token)
    return {"marker": marker, "compute_s": compute_s, "write_s": time.perf_counter() - t}


#: Seconds a worker waits for the driver's word that the store exists, then it looks for the run's token file
#: itself (and, not seeing it, hands the arrays back): the store takes well under a second to create, and a
#: driver that died meanwhile holds a worker's thread no longer than this.
READY_TIMEOUT_S = 60.0
_READY: set = set()  # events seen set, in this process


def _is_ready(event: str) -> bool:
    """True once the driver has set the Dask event ``event`` (asked until it has, then remembered)."""
    if event not in _READY:
        from distributed import Event

        if Event(event).is_set():
            _READY.add(event)
    return event in _READY


def _wait_ready(event: str) -> None:
    """Wait until the driver has set the Dask event ``event`` (at most :data:`READY_TIMEOUT_S`)."""
    if event not in _READY:
        from distributed import Event

        if Event(event).wait(READY_TIMEOUT_S):
            _READY.add(event)


def maps_task(
    config: SweepConfig, specs: tuple, lines, path: Optional[str], token: Optional[str], ready: Optional[str] = None
) -> list:
    """:func:`map_task`'s result for each map of ``specs`` (maps sharing ``lines``), in order, in a list.

    ``ready``: the Dask event the driver sets once the store and the run's token file exist (None: they
    already did when the task was submitted). Maps computed before it is set are kept and written as
    soon as it is (the task computes on meanwhile), at the latest after the batch's last map.
    """
    results: list = [None] * len(specs)
    kept: list = []  # (index, arrays, compute_s) computed before the store was ready
    for i, spec in enumerate(specs):
        t0 = time.perf_counter()
        arrays = compute_map(config, spec, lines)
        kept.append((i, arrays, time.perf_counter() - t0))
        if ready is None or _is_ready(ready) or i == len(specs) - 1:
            if ready is not None:
                _wait_ready(ready)
            for j, a, c in kept:
                results[j] = _deliver(config, specs[j], a, c, path, token)
            kept.clear()
    return results
