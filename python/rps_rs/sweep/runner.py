"""Drive a sweep's maps through Dask distributed (or serially) into its Zarr store.

:func:`run_sweep` validates every map, checks the output path, connects to a
scheduler (or starts a :class:`distributed.LocalCluster` of worker processes),
then creates or reopens the store and submits the maps that are not yet done
and verified. The world lines of each key are one task
(:func:`rps_rs.sweep.worker.worldlines_of`), integrated once and shipped to
the workers whose maps need them; the maps of one key go to the workers in
batches, one task each (:func:`batches`, :func:`rps_rs.sweep.task.maps_task`:
a few tasks per worker, so that Dask's cost per task is paid per batch while
the workers stay evenly loaded, at most two per worker thread submitted at a
time). A task computes its maps and, on a worker that sees the store (its
machine or a shared file system), writes each map's chunks, reads them back,
verifies them and writes its marker last, returning only the markers; a
worker that does not see the store returns the arrays and this process
writes them. The store and its metadata are created here: an existing store
is opened and verified before any task (it decides what is pending), a new
one while the first maps compute (workers write only once it exists). Dask
retries a map whose worker died (``retries``); a map counts only
once its marker verifies, so Ctrl-C or a killed process leaves a store that a
rerun completes.
"""

from __future__ import annotations

import logging
import os
import re
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

from ..errors import ClusterError, OutputError
from ..io import outputs
from .config import SweepConfig
from .grid import expand
from .store import new_token, prepare_store
from .task import maps_task
from .worker import compute_map, plan_map, worldlines_of

__all__ = [
    "SweepRun",
    "run_sweep",
    "batches",
    "check_target",
    "validate_scheduler",
    "CONNECT_TIMEOUT_S",
    "RETRIES",
    "TASKS_PER_WORKER",
    "MAX_MAPS_PER_TASK",
    "IN_FLIGHT_PER_WORKER",
    "QUIET_INTERVALS",
    "local_cluster",
]

#: Seconds to wait for a scheduler before giving up.
CONNECT_TIMEOUT_S = 10.0
#: Times Dask reruns a map whose worker died or failed.
RETRIES = 3
#: Guides the maps per task (:func:`batches`): a task takes 1 / (TASKS_PER_WORKER * workers) of the maps left.
TASKS_PER_WORKER = 2
#: Maps in one task at most (a worker that dies loses at most this many maps' work).
MAX_MAPS_PER_TASK = 8
#: Tasks submitted ahead per worker: one running, one waiting on the worker; the next is submitted as one
#: ends, so the last tasks go to whichever worker is free (all at once, Dask shares them out by estimates
#: made before the first ends, and the workers ended ~0.09 s apart in a 1.1 s sweep).
IN_FLIGHT_PER_WORKER = 2
_ADDRESS = re.compile(r"^(tcp|tls)://[^\s:/]+:\d{1,5}$")


@dataclass(frozen=True)
class SweepRun:
    """What a sweep did.

    Attributes
    ----------
    path : pathlib.Path
        The store.
    n_maps : int
        Maps in the grid.
    n_computed : int
        Maps computed and written by this run.
    n_skipped : int
        Maps found complete and verified, not recomputed.
    n_worldline_sets : int
        World-line sets integrated for this run's maps (one per key; 0 when every map was done).
    dashboard : str or None
        The Dask dashboard's address, when there was one.
    wall_s : float
        Wall time of the run, s.
    compute_s : float
        Seconds spent computing this run's maps, summed over the maps (world lines not included).
    write_s : float
        Seconds spent writing, reading back, verifying and marking them, summed over the maps.
    """

    path: Path
    n_maps: int
    n_computed: int
    n_skipped: int
    n_worldline_sets: int
    dashboard: Optional[str]
    wall_s: float
    compute_s: float = 0.0
    write_s: float = 0.0


def validate_scheduler(address: str) -> str:
    """``tcp://HOST:PORT`` (or ``tls://``) unchanged; ValueError otherwise."""
    if not isinstance(address, str) or not _ADDRESS.match(address):
        raise ValueError(f"--scheduler {address!r}: expected an address tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786")
    port = int(address.rsplit(":", 1)[1])
    if not 1 <= port <= 65535:
        raise ValueError(f"--scheduler {address!r}: port {port} outside 1..65535")
    return address


def check_target(path) -> None:
    """Refuse, before any work, an output path that is a file or lies under one or an unwritable directory.

    Nothing is created. (The store's own content is checked by :func:`~rps_rs.sweep.store.prepare_store`.)

    Raises
    ------
    rps_rs.OutputError
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"store path {str(p)!r} is a file, not a directory: choose another --out")
    ancestor = p.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"cannot create store {str(p)!r}: {str(ancestor)!r} is a file, not a directory")
    target = p if p.is_dir() else ancestor
    if not os.access(target, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write store {str(p)!r}: {str(target)!r} is not writable")


def _dashboard_available() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


_TRIM = "MALLOC_TRIM_THRESHOLD_"
_ENVIRON_LOCK = threading.Lock()
#: Dask's periodic callbacks in a LocalCluster we start, where the user has not set them (default in the
#: comment). An idle 2-worker cluster spent 110-120 ms of CPU per second on them (the driver ~45: its
#: scheduler's and nannies' ticks, memory monitors and system monitor; each worker ~35), these intervals
#: 25-35 ms per second: ~4 % of a 2-core machine that the maps get back. They set how often Dask looks
#: (event-loop lag warnings, the dashboard's profile and system plots, the memory limits' checks: a worker
#: over its pause or terminate threshold is seen within 0.5 s instead of 0.1 s); no result depends on them.
QUIET_INTERVALS = {
    "distributed.admin.tick.interval": "500ms",  # 20ms: measures event-loop lag (warns past tick.limit, 3 s)
    "distributed.admin.system-monitor.interval": "2s",  # 500ms: CPU, memory, network for the dashboard
    "distributed.worker.profile.interval": "100ms",  # 10ms: the statistical profiler's samples
    "distributed.worker.memory.monitor-interval": "500ms",  # 100ms: worker and nanny memory checks
}
_TICK, _TICK_LIMIT = "distributed.admin.tick.interval", "distributed.admin.tick.limit"


def _quiet_intervals() -> dict:
    """:data:`QUIET_INTERVALS` for the keys the user has not set: absent from their Dask config files and
    ``DASK_*`` environment variables, and at Dask's default now (a ``dask.config.set`` to another value
    counts as set; one to the default value itself cannot be told apart). The tick is left alone when the
    user set its lag limit (a limit below 500 ms would warn on every tick)."""
    import dask

    defaults = dask.config.merge(*dask.config.defaults)
    users = dask.config.collect()  # the user's files and environment, without Dask's defaults
    missing = object()

    def untouched(key: str) -> bool:
        return dask.config.get(key, config=users, default=missing) is missing and dask.config.get(
            key
        ) == dask.config.get(key, config=defaults)

    chosen = {k: v for k, v in QUIET_INTERVALS.items() if untouched(k)}
    if not untouched(_TICK_LIMIT):
        chosen.pop(_TICK, None)
    return chosen


def local_cluster(
    workers: int, *, dashboard: bool, silence_logs: int = logging.ERROR, rust_threads: Optional[int] = None
):
    """A :class:`distributed.LocalCluster` of ``workers`` processes, one task thread each, and
    ``rust_threads`` threads in each one's Rust pool (``RAYON_NUM_THREADS``; None: the cores shared out;
    no result depends on it).

    Dask's nannies start their workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (to hand freed memory back
    to the system); setting it also turns off glibc's adaptive mmap threshold, so every array above
    128 KiB, of which a map makes dozens (a 12 288-user double-double column is 192 KiB), is mapped and
    unmapped each time and its pages zeroed again: ~1 ms of a ~28 ms map at Nside 32. These workers
    keep glibc's defaults, whatever this process's environment says (an earlier LocalCluster's nannies
    leave the variable in ``os.environ``, which spawned workers inherit): their memory is a few maps'
    arrays and the world lines. A worker Dask restarts later (after its process died) inherits this
    process's environment as it is then, and so do workers added by scaling the cluster; only their
    speed can differ, never a result.

    Dask's periodic callbacks run at :data:`QUIET_INTERVALS` in this cluster's scheduler, nannies and
    workers, unless the user's Dask config sets them (:func:`_quiet_intervals`); workers added later by
    scaling the cluster run at the user's intervals."""

    threads = max(1, (os.cpu_count() or 1) // workers) if rust_threads is None else rust_threads
    with _ENVIRON_LOCK:  # two clusters started at once must not restore the variable under each other
        return _spawn(workers, dashboard, silence_logs, threads)


def _spawn(workers: int, dashboard: bool, silence_logs: int, threads: int):
    """:func:`local_cluster` itself, the variable out of this process's environment while the workers spawn."""
    import dask
    from distributed import LocalCluster

    inherited = os.environ.pop(_TRIM, None)
    try:
        with dask.config.set({f"distributed.nanny.pre-spawn-environ.{_TRIM}": None, **_quiet_intervals()}):
            return LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0" if dashboard else None,
                silence_logs=silence_logs,
                env={"RAYON_NUM_THREADS": str(threads)},
            )
    finally:
        if inherited is not None:
            os.environ[_TRIM] = inherited


def _connect(scheduler: Optional[str], workers: int, timeout_s: float):
    """(client, cluster or None); ClusterError if the scheduler cannot be reached within ``timeout_s``."""
    from distributed import Client

    if scheduler is not None:
        try:
            return Client(scheduler, timeout=f"{timeout_s}s"), None
        except (OSError, TimeoutError) as exc:
            raise ClusterError(
                f"cannot reach the Dask scheduler {scheduler} within {timeout_s:g} s ({type(exc).__name__}); "
                f"start one with `dask scheduler` or leave out --scheduler; nothing was written"
            ) from None
    cluster = local_cluster(workers, dashboard=_dashboard_available())
    try:
        return Client(cluster), cluster
    except BaseException:
        cluster.close()
        raise


def _dashboard(client) -> Optional[str]:
    try:
        services = client.scheduler_info().get("services", {})
    except Exception:  # an informational call; no dashboard is shown if it fails
        return None
    return client.dashboard_link if "dashboard" in services else None


@outputs.signals_as_keyboard_interrupt()
def run_sweep(
    config: SweepConfig,
    out,
    *,
    scheduler: Optional[str] = None,
    workers: Optional[int] = None,
    overwrite: bool = False,
    connect_timeout_s: float = CONNECT_TIMEOUT_S,
    on_progress: Optional[Callable[[int, int], None]] = None,
    on_dashboard: Optional[Callable[[str], None]] = None,
) -> SweepRun:
    """Compute every map of ``config`` not yet in the store ``out`` and write it there.

    Parameters
    ----------
    config : SweepConfig
    out : str or pathlib.Path
        ``STORE.zarr`` (created, or reopened to resume).
    scheduler : str or None, optional
        ``tcp://HOST:PORT`` of a running Dask scheduler (None: a LocalCluster on this machine).
    workers : int or None, optional
        LocalCluster worker processes (None: the cores; 0: no Dask, every map in this process).
    overwrite : bool, optional
        Replace a store made from another config.
    connect_timeout_s : float, optional
        How long to wait for ``scheduler``.
    on_progress : callable or None, optional
        ``on_progress(done, total)`` after each map written (total: the maps to compute).
    on_dashboard : callable or None, optional
        Called once with the dashboard's address, when there is one.

    Returns
    -------
    SweepRun

    Raises
    ------
    ValueError
        Before any work: a bad map, a bad scheduler address or worker count, a store from another config.
    rps_rs.OutputError
        Before any work: an output path that is a file or cannot be written.
    rps_rs.ClusterError
        The scheduler cannot be reached (nothing is written).
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; the store keeps every verified map.
    """
    t0 = time.perf_counter()
    if scheduler is not None and workers is not None:
        raise ValueError("--scheduler and --workers exclude each other (the scheduler's workers are used)")
    if scheduler is not None:
        validate_scheduler(scheduler)
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(n_workers, bool) or not isinstance(n_workers, int) or not 0 <= n_workers <= 1024:
        raise ValueError(f"--workers {workers!r}: expected an integer 0..1024 (0: no Dask, this process)")
    specs = expand(config)
    plans = {spec.key(): plan_map(config, spec) for spec in specs}  # every map validated before any work
    check_target(out)
    times = [0.0, 0.0]  # compute, write (s, summed over maps)
    client, cluster = (
        (None, None) if n_workers == 0 and scheduler is None else _connect(scheduler, n_workers, connect_timeout_s)
    )
    try:
        dashboard = None if client is None else _dashboard(client)
        if dashboard is not None and on_dashboard is not None:
            on_dashboard(dashboard)
        if client is None:
            store = prepare_store(out, config, overwrite=overwrite)
            pending = _pending(store, specs)
            if on_progress is not None:
                on_progress(0, len(pending))
            for i, spec in enumerate(pending, 1):
                t = time.perf_counter()
                arrays = compute_map(config, spec)
                t_written = time.perf_counter()
                store.write_map(spec, arrays)
                times[0] += t_written - t
                times[1] += time.perf_counter() - t_written
                if on_progress is not None:
                    on_progress(i, len(pending))
        else:
            store, pending, times[:] = _distributed(client, config, (out, overwrite), specs, plans, on_progress)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    n_sets = len({plans[s.key()].worldlines_key() for s in pending})
    n_skipped = len(specs) - len(pending)
    wall_s = time.perf_counter() - t0
    return SweepRun(store.path, len(specs), len(pending), n_skipped, n_sets, dashboard, wall_s, *times)


def batches(pending: list, n_workers: int) -> list:
    """The ``(spec, plan)`` pairs of ``pending`` in tasks, in the order they are submitted (and run).

    Each task holds maps of one world-line key, in the order of ``pending``. For the first
    ``IN_FLIGHT_PER_WORKER * n_workers`` tasks (those submitted at once) the keys take turns, so that the
    first tasks integrate or fetch different world lines instead of all waiting for the first key's;
    after them the keys follow one another (in order of first appearance), so that each key's world
    lines are released once its last map is done, not all at the end. A task's size is guided by the
    maps left: ``ceil(left / (TASKS_PER_WORKER * n_workers))``, at most :data:`MAX_MAPS_PER_TASK`, so
    that the first tasks are long (Dask's cost per task paid rarely) and the last ones single maps (the
    workers finish together). Only the scheduling depends on it, never a result.
    """
    workers = max(1, n_workers)
    by_key: dict = {}
    for pair in pending:
        by_key.setdefault(pair[1].worldlines_key(), []).append(pair)
    queues = [list(reversed(maps)) for maps in by_key.values()]  # popped from the end: in order
    left, out = len(pending), []

    def take(q: list) -> None:
        nonlocal left
        size = max(1, min(MAX_MAPS_PER_TASK, -(-left // (TASKS_PER_WORKER * workers))))
        out.append([q.pop() for _ in range(min(size, len(q)))])
        left -= len(out[-1])

    while queues and len(out) < IN_FLIGHT_PER_WORKER * workers:  # turns
        for q in queues[: IN_FLIGHT_PER_WORKER * workers - len(out)]:
            take(q)
        queues = [q for q in queues if q]
    for q in queues:  # then one key after another
        while q:
            take(q)
    return out


#: Seconds the in-flight window keeps the cluster's thread count before asking the scheduler again (one
#: round trip, ~2 ms of the driver's loop, per ask; it was asked after every batch).
SLOTS_TTL_S = 1.0


def _task_slots(client) -> int:
    """The cluster's worker threads now, each a task slot (0 while no worker has joined); the batches
    and the in-flight window count them as "workers" (one thread each for a LocalCluster)."""
    try:
        return sum(client.nthreads().values())
    except Exception:  # only the scheduling depends on it
        return 1


def _pending(store, specs) -> list:
    """The maps of ``specs`` that ``store`` does not hold verified."""
    done = store.verified_done(specs)
    return [s for s in specs if s.key() not in done]


def _is_new(out) -> bool:
    """True if ``out`` does not exist or is an empty directory: the store is created, every map pending."""
    p = Path(out)
    return not p.exists() or (p.is_dir() and not any(p.iterdir()))


def _distributed(client, config: SweepConfig, target, specs, plans, on_progress):
    """Run the maps not yet done on the cluster: (store, the maps computed, [compute_s, write_s] summed).

    A new store is created while the first maps compute (their tasks are submitted first; a worker
    writes only after the Dask event ``rps-run-<token>`` says the store and the run's token file
    exist); an existing one is opened and verified first, since it decides which maps are pending.
    """
    from distributed import Event

    out, overwrite = target
    store = None if _is_new(out) else prepare_store(out, config, overwrite=overwrite)
    pending = list(specs) if store is None else _pending(store, specs)
    if on_progress is not None:
        on_progress(0, len(pending))
    token = new_token()
    ready = Event(f"rps-run-{token}", client=client)
    run = _Run(client, config, str(Path(out)), token, ready.name)
    try:
        try:
            run.submit_all([(s, plans[s.key()]) for s in pending])
            if store is None:
                store = prepare_store(out, config, overwrite=overwrite)
            store.begin_run(token)
        finally:
            ready.set()  # the waiting workers go on: they write if they see the token file, else return the arrays
        return store, pending, run.collect(store, len(pending), on_progress)
    finally:
        run.cancel()
        if store is not None:
            store.end_run(token)


@dataclass
class _Lines:
    """The world-line task of one key in a run."""

    index: int  # the key's place in the run (its task key's)
    future: Any = None
    tasks: int = 0  # batches (submitted or queued) still needing it
    submissions: int = 0


class _Run:
    """One run's tasks on the cluster: the world lines of each key, the maps in batches, their results."""

    def __init__(self, client, config: SweepConfig, path: str, token: str, ready: str):
        self.client, self.path, self.token, self.ready = client, path, token, ready
        # one copy per worker, not one per map; its own key (hash=False), so that two runs of one config
        # on one scheduler never share it (one driver closing would release the other's)
        self.shared = client.scatter(config, broadcast=True, hash=False)
        # task keys: Dask learns a duration per key prefix (the part before the first "-" followed by a
        # non-letter), so lines and batches of each size get their own estimates; the rest holds the
        # run's token, so that no two runs (two drivers of one config on one scheduler, a rerun while an
        # old driver lives) share a task, which Dask would otherwise run once for both
        self.lines: dict = {}  # world-line key -> _Lines
        self.by_key: dict = {}  # task key -> (its (spec, plan) batch, priority, attempt)
        self.futures: list = []  # every task submitted (lines aside)
        self.queue: list = []  # (batch, priority) not yet submitted, the next one last
        self._slots = (0, -float("inf"))  # (task slots, when asked)

    def lines_future(self, plan):
        entry = self.lines[plan.worldlines_key()]
        if entry.future is None or entry.future.status in ("cancelled", "lost", "error"):
            # one integration per key; Dask ships its result to every worker whose maps need it
            key = f"rps_lines-{self.token}-{entry.index}-{entry.submissions}"
            entry.future = self.client.submit(worldlines_of, plan, key=key, pure=False, retries=RETRIES)
            entry.submissions += 1
        return entry.future

    def submit(self, batch: list, priority: int, attempt: int):
        specs = tuple(spec for spec, _ in batch)
        f = self.client.submit(
            maps_task,
            self.shared,
            specs,
            self.lines_future(batch[0][1]),
            self.path,
            self.token,
            self.ready,
            key=f"rps_maps_{len(specs)}-{self.token}-{specs[0].key()}-{attempt}",
            pure=False,
            retries=RETRIES,
            priority=priority,
        )
        self.by_key[f.key] = (batch, priority, attempt)
        self.futures.append(f)
        return f

    def submit_all(self, pending: list) -> None:
        """Plan the batches and submit the first window of them (see :data:`IN_FLIGHT_PER_WORKER`)."""
        self.queue = [(batch, -i) for i, batch in enumerate(batches(pending, self.slots()))]
        for batch, _ in self.queue:
            key = batch[0][1].worldlines_key()
            self.lines.setdefault(key, _Lines(index=len(self.lines))).tasks += 1
        self.queue.reverse()  # popped from the end: in the order planned
        self.top_up()

    def slots(self) -> int:
        """:func:`_task_slots`, asked again once :data:`SLOTS_TTL_S` have passed (workers that join or leave
        mid-run change the window within that time)."""
        slots, asked = self._slots
        if slots == 0 or time.monotonic() - asked >= SLOTS_TTL_S:  # no worker yet: ask until one joins
            self._slots = slots, asked = _task_slots(self.client), time.monotonic()
        return slots

    def top_up(self) -> list:
        """Submit batches until the window (two per worker thread now, at least two) is full; the new futures."""
        window = max(2, IN_FLIGHT_PER_WORKER * self.slots())
        new = []
        while self.queue and len(self.by_key) < window:
            batch, priority = self.queue.pop()
            new.append(self.submit(batch, priority, 0))
        return new

    def collect(self, store, n_pending: int, on_progress) -> list:
        """Wait for every batch (resubmitting one the scheduler cancelled); [compute_s, write_s] summed."""
        from distributed import as_completed

        done = 0
        times = [0.0, 0.0]
        results = as_completed(list(self.futures), with_results=True)
        for future, result in results:
            batch, priority, attempt = self.by_key.pop(future.key)
            if isinstance(result, BaseException):
                # cancelled by the scheduler (e.g. its world lines were lost with a worker): submit again
                if attempt >= RETRIES:
                    what = ("map " if len(batch) == 1 else "maps ") + "; ".join(spec.label() for spec, _ in batch)
                    raise ClusterError(f"{what} failed {attempt + 1} times on the cluster: {result!r}")
                results.add(self.submit(batch, priority, attempt + 1))
                continue
            for f in self.top_up():  # the workers never run dry, nor get ahead
                results.add(f)
            for (spec, _), one in zip(batch, result):
                times[0] += one["compute_s"]
                times[1] += one["write_s"]
                if "arrays" in one:  # a worker that does not see the store: written here
                    t = time.perf_counter()
                    store.write_map(spec, one["arrays"])
                    times[1] += time.perf_counter() - t
            future.release()
            done += len(batch)
            entry = self.lines[batch[0][1].worldlines_key()]
            entry.tasks -= 1
            if entry.tasks == 0:
                entry.future.release()  # no map needs these world lines any more
            if on_progress is not None:
                on_progress(done, n_pending)
        return times

    def cancel(self) -> None:
        self.client.cancel(self.futures + [e.future for e in self.lines.values() if e.future is not None])
