"""Whole chunks of a Zarr v3 array encoded, written and read back with the array's own codecs, synchronously.

A sweep writes every map as whole chunks (one per variable). Going through
``zarr.Array.__setitem__`` and ``__getitem__`` costs ~1 ms of zarr's
asynchronous machinery per chunk (selection, an event-loop round trip, a
thread hop per codec) against ~0.2 ms for the encoding itself, so with five
variables a map spent more time in zarr than in its own Python glue. Here a
:class:`ChunkFile` takes the array's codec chain from its metadata (the same
``BytesCodec``, ``ZstdCodec`` … objects zarr uses) and runs their
synchronous encode and decode (``zarr.abc.codec.SupportsSyncCodec``) in this
thread, and writes the chunk file at the key zarr's chunk-key encoding names,
through a temporary file renamed into place as zarr's ``LocalStore`` does. The
bytes are those zarr writes (tested against ``Array.__setitem__``), so the
store stays a plain Zarr store that ``xarray.open_zarr`` reads.

:func:`chunk_files` gives None when the array is not one this covers (Zarr
format 2, a store that is not a local directory, an array-to-array codec, a
codec without a synchronous path); the store then writes through zarr's
``__setitem__``/``__getitem__``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Optional

import numpy as np

__all__ = ["ChunkFile", "chunk_files", "write_whole", "PARTIAL"]

#: Suffix of the temporary file beside a file that :func:`write_whole` writes before its rename.
PARTIAL = ".rps-partial"


def write_whole(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through ``.<name>.rps-partial`` renamed over it (atomic).

    The temporary name is fixed per file (not random, unlike :func:`rps_rs.io.outputs.write_atomic`):
    a map whose writer was killed mid-write is rerun by Dask and its rerun writes and renames the
    same temporary, so no stray file outlives the sweep. No fsync: a sweep's files are checked by
    their hashes when it resumes (:meth:`rps_rs.sweep.store.SweepStore.verified_done`), not trusted.
    """
    tmp = path.with_name(f".{path.name}{PARTIAL}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


class ChunkFile:
    """Encode, write, read and decode whole chunks of one zarr array (regular grid, local directory store)."""

    def __init__(self, array: Any):
        from zarr.core.buffer import default_buffer_prototype

        meta = array.metadata
        root = Path(array.store_path.store.root)
        self._dir = root / array.path if array.path else root
        self._meta = meta
        self.shape = tuple(meta.chunk_grid.chunk_shape)
        self.dtype = np.dtype(array.dtype)
        self._proto = default_buffer_prototype()
        spec = meta.get_chunk_spec((0,) * len(self.shape), array.async_array.config, self._proto)
        self._spec = spec
        self._array_bytes = meta.codecs[0].evolve_from_array_spec(spec)
        self._bytes_bytes = [c.evolve_from_array_spec(spec) for c in meta.codecs[1:]]
        #: Whether a chunk written through this object was decoded back to its values (the store's
        #: read-back decodes the first one, then compares bytes only).
        self.round_trip_checked = False

    def path(self, chunk: tuple) -> Path:
        """The chunk's file (its key under the array's chunk-key encoding)."""
        return self._dir / self._meta.encode_chunk_key(tuple(chunk))

    def encode(self, values: np.ndarray) -> bytes:
        """The bytes zarr stores for a whole chunk holding ``values`` (C order, the chunk's shape)."""
        a = np.ascontiguousarray(values, dtype=self.dtype).reshape(self.shape)
        buf = self._array_bytes._encode_sync(self._proto.nd_buffer.from_numpy_array(a), self._spec)
        for codec in self._bytes_bytes:
            buf = codec._encode_sync(buf, self._spec)
        return buf.to_bytes()

    def decode(self, data: bytes) -> np.ndarray:
        """The chunk's values from its stored bytes (the chunk's shape)."""
        buf = self._proto.buffer.from_bytes(data)
        for codec in reversed(self._bytes_bytes):
            buf = codec._decode_sync(buf, self._spec)
        return np.asarray(self._array_bytes._decode_sync(buf, self._spec).as_numpy_array()).reshape(self.shape)

    def write(self, chunk: tuple, values: np.ndarray) -> bytes:
        """Write one whole chunk (:func:`write_whole`); returns the bytes written, for the read-back
        (:meth:`stored`) that catches a chunk cut short."""
        target = self.path(chunk)
        target.parent.mkdir(parents=True, exist_ok=True)
        data = self.encode(values)
        write_whole(target, data)
        return data

    def stored(self, chunk: tuple) -> bytes:
        """The chunk's bytes as stored (FileNotFoundError if it was never written)."""
        return self.path(chunk).read_bytes()

    def read(self, chunk: tuple) -> np.ndarray:
        """The chunk's values as stored (FileNotFoundError if it was never written)."""
        return self.decode(self.stored(chunk))


def chunk_files(group: Any, names) -> Optional[dict]:
    """{name: ChunkFile} for the arrays ``names`` of ``group``, or None if any is not covered (see the module)."""
    try:
        from zarr.abc.codec import ArrayBytesCodec, BytesBytesCodec, SupportsSyncCodec
        from zarr.core.chunk_grids import RegularChunkGrid
        from zarr.core.metadata.v3 import ArrayV3Metadata
        from zarr.storage import LocalStore
    except ImportError:  # zarr 2 (or a zarr 3 that moved these): zarr's own item access
        return None
    files = {}
    for name in names:
        array = group[name]
        meta = array.metadata
        codecs = getattr(meta, "codecs", ())
        if (
            not isinstance(meta, ArrayV3Metadata)
            or not isinstance(meta.chunk_grid, RegularChunkGrid)
            or not isinstance(array.store_path.store, LocalStore)
            or not codecs
            or not isinstance(codecs[0], ArrayBytesCodec)
            or not all(isinstance(c, BytesBytesCodec) for c in codecs[1:])
            or not all(isinstance(c, SupportsSyncCodec) for c in codecs)
        ):
            return None
        files[name] = ChunkFile(array)
    return files
