"""``rps-rs sweep``: the store against ``rps-rs map`` run map by map, and against a serial run.

Oracles:
* ``rps-rs map`` itself: every map of the store equals the ``delta_d_m.npy`` (and the other
  arrays) of the ``rps-rs map`` command that computes it alone, bit for bit;
* the serial run (``--workers 0``, no Dask): a sweep on a LocalCluster, on a scheduler with
  two ``dask worker`` processes, with a worker killed mid-sweep, or interrupted and resumed,
  leaves a store whose every file has the serial store's bytes;
* counting: world lines are integrated once per (epoch, case), not once per map;
* zarr itself: the chunks the store writes through the arrays' codecs are the bytes
  ``zarr.Array.__setitem__`` writes and read back through ``__getitem__`` as written;
* a worker that does not see the run's store returns the arrays (the driver writes them)
  and one that does returns only the marker.

Nside 4 and a handful of maps keep it fast; the LocalCluster and the external cluster are
started once each.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("xarray")
pytest.importorskip("zarr")

from rps_rs.cli.app import main as rps_main
from rps_rs.sweep import worker
from rps_rs.sweep.config import parse_config
from rps_rs.sweep.grid import expand
from rps_rs.sweep.runner import run_sweep
from rps_rs.sweep.store import MARKERS, open_dataset

GRID = {
    "epochs": ["2018-12-13T17:00:00", "2024-03-20T00:00:00"],
    "t_hours": {"start": 1.0, "stop": 3.0, "step": 1.0},
    "radius_km": [15000.0, 26000.0],
    "cases": ["all"],
    "satellites": [2, 5, 20, 23],
    "nside": 4,
}
SURFACE_GRID = {
    "epochs": ["2024-03-20T00:00:00"],
    "t_hours": [0.5],
    "surfaces": {"height_m": [0.0, 1000.0]},
    "cases": ["nominal"],
    "constellations": ["galileo-fs,gps-sps"],
    "select": ["max-j", "min-gdop"],
    "mask_deg": 5.0,
    "nside": 2,
}
VARIABLES = ("delta_d_m", "delta_t_m", "jacobian", "tetra_volume", "status")


def toml(grid: dict) -> str:
    lines = []
    for k, v in grid.items():
        if isinstance(v, dict):
            lines.append(f"{k} = {{ " + ", ".join(f"{a} = {json.dumps(b)}" for a, b in v.items()) + " }")
        else:
            lines.append(f"{k} = {json.dumps(v)}")
    return "\n".join(lines) + "\n"


def tree(path: Path) -> dict:
    """Every file of a store (path relative to it) -> its bytes."""
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def assert_same_store(a: Path, b: Path) -> None:
    ta, tb = tree(a), tree(b)
    assert sorted(ta) == sorted(tb)
    differ = [k for k in ta if ta[k] != tb[k]]
    assert not differ, differ


@pytest.fixture(scope="module")
def config():
    return parse_config(GRID)


@pytest.fixture(scope="module")
def serial_store(tmp_path_factory, config):
    out = tmp_path_factory.mktemp("serial") / "serial.zarr"
    worker.INTEGRATIONS.clear()
    worker._LINES.clear()
    run_sweep(config, out, workers=0)
    return out


def test_world_lines_integrated_once_per_epoch_and_case_counted(serial_store, config):
    # the serial fixture ran 12 maps in this process: 2 epochs x 1 case -> 2 integrations, each once
    assert len(worker.INTEGRATIONS) == len(config.epochs) * len(config.cases)
    assert set(worker.INTEGRATIONS.values()) == {1}


def test_localcluster_of_two_processes_equals_rps_rs_map_bit_for_bit(tmp_path, serial_store, config):
    out = tmp_path / "local.zarr"
    run = run_sweep(config, out, workers=2)
    assert (run.n_maps, run.n_computed, run.n_skipped) == (12, 12, 0)
    assert run.n_worldline_sets == len(config.epochs) * len(config.cases)  # one integration task per key
    assert_same_store(out, serial_store)
    ds, _, _ = open_dataset(out)
    for spec in expand(config):
        d = tmp_path / f"map-{spec.key()}"
        assert rps_main(spec.map_argv(config, d)) == 0
        one = ds.sel(dict(spec.coords))
        for name in VARIABLES:
            ref = np.load(d / f"{name}.npy")
            got = one[name].values
            assert got.dtype == ref.dtype and got.shape == ref.shape
            assert got.tobytes() == ref.tobytes(), (spec.label(), name)


def _markers(out: Path) -> int:
    """Marker files (the atomic writer's hidden temporaries not counted)."""
    d = out / MARKERS
    return sum(1 for p in d.glob("*.json") if not p.name.startswith(".")) if d.is_dir() else 0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask_cli() -> str:
    exe = Path(sys.executable).parent / "dask"
    if not exe.exists():
        pytest.skip("the `dask` command of the distributed package is not installed next to this Python")
    return str(exe)


@pytest.fixture
def external_cluster(tmp_path):
    """``dask scheduler`` and two ``dask worker`` processes (no nanny: a killed worker stays dead) on localhost."""
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "RAYON_NUM_THREADS": "1"}
    log = open(tmp_path / "cluster.log", "w")
    procs = [
        subprocess.Popen(
            [_dask_cli(), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=log,
            stderr=subprocess.STDOUT,
            env=env,
        )
    ]
    try:
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [_dask_cli(), "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    env=env,
                )
            )
        with Client(address, timeout="60s") as c:
            c.wait_for_workers(2, timeout=120)
        yield address, procs[1:]
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
        log.close()


def test_scheduler_and_two_worker_processes_with_one_killed_mid_sweep_equal_the_serial_store(
    tmp_path, serial_store, config, external_cluster
):
    address, workers = external_cluster
    out = tmp_path / "external.zarr"
    seen = {}

    def kill_after_first_map():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if _markers(out):
                seen["markers_at_kill"] = _markers(out)
                workers[0].send_signal(signal.SIGKILL)
                return
            time.sleep(0.005)

    killer = threading.Thread(target=kill_after_first_map)
    killer.start()
    run = run_sweep(config, out, scheduler=address)
    killer.join()
    assert workers[0].wait(timeout=30) == -signal.SIGKILL
    assert seen["markers_at_kill"] < config.n_maps(), "the worker was killed only after the sweep had finished"
    assert run.n_computed == config.n_maps()
    assert_same_store(out, serial_store)


def test_interrupted_sweep_leaves_a_store_that_a_rerun_completes_to_the_serial_store(tmp_path, serial_store, config):
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(toml(GRID))
    out = tmp_path / "resumed.zarr"
    argv = [sys.executable, "-m", "rps_rs", "sweep", str(cfg), "--out", str(out), "--workers", "0", "--no-progress"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _markers(out) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    kept = _markers(out)
    assert proc.returncode == 130, err
    assert "rerun the same command" in err
    assert 2 <= kept < config.n_maps()
    # a marked chunk whose bytes were damaged no longer counts: it is computed again
    spec = expand(config)[0]
    chunk = out / "delta_d_m" / "c" / "/".join(str(i) for i in (*spec.index, 0))
    chunk.write_bytes(b"\0" * 16)
    run = run_sweep(config, out, workers=0)
    assert run.n_skipped == kept - 1 and run.n_computed == config.n_maps() - kept + 1
    assert_same_store(out, serial_store)


def test_store_from_another_config_is_refused_unless_overwrite(tmp_path, serial_store):
    other = parse_config({**GRID, "radius_km": [15000.0]})
    out = tmp_path / "store.zarr"
    import shutil

    shutil.copytree(serial_store, out)
    before = tree(out)
    with pytest.raises(ValueError, match="was made from another config .* pass --overwrite"):
        run_sweep(other, out, workers=0)
    assert tree(out) == before
    run = run_sweep(other, out, workers=0, overwrite=True)
    assert run.n_computed == 6
    ds, cfg, _ = open_dataset(out)
    assert cfg == other and ds.sizes["radius_km"] == 1


def test_unreachable_scheduler_fails_within_the_timeout_and_writes_nothing(tmp_path):
    out = tmp_path / "never.zarr"
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(toml(GRID))
    t0 = time.monotonic()
    argv = ["sweep", str(cfg), "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{_free_port()}"]
    r = subprocess.run(
        [sys.executable, "-m", "rps_rs", *argv, "--connect-timeout-s", "2"], capture_output=True, text=True
    )
    assert r.returncode == 2, r.stderr
    assert "cannot reach the Dask scheduler" in r.stderr and "nothing was written" in r.stderr
    assert time.monotonic() - t0 < 60
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["sweep.toml"]


def test_animate_and_sweep_summary_read_the_store(tmp_path, serial_store):
    from PIL import Image

    from rps_rs.sweep.animate import animate
    from rps_rs.sweep.summary import PERCENTILES, sweep_summary

    gif = animate(
        serial_store, "delta_d_m", "t", tmp_path / "d.gif", select=["epoch=2024-03-20T00:00:00", "radius_km=15000"]
    )
    with Image.open(gif) as im:
        assert im.n_frames == 3
    files = sweep_summary(serial_store, tmp_path / "summary")
    names = sorted(p.name for p in files)
    assert names == sorted(
        ["maps.csv", *[f"{a}.{e}" for a in ("epoch", "t_hours", "radius_km") for e in ("csv", "png")]]
    )
    rows = (tmp_path / "summary" / "maps.csv").read_text().splitlines()
    assert len(rows) == 13
    # oracle: numpy's percentile of the one map read straight from the store
    ds, config, _ = open_dataset(serial_store)
    first = ds.delta_d_m.isel(epoch=0, t_hours=0, radius_km=0, case=0).values / 1000.0
    cols = rows[1].split(",")
    assert [float(x) for x in cols[4 : 4 + len(PERCENTILES)]] == list(np.percentile(first, PERCENTILES))


def test_surface_sweep_with_selection_rules_equals_rps_rs_map_bit_for_bit(tmp_path):
    config = parse_config(SURFACE_GRID)
    out = tmp_path / "surface.zarr"
    run_sweep(config, out, workers=0)
    ds, _, _ = open_dataset(out)
    assert list(ds.delta_d_m.dims) == ["epoch", "t_hours", "height_m", "case", "constellation", "select", "pixel"]
    assert list(ds.chosen.dims)[-2:] == ["pixel", "slot"]
    for spec in expand(config):
        d = tmp_path / f"map-{spec.key()}"
        assert rps_main(spec.map_argv(config, d)) == 0
        one = ds.sel(dict(spec.coords))
        for name in (*VARIABLES, "n_visible", "chosen"):
            ref, got = np.load(d / f"{name}.npy"), one[name].values
            assert got.dtype == ref.dtype and got.tobytes() == ref.tobytes(), (spec.label(), name)


def test_gcrs_metric_sweep_equals_rps_rs_map_with_metric_gcrs_bit_for_bit(tmp_path):
    """Oracle: ``rps-rs map --metric gcrs`` of each map; the metric is recorded only when not the paper's."""
    grid = {"t_hours": [2.0], "radius_km": [15000.0, 26000.0], "cases": ["all"], "satellites": [2, 5, 20, 23]}
    config = parse_config({**grid, "nside": 2, "metric": "gcrs"})
    assert config.canonical()["metric"] == "gcrs"
    assert "metric" not in parse_config({**grid, "nside": 2}).canonical()  # old stores keep their fingerprint
    out = tmp_path / "gcrs.zarr"
    run_sweep(config, out, workers=0)
    ds, back, _ = open_dataset(out)
    assert back.metric == "gcrs"
    paper = tmp_path / "paper.zarr"
    run_sweep(parse_config({**grid, "nside": 2}), paper, workers=0)
    ds_paper, _, _ = open_dataset(paper)
    assert ds.delta_d_m.values.tobytes() != ds_paper.delta_d_m.values.tobytes()  # the metric reached the maps
    for spec in expand(config):
        d = tmp_path / f"map-{spec.key()}"
        argv = spec.map_argv(config, d)
        assert argv[argv.index("--metric") + 1] == "gcrs"
        assert rps_main(argv) == 0
        one = ds.sel(dict(spec.coords))
        for name in VARIABLES:
            ref, got = np.load(d / f"{name}.npy"), one[name].values
            assert got.dtype == ref.dtype and got.tobytes() == ref.tobytes(), (spec.label(), name)


def test_zonal_and_bodies_keys_reach_the_maps_as_rps_rs_map_flags_bit_for_bit(tmp_path):
    """Oracle: ``rps-rs map --metric gcrs --zonal 4 --bodies venus,jupiter`` of each map (a sphere map and
    an in-view surface map); the keys are recorded only when not the defaults."""
    sphere = {"t_hours": [2.0], "radius_km": [26000.0], "cases": ["all"], "satellites": [2, 5, 20, 23]}
    surface = {
        "t_hours": [2.0],
        "surfaces": {"height_m": [0.0]},
        "cases": ["all"],
        "constellations": ["galileo-fs"],
        "select": ["max-j"],
    }
    extra = {"nside": 2, "metric": "gcrs", "zonal": 4, "bodies": ["jupiter", "venus"]}
    for n, grid in enumerate((sphere, surface)):
        config = parse_config({**grid, **extra})
        assert (config.zonal, config.bodies) == (4, ("venus", "jupiter"))  # the package's body order
        assert {"zonal", "bodies"} <= set(parse_config({**grid, **extra}).canonical())
        plain = parse_config({**grid, "nside": 2, "metric": "gcrs"}).canonical()
        assert "zonal" not in plain and "bodies" not in plain  # old stores keep their fingerprint
        out = tmp_path / f"s{n}.zarr"
        run_sweep(config, out, workers=0)
        ds, back, _ = open_dataset(out)
        assert (back.zonal, back.bodies) == (4, ("venus", "jupiter"))
        for spec in expand(config):
            d = tmp_path / f"map{n}-{spec.key()}"
            argv = spec.map_argv(config, d)
            assert argv[argv.index("--zonal") + 1] == "4" and argv[argv.index("--bodies") + 1] == "venus,jupiter"
            assert rps_main(argv) == 0
            one = ds.sel(dict(spec.coords))
            for name in VARIABLES:
                ref, got = np.load(d / f"{name}.npy"), one[name].values
                assert got.dtype == ref.dtype and got.tobytes() == ref.tobytes(), (spec.label(), name)
    # the bodies reached the world lines: Jupiter and Venus move Delta_d
    base = tmp_path / "base.zarr"
    run_sweep(parse_config({**sphere, "nside": 2, "metric": "gcrs"}), base, workers=0)
    ds0, _, _ = open_dataset(base)
    ds1, _, _ = open_dataset(tmp_path / "s0.zarr")
    assert ds0.delta_d_m.values.tobytes() != ds1.delta_d_m.values.tobytes()


@pytest.mark.parametrize("grid", [GRID, SURFACE_GRID], ids=["sphere", "surface-select"])
def test_chunks_written_by_the_store_are_the_bytes_zarr_setitem_writes_and_read_as_zarr_reads(tmp_path, grid):
    """Oracle: zarr itself (``Array.__setitem__`` into a twin store, ``Array.__getitem__`` of ours)."""
    import zarr

    from rps_rs.sweep.store import _variables, prepare_store

    config = parse_config(grid)
    ours = prepare_store(tmp_path / "ours.zarr", config)
    twin = zarr.open_group(str(prepare_store(tmp_path / "zarr.zarr", config).path), mode="r+")
    assert ours._chunk_files() is not None, "the direct chunk path is not used with this zarr"
    rng = np.random.default_rng(14)
    for spec in expand(config)[:3]:
        arrays = {}
        for name, dtype in _variables(config).items():
            shape = twin[name].shape[len(spec.index) :]
            values = rng.normal(size=shape) if np.dtype(dtype).kind == "f" else rng.integers(0, 40, size=shape)
            if np.dtype(dtype).kind == "f":
                values[rng.random(shape) < 0.2] = np.nan
            arrays[name] = values.astype(dtype)
            twin[name][spec.index] = arrays[name]
        ours.write_map(spec, arrays)
        assert ours.is_verified(spec)
        back = zarr.open_group(str(ours.path), mode="r")
        for name, values in arrays.items():
            f = ours._chunk_files()[name]
            chunk = (*spec.index, *(0,) * (len(f.shape) - len(spec.index)))
            rel = f.path(chunk).relative_to(ours.path)
            assert (ours.path / rel).read_bytes() == (tmp_path / "zarr.zarr" / rel).read_bytes(), (spec.key(), name)
            assert back[name][spec.index].tobytes() == values.tobytes()


def test_map_task_writes_and_marks_on_a_worker_that_sees_the_run_else_returns_the_arrays(
    tmp_path, serial_store, config
):
    """Oracle: the serial store's chunk and marker bytes; a worker that cannot see the run writes nothing."""
    from rps_rs.errors import OutputError
    from rps_rs.sweep.store import prepare_store
    from rps_rs.sweep.task import map_task

    store = prepare_store(tmp_path / "task.zarr", config)
    spec = expand(config)[4]
    empty = tree(store.path)
    unseen = map_task(config, spec, None, str(store.path), "0123456789abcdef")  # no such run in this store
    assert set(unseen) == {"arrays", "compute_s", "write_s"} and tree(store.path) == empty
    token = store.begin_run()
    result = map_task(config, spec, None, str(store.path), token)
    assert set(result) == {"marker", "compute_s", "write_s"}  # a small result: no arrays back to the driver
    store.end_run(token)
    ours, serial = tree(store.path), tree(serial_store)
    written = {k for k in ours if ours[k] != empty.get(k)}
    assert written and all(ours[k] == serial[k] for k in written)
    assert f"{MARKERS}/{spec.key()}.json" in written
    ds, _, _ = open_dataset(serial_store)
    for name in VARIABLES:  # the arrays returned are the map's, as the serial run stored them
        assert unseen["arrays"][name].tobytes() == ds.sel(dict(spec.coords))[name].values.tobytes()
    with pytest.raises(OutputError, match="the run ended before map"):
        store.write_map(expand(config)[5], unseen["arrays"], run=token)
    assert not (store.path / MARKERS / f"{expand(config)[5].key()}.json").exists()


def test_workers_that_do_not_see_the_store_send_their_maps_to_the_driver_which_writes_the_serial_store(
    tmp_path, serial_store, config, monkeypatch
):
    """Oracle: the serial store, bit for bit, with every map written by the driver (threads, so patchable)."""
    from distributed import LocalCluster

    from rps_rs.sweep.store import SweepStore

    monkeypatch.setattr(SweepStore, "in_run", lambda self, token: False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=None) as c:
        run = run_sweep(config, tmp_path / "driver.zarr", scheduler=c.scheduler_address)
    assert run.n_computed == config.n_maps() and run.compute_s > 0 and run.write_s > 0
    assert_same_store(tmp_path / "driver.zarr", serial_store)


def test_store_without_the_direct_chunk_path_writes_through_zarr_and_reads_back_the_same_map(tmp_path, serial_store):
    """Oracle: the serial store's values (written by the direct path), through zarr's own item access here."""
    from rps_rs.sweep.store import prepare_store

    config = parse_config(GRID)
    store = prepare_store(tmp_path / "zarr-path.zarr", config)
    store._files = {}  # as for arrays chunks.chunk_files does not cover (Zarr 2, a remote store, ...)
    assert store._chunk_files() is None
    ds, _, _ = open_dataset(serial_store)
    spec = expand(config)[3]
    arrays = {name: ds.sel(dict(spec.coords))[name].values for name in VARIABLES}
    store.write_map(spec, arrays)
    assert store.is_verified(spec)
    marker = json.loads((store.path / MARKERS / f"{spec.key()}.json").read_text())
    assert marker == json.loads((serial_store / MARKERS / f"{spec.key()}.json").read_text())
    back, _, _ = open_dataset(store.path)
    for name in VARIABLES:
        assert back.sel(dict(spec.coords))[name].values.tobytes() == arrays[name].tobytes()


@pytest.mark.parametrize("direct", [True, False], ids=["chunk-files", "zarr-item-access"])
def test_a_chunk_stored_short_fails_the_read_back_and_leaves_the_map_unmarked(
    tmp_path, serial_store, monkeypatch, direct
):
    """Oracle: the values themselves. A chunk file that does not hold what was encoded (here its last byte
    lost, as by a short write) is an OutputError naming the map and variable, before any marker."""
    from rps_rs import OutputError
    from rps_rs.sweep import chunks
    from rps_rs.sweep.store import prepare_store

    config = parse_config(GRID)
    store = prepare_store(tmp_path / "short.zarr", config)
    if not direct:
        store._files = {}
    ds, _, _ = open_dataset(serial_store)
    spec = expand(config)[2]
    arrays = {name: ds.sel(dict(spec.coords))[name].values for name in VARIABLES}
    real = chunks.write_whole

    def short(path, data):
        real(path, data[:-1] if "tetra_volume" in str(path) else data)

    monkeypatch.setattr(chunks, "write_whole", short)
    if not direct:  # through zarr: its store writes the chunk; cut it short after zarr wrote it
        import zarr

        orig = zarr.Array.__setitem__

        def setitem(self, key, value):
            orig(self, key, value)
            if self.name.endswith("tetra_volume"):
                for f in (store.path / "tetra_volume").rglob("*"):
                    if f.is_file() and f.name != "zarr.json":
                        f.write_bytes(f.read_bytes()[:-1])

        monkeypatch.setattr(zarr.Array, "__setitem__", setitem)
    with pytest.raises(OutputError, match=f"map {spec.label()} tetra_volume read back differs"):
        store.write_map(spec, arrays)
    assert not (store.path / MARKERS / f"{spec.key()}.json").exists()
    assert not store.is_verified(spec)


def test_a_map_of_the_wrong_shape_or_a_codec_that_does_not_round_trip_is_refused_unmarked(
    tmp_path, serial_store, monkeypatch
):
    """Oracle: the store's own shapes and the values themselves. The direct chunk path encodes by casting and
    reshaping, so a same-size array of another shape is an OutputError naming the map, the variable and both
    shapes; the first chunk of each array is decoded back, so a codec whose decoding differs is caught too."""
    from rps_rs import OutputError
    from rps_rs.sweep.chunks import ChunkFile
    from rps_rs.sweep.store import prepare_store

    config = parse_config(GRID)
    ds, _, _ = open_dataset(serial_store)
    spec = expand(config)[1]
    arrays = {name: ds.sel(dict(spec.coords))[name].values for name in VARIABLES}
    store = prepare_store(tmp_path / "shape.zarr", config)
    bad = dict(arrays, jacobian=arrays["jacobian"].reshape(-1, 4))
    with pytest.raises(OutputError, match=f"map {spec.label()} jacobian: float64 \\({bad['jacobian'].shape[0]}, 4\\)"):
        store.write_map(spec, bad)
    assert not (store.path / MARKERS / f"{spec.key()}.json").exists()

    real = ChunkFile.decode
    monkeypatch.setattr(ChunkFile, "decode", lambda self, data: real(self, data) + 1)
    store = prepare_store(tmp_path / "codec.zarr", config)
    with pytest.raises(OutputError, match="read back differs"):
        store.write_map(spec, arrays)
    assert not (store.path / MARKERS / f"{spec.key()}.json").exists()


@pytest.mark.parametrize("n_workers", [1, 2, 3, 8, 1000])
def test_batches_hold_every_map_once_one_world_line_key_each_in_the_grids_order(config, n_workers):
    """Oracle: the grid itself (every map once, keys never mixed, order kept within a key) and the size rule."""
    from rps_rs.sweep.runner import MAX_MAPS_PER_TASK, TASKS_PER_WORKER, batches

    pending = [(spec, worker.plan_map(config, spec)) for spec in expand(config)]
    tasks = batches(pending, n_workers)
    flat = [spec.key() for task in tasks for spec, _ in task]
    assert sorted(flat) == sorted(spec.key() for spec, _ in pending) and len(set(flat)) == len(flat)
    left = len(pending)
    for task in tasks:
        assert len({plan.worldlines_key() for _, plan in task}) == 1
        cap = max(1, min(MAX_MAPS_PER_TASK, -(-left // (TASKS_PER_WORKER * n_workers))))
        assert 1 <= len(task) <= cap
        left -= len(task)
        order = [s.key() for s, _ in pending if s.key() in {t.key() for t, _ in task}]
        assert [s.key() for s, _ in task] == order
    assert batches([], n_workers) == []
    # after the first window (keys taking turns) the keys follow one another: each key's tasks in one run
    from rps_rs.sweep.runner import IN_FLIGHT_PER_WORKER

    later = [task[0][1].worldlines_key() for task in tasks[IN_FLIGHT_PER_WORKER * n_workers :]]
    runs = [k for i, k in enumerate(later) if i == 0 or later[i - 1] != k]
    assert len(runs) == len(set(runs))


def test_new_store_created_while_the_first_maps_compute_and_an_emptied_directory_equal_the_serial_store(
    tmp_path, serial_store, config
):
    """Oracle: the serial store, bit for bit: a new store (created after the tasks were submitted), an
    existing empty directory, and an existing store resumed after its maps' markers were removed."""
    import shutil

    from distributed import LocalCluster

    (tmp_path / "empty.zarr").mkdir()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=None) as c:
        for name in ("new.zarr", "empty.zarr"):
            run = run_sweep(config, tmp_path / name, scheduler=c.scheduler_address)
            assert run.n_computed == config.n_maps() and run.n_skipped == 0
            assert_same_store(tmp_path / name, serial_store)
        resumed = tmp_path / "resumed.zarr"
        shutil.copytree(serial_store, resumed)
        for spec in expand(config)[::2]:
            (resumed / MARKERS / f"{spec.key()}.json").unlink()
        run = run_sweep(config, resumed, scheduler=c.scheduler_address)
        assert run.n_computed == (config.n_maps() + 1) // 2 and run.n_skipped == config.n_maps() // 2
    assert_same_store(resumed, serial_store)


def test_maps_computed_before_the_store_is_ready_are_kept_and_written_once_it_is(
    tmp_path, serial_store, config, monkeypatch
):
    """Oracle: the serial store's chunk and marker bytes for every map of the batch, and the order of events:
    nothing is written while the driver's event is unset, every map is once it is set."""
    from rps_rs.sweep import task
    from rps_rs.sweep.store import prepare_store

    store = prepare_store(tmp_path / "ready.zarr", config)
    token = store.begin_run()
    specs = tuple(expand(config)[:3])
    answers = iter([False, True, True])  # unset after the first map, set after the second
    seen = []

    def is_ready(event):
        seen.append(len(list((store.path / MARKERS).glob("*.json"))))
        return next(answers)

    monkeypatch.setattr(task, "_is_ready", is_ready)
    monkeypatch.setattr(task, "_wait_ready", lambda event: None)
    results = task.maps_task(config, specs, None, str(store.path), token, "rps-run-test")
    store.end_run(token)
    assert seen == [0, 0, 2]  # no marker before the event was seen set, then the first two at once
    assert all("marker" in r and r["compute_s"] > 0 for r in results)
    ours, serial = tree(store.path), tree(serial_store)
    for spec in specs:
        assert ours[f"{MARKERS}/{spec.key()}.json"] == serial[f"{MARKERS}/{spec.key()}.json"]
    chunks = [k for k in ours if k.split("/")[0] in VARIABLES and "/c/" in k]
    assert len(chunks) == len(specs) * len(VARIABLES) and all(ours[k] == serial[k] for k in chunks)


def test_two_sweeps_of_one_config_on_one_scheduler_at_once_each_equal_the_serial_store(tmp_path, serial_store, config):
    """Oracle: the serial store, bit for bit, for both: two drivers of one config (this process and an
    `rps-rs sweep` process) on one scheduler at the same time never share a task."""
    from distributed import LocalCluster

    cfg = tmp_path / "sweep.toml"
    cfg.write_text(toml(GRID))
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, env={"RAYON_NUM_THREADS": "1"}
    ) as c:
        argv = [sys.executable, "-m", "rps_rs", "sweep", str(cfg), "--out", str(tmp_path / "b.zarr")]
        other = subprocess.Popen([*argv, "--scheduler", c.scheduler_address, "--no-progress"], stderr=subprocess.PIPE)
        run = run_sweep(config, tmp_path / "a.zarr", scheduler=c.scheduler_address)
        _, err = other.communicate(timeout=300)
    assert other.returncode == 0, err
    assert run.n_computed == config.n_maps()
    for name in ("a.zarr", "b.zarr"):
        assert_same_store(tmp_path / name, serial_store)


def test_local_cluster_workers_keep_glibc_malloc_defaults_and_get_the_rust_threads_asked_for(monkeypatch):
    # oracle: the worker processes' own environment (os.environ there) and rayon's pool size there; this
    # process's environment holds the variable, as an earlier LocalCluster's nannies leave it
    from distributed import Client

    from rps_rs import _core
    from rps_rs.sweep.runner import local_cluster

    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    with local_cluster(1, dashboard=False, rust_threads=1) as cluster, Client(cluster) as client:
        seen = client.run(lambda: (os.environ.get("MALLOC_TRIM_THRESHOLD_"), _core.rayon_threads()))
    assert list(seen.values()) == [(None, 1)]
    assert os.environ["MALLOC_TRIM_THRESHOLD_"] == "65536"  # this process's environment given back


def test_local_cluster_runs_dasks_periodic_callbacks_at_the_quiet_intervals_unless_the_user_set_them(monkeypatch):
    # oracle: the callback periods (ms) that the scheduler, the nanny and the worker process themselves
    # hold; the user's own settings win over ours: the tick set at run time, the system monitor set to
    # Dask's default in the environment
    import dask
    from distributed import Client

    from rps_rs.sweep.runner import QUIET_INTERVALS, _quiet_intervals, local_cluster

    monkeypatch.setenv("DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL", "500ms")

    def ms(key):
        return dask.utils.parse_timedelta(QUIET_INTERVALS[key], default="ms") * 1000

    with dask.config.set({"distributed.admin.tick.interval": "40ms"}):
        cluster = local_cluster(1, dashboard=False, rust_threads=1)
    with cluster, Client(cluster) as client:
        sched = {k: v.callback_time for k, v in cluster.scheduler.periodic_callbacks.items()}
        (nanny,) = [{k: v.callback_time for k, v in w.periodic_callbacks.items()} for w in cluster.workers.values()]
        (worker,) = client.run(
            lambda dask_worker: {k: v.callback_time for k, v in dask_worker.periodic_callbacks.items()}
        ).values()
    assert sched["tick"] == nanny["tick"] == worker["tick"] == 40
    assert sched["monitor"] == 500  # the user's, though Dask's default too
    assert nanny["memory_monitor"] == worker["memory_monitor"] == ms("distributed.worker.memory.monitor-interval")
    assert worker["profile"] == ms("distributed.worker.profile.interval")
    assert dask.config.get("distributed.admin.system-monitor.interval") == "500ms"  # this process's config as it was
    monkeypatch.delenv("DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL")
    assert _quiet_intervals() == QUIET_INTERVALS  # nothing set: all ours
    with dask.config.set({"distributed.admin.tick.limit": "200ms"}):  # a lag limit of the user's: the tick left alone
        assert "distributed.admin.tick.interval" not in _quiet_intervals()
