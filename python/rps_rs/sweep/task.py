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

__all__ = ["map_task"]


@functools.lru_cache(maxsize=4)
def _store(config: SweepConfig, path: str, token: str) -> SweepStore:
    """This run's store, opened once per worker process and run."""
    return SweepStore(Path(path), config)


def map_task(config: SweepConfig, spec: MapSpec, lines, path: Optional[str], token: Optional[str]) -> dict:
    """Compute one map; write and mark it here if this process sees the run's store.

    Parameters
    ----------
    config, spec, lines
        As :func:`rps_rs.sweep.worker.compute_map`.
    path : str or None
        The store as the driver names it (None: never write here).
    token : str or None
        The run's token (:meth:`SweepStore.begin_run`).

    Returns
    -------
    dict
        ``compute_s`` and ``write_s`` (seconds in this task), and either ``marker`` (written here:
        index, coords, SHA-256 per variable) or ``arrays`` (not written: the driver writes them).
    """
    t0 = time.perf_counter()
    arrays = compute_map(config, spec, lines)
    t1 = time.perf_counter()
    if path is None or token is None or not (store := _store(config, path, token)).in_run(token):
        return {"arrays": arrays, "compute_s": t1 - t0, "write_s": 0.0}
    marker = store.write_map(spec, arrays, run=token)
    return {"marker": marker, "compute_s": t1 - t0, "write_s": time.perf_counter() - t1}
