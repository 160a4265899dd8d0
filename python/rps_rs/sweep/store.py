"""The sweep's Zarr store: one xarray Dataset, one chunk per map, a verified completion marker per chunk.

Layout of ``STORE.zarr`` (a Zarr directory store, opened by ``xarray.open_zarr``):

* dimensions: the grid's axes (``epoch``, ``t_hours``, ``radius_km`` or ``height_m``,
  ``case``, and ``constellation``, ``select`` when swept), then ``pixel`` (RING),
  and ``slot`` (4) for ``chosen``;
* variables ``delta_d_m``, ``delta_t_m``, ``jacobian``, ``tetra_volume`` (float64,
  NaN where no value), ``status`` (int32), and for in-view maps ``n_visible``
  (int16) and ``chosen`` (int32); chunks of one map (1 along every grid axis),
  compressed with Blosc LZ4 and byte shuffle;
* attributes ``rps_sweep_config`` (the validated config as JSON),
  ``rps_sweep_fingerprint`` (its SHA-256), ``rps_sweep_versions`` and
  ``rps_sweep_git``; nothing that changes between runs, so two runs of one config
  give the same bytes;
* ``rps-sweep-done/<key>.json``: one marker per finished map, written (atomically)
  only after the map's chunks were written and read back with the SHA-256 the
  marker records.

A map counts as done only when its marker exists and its stored bytes hash to the
marker's digests (:meth:`SweepStore.verified_done`), so a chunk cut short by a
crash, a killed process or Ctrl-C is recomputed by the next run.
"""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import shutil
import tempfile
import warnings
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import OutputError
from ..io.provenance import git_commit, software_versions
from .chunks import chunk_files, write_whole
from .config import SweepConfig
from .grid import MapSpec
from .worker import IN_VIEW_VARIABLES, VARIABLES

__all__ = ["SweepStore", "prepare_store", "open_dataset", "new_token", "MARKERS", "digest"]

#: The markers' directory inside the store.
MARKERS = "rps-sweep-done"
_CONFIG_ATTR = "rps_sweep_config"
_FINGERPRINT_ATTR = "rps_sweep_fingerprint"
_SLOTS = 4
_RUN_PREFIX = ".run-"


def digest(values: np.ndarray) -> str:
    """SHA-256 of an array's dtype, shape and C-order bytes."""
    a = np.ascontiguousarray(values)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def new_token() -> str:
    """A run's token: 16 random hex digits."""
    return secrets.token_hex(8)


def _variables(config: SweepConfig) -> dict:
    return {**VARIABLES, **(IN_VIEW_VARIABLES if config.in_view else {})}


def _versions() -> dict:
    versions = software_versions()
    for name in ("dask", "distributed", "xarray", "zarr"):
        try:
            versions[name] = __import__(name).__version__
        except ImportError:  # pragma: no cover - the sweep extra installs them
            versions[name] = None
    return versions


def _compression() -> dict:
    """The variables' compressor: Blosc LZ4 with byte shuffle (deterministic, whatever its thread count).

    On a 12 288-pixel map it stores 0.70 of the raw bytes and encodes and decodes in ~0.2 ms, where
    zarr's default (zstd, no shuffle) stores 0.82 in ~1.1 ms: the floats' exponent bytes compress
    once shuffled together, and the sweep's writer and readers spend less time on it.
    """
    import zarr

    if int(zarr.__version__.split(".")[0]) >= 3:
        from zarr.codecs import BloscCodec

        return {"compressors": (BloscCodec(cname="lz4", clevel=5, shuffle="shuffle"),)}
    from numcodecs import Blosc  # type: ignore[import-untyped]

    return {"compressor": Blosc(cname="lz4", clevel=5, shuffle=Blosc.SHUFFLE)}


def _template(config: SweepConfig):
    """The store's Dataset with lazy fill values: coordinates, variables, attributes, encodings."""
    import dask.array as da
    import xarray as xr

    axes = config.axes()
    npix = 12 * config.nside**2
    dims = [n for n, _ in axes] + ["pixel"]
    shape = [len(v) for _, v in axes] + [npix]
    chunks = [1] * len(axes) + [npix]
    coords = {n: np.array(list(v), dtype=object if isinstance(v[0], str) else np.float64) for n, v in axes}
    coords["pixel"] = np.arange(npix, dtype=np.int64)
    data_vars, encoding = {}, {}
    for name, dtype in _variables(config).items():
        fill = np.nan if np.dtype(dtype).kind == "f" else -1
        d, s, c = list(dims), list(shape), list(chunks)
        if name == "chosen":
            d, s, c = [*d, "slot"], [*s, _SLOTS], [*c, _SLOTS]
        # one dask chunk per variable: only the metadata is written (compute=False), and a graph of one
        # write per map costs ~0.3 ms per map to build (1.8 s against 0.6 s for 3840 maps); Zarr chunks: the encoding
        # named, so that dask does not hash its arguments (a few ms per variable; the array is never computed)
        data_vars[name] = (d, da.full(s, fill, dtype=dtype, chunks=tuple(s), name=f"rps-sweep-fill-{name}"))
        encoding[name] = {"chunks": tuple(c), "_FillValue": None, **_compression()}
    for n in coords:
        encoding[n] = {"_FillValue": None} if n != "pixel" else {}
    attrs = {
        _CONFIG_ATTR: json.dumps(config.canonical(), sort_keys=True),
        _FINGERPRINT_ATTR: config.fingerprint(),
        "rps_sweep_versions": json.dumps(_versions(), sort_keys=True),
        "rps_sweep_git": json.dumps(git_commit(), sort_keys=True),
        "rps_sweep_layout": "one chunk per map; a map counts once rps-sweep-done/<index>.json verifies it",
    }
    return xr.Dataset(data_vars, coords=coords, attrs=attrs), encoding


def _read_attrs(path: Path) -> dict | None:
    """The store's attributes, or None if ``path`` holds no sweep store."""
    import zarr

    try:
        group = zarr.open_group(str(path), mode="r")
    except Exception:  # zarr raises several kinds for a directory that is no store
        return None
    attrs = dict(group.attrs)
    return attrs if _FINGERPRINT_ATTR in attrs else None


def _check_writable(directory: Path) -> None:
    try:
        fd, probe = tempfile.mkstemp(prefix=".rps-write-probe-", dir=directory)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"store directory {str(directory)!r} is not writable: {exc.strerror or exc}") from None


def prepare_store(path, config: SweepConfig, *, overwrite: bool = False) -> SweepStore:
    """Check the output path, then create the store or reopen it to resume (before any map is computed).

    Parameters
    ----------
    path : str or pathlib.Path
        ``STORE.zarr``.
    config : SweepConfig
    overwrite : bool, optional
        Replace a store made from another config (never a directory that is not a sweep store).

    Returns
    -------
    SweepStore

    Raises
    ------
    rps_rs.OutputError
        If the path is a file, its parent cannot be created or written, or it is a non-empty
        directory that holds no sweep store.
    ValueError
        If it holds a store made from another config and ``overwrite`` is False.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"store path {str(p)!r} is a file, not a directory: choose another --out")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the store's directory {str(p.parent)!r}: {exc.strerror or exc}") from None
    _check_writable(p.parent)
    if p.is_dir() and any(p.iterdir()):
        attrs = _read_attrs(p)
        if attrs is None:
            raise OutputError(f"{str(p)!r} exists and is not a sweep store: choose another --out (nothing removed)")
        _check_writable(p)
        if attrs[_FINGERPRINT_ATTR] == config.fingerprint():
            return SweepStore(p, config)
        if not overwrite:
            raise ValueError(
                f"store {str(p)!r} was made from another config (fingerprint {attrs[_FINGERPRINT_ATTR][:12]}, "
                f"this one {config.fingerprint()[:12]}): pass --overwrite to replace it, or another --out"
            )
        shutil.rmtree(p)
    elif p.is_dir():
        p.rmdir()
    _create(p, config)
    return SweepStore(p, config)


def _create(path: Path, config: SweepConfig) -> None:
    """Write the store's metadata into a temporary directory, then rename it into place (atomic)."""
    ds, encoding = _template(config)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-", dir=path.parent))
    try:
        with warnings.catch_warnings():
            # consolidated metadata (one read opens the store) is zarr-python's extension of format 3
            warnings.filterwarnings("ignore", message="Consolidated metadata", category=UserWarning)
            ds.to_zarr(str(tmp), mode="w", compute=False, encoding=encoding, consolidated=True)
        (tmp / MARKERS).mkdir()
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def open_dataset(path):
    """The store as an xarray Dataset (lazy) and its config; ValueError unless it is a sweep store.

    Returns
    -------
    (xarray.Dataset, SweepConfig, SweepStore)
    """
    import xarray as xr

    from .config import parse_config

    p = Path(path)
    attrs = _read_attrs(p) if p.is_dir() else None
    if attrs is None:
        raise ValueError(f"{str(p)!r} is not a sweep store (made by rps-rs sweep)")
    config = parse_config(_config_table(json.loads(attrs[_CONFIG_ATTR])))
    return xr.open_zarr(str(p)), config, SweepStore(p, config)


def _config_table(canonical: Mapping) -> dict:
    """The TOML table that gives back a canonical config."""
    table = {k: v for k, v in canonical.items() if v is not None and k not in ("height_m",)}
    if canonical.get("height_m") is not None:
        table["surfaces"] = {"height_m": canonical["height_m"]}
    else:
        table.pop("mask_deg", None)
    return table


class SweepStore:
    """An existing sweep store: write one map's chunks, verify and mark them, list the verified maps."""

    def __init__(self, path: Path, config: SweepConfig):
        self.path = Path(path)
        self.config = config
        self._group: Any = None
        self._files: Any = None

    def _arrays(self):
        import zarr

        if self._group is None:
            self._group = zarr.open_group(str(self.path), mode="r+")
        return self._group

    def _chunk_files(self) -> dict | None:
        """The variables' :class:`~rps_rs.sweep.chunks.ChunkFile` (None: zarr's item access is used)."""
        if self._files is None:
            self._files = chunk_files(self._arrays(), _variables(self.config)) or {}
        return self._files or None

    def _marker(self, spec: MapSpec) -> Path:
        return self.path / MARKERS / f"{spec.key()}.json"

    def _put(self, spec: MapSpec, name: str, values: np.ndarray) -> bytes | None:
        """Write the map's chunk of ``name``; the bytes written (None through zarr's item access)."""
        files = self._chunk_files()
        if files is None:
            self._arrays()[name][spec.index] = values
            return None
        f = files[name]
        shape = f.shape[len(spec.index) :]
        if values.dtype != f.dtype or values.shape != shape:  # encode would cast and reshape silently
            raise OutputError(
                f"store {str(self.path)!r}: map {spec.label()} {name}: {values.dtype} {values.shape},"
                f" the store holds {f.dtype} {shape}"
            )
        return f.write(self._chunk(f, spec), values)

    def _get(self, spec: MapSpec, name: str) -> np.ndarray:
        files = self._chunk_files()
        if files is None:
            return np.asarray(self._arrays()[name][spec.index])
        f = files[name]
        return f.read(self._chunk(f, spec)).reshape(f.shape[len(spec.index) :])

    def _reads_back(self, spec: MapSpec, name: str, values: np.ndarray, data: bytes | None) -> bool:
        """Whether the map's chunk of ``name`` as stored is what was written: its bytes equal to ``data``
        (the encoding :meth:`_put` wrote; the codecs are deterministic and lossless, so equal bytes decode
        to the values, which the first chunk of each array a process writes checks by decoding), or,
        through zarr's item access, its decoded values equal to ``values`` byte for byte."""
        if data is not None:
            f = self._chunk_files()[name]  # type: ignore[index]
            chunk = self._chunk(f, spec)
            stored = f.stored(chunk)
            if stored != data:
                return False
            if not f.round_trip_checked:  # the codecs' round trip, once per array and process
                f.round_trip_checked = True
                return f.decode(stored).reshape(values.shape).tobytes() == values.tobytes()
            return True
        back = self._get(spec, name)
        return back.dtype == values.dtype and back.shape == values.shape and back.tobytes() == values.tobytes()

    @staticmethod
    def _chunk(f, spec: MapSpec) -> tuple:
        """The chunk index of the map ``spec`` in the array of ``f`` (one chunk per map)."""
        return (*spec.index, *(0,) * (len(f.shape) - len(spec.index)))

    def begin_run(self, token: str | None = None) -> str:
        """Mark the store as in use by a run: a token file ``rps-sweep-done/.run-<token>`` (``token``: one of
        :func:`new_token`, None: a new one); returns the token.

        A worker writes into the store only while it sees this file (:meth:`in_run`): so a worker on
        another machine, or one still busy after the run ended (or after ``--overwrite`` replaced the
        store), never writes a chunk or marker there.
        """
        token = new_token() if token is None else token
        self._run_file(token).touch(exist_ok=False)
        return token

    def end_run(self, token: str) -> None:
        """Remove the run's token file (the store's files are then exactly a serial run's)."""
        self._run_file(token).unlink(missing_ok=True)

    def in_run(self, token: str) -> bool:
        """True if this process sees the token file of the run ``token`` in the store."""
        return self._run_file(token).is_file()

    def _run_file(self, token: str) -> Path:
        return self.path / MARKERS / f"{_RUN_PREFIX}{token}"

    def write_map(self, spec: MapSpec, arrays: Mapping, *, run: str | None = None) -> dict:
        """Write one map's chunks whole, read them back, and only then its marker (atomically).

        ``run``: the token of the run this write belongs to (a worker's write); it is checked again
        before the marker, and no marker is written once the run has ended.

        Returns
        -------
        dict
            The marker written (index, coords and the SHA-256 of each variable): a small result.

        Raises
        ------
        rps_rs.OutputError
            If the bytes read back differ from those written, or the run ``run`` has ended (the marker
            is not written).
        """
        written = {
            name: np.ascontiguousarray(arrays[name], dtype=dtype) for name, dtype in _variables(self.config).items()
        }
        data = {name: self._put(spec, name, values) for name, values in written.items()}
        for name, values in written.items():
            if not self._reads_back(spec, name, values, data[name]):
                raise OutputError(f"store {str(self.path)!r}: map {spec.label()} {name} read back differs")
        digests = {name: digest(values) for name, values in written.items()}
        marker = {"index": list(spec.index), "coords": [list(c) for c in spec.coords], "sha256": digests}
        if run is not None and not self.in_run(run):
            raise OutputError(f"store {str(self.path)!r}: the run ended before map {spec.label()} was marked")
        # the bytes of rps_rs.io.outputs.write_json_atomic, without its fsyncs: a marker lost in a crash only
        # means the map is computed again, and one that survives its chunks fails verified_done's hashes
        write_whole(self._marker(spec), (json.dumps(marker, indent=2, allow_nan=False) + "\n").encode())
        return marker

    def is_verified(self, spec: MapSpec) -> bool:
        """True if the map's marker exists and its stored bytes hash to the marker's digests."""
        try:
            marker = json.loads(self._marker(spec).read_text())
        except (OSError, ValueError):
            return False
        stored = marker.get("sha256", {})
        if set(stored) != set(_variables(self.config)) or marker.get("index") != list(spec.index):
            return False
        try:
            return all(digest(self._get(spec, n)) == stored[n] for n in stored)
        except Exception:  # a damaged or missing chunk may not even decode (zarr and its codecs raise many kinds)
            return False

    def verified_done(self, specs) -> set:
        """Keys of the maps that are written whole and verified."""
        return {s.key() for s in specs if self._marker(s).exists() and self.is_verified(s)}

    def require_complete(self) -> None:
        """ValueError unless every map of the grid has its marker (a reader's check before any work)."""
        n, total = self.n_markers(), self.config.n_maps()
        if n < total:
            raise ValueError(
                f"store {str(self.path)!r} holds {n} of {total} maps: rerun `rps-rs sweep` with its config to finish it"
            )

    def n_markers(self) -> int:
        """Number of marker files (not verified; for progress and messages)."""
        return sum(1 for p in (self.path / MARKERS).glob("*.json") if not p.name.startswith("."))  # no temporaries
