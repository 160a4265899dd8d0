"""Benchmarks of rps-rs against its peers (not tests; results go to BENCHMARKS.md).

``python -m benchmarks`` runs every pairing of every ``bench_*.py`` module here
and prints one table (``benchmarks/runner.py``). Each module keeps its own
``main()`` and exposes ``pairings(quick: bool = False) -> list[dict]``, rows
with the keys of :data:`benchmarks.table.COLUMNS`.
"""
