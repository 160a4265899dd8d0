"""Parameter sweeps of U-error maps on Dask distributed into one Zarr store (``rps-rs sweep``).

:mod:`.config` reads and validates the TOML grid, :mod:`.grid` expands it into
maps, :mod:`.worker` computes one map with the map pipeline of
:mod:`rps_rs.maps`, :mod:`.store` lays out and verifies the Zarr store,
:mod:`.runner` drives the maps through a Dask cluster (or serially), and
:mod:`.animate` and :mod:`.summary` read a finished store.
"""
