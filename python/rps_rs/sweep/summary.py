"""Percentiles of a sweep store against its axes: Δ_d (km) and |J|, as CSV tables and figures.

``maps.csv``: one row per map (its coordinates, then the 5th, 25th, 50th, 75th
and 95th percentiles over its pixels of Δ_d in km and of |J|, and the number of
pixels without a value). For each axis with more than one value,
``<axis>.csv`` and ``<axis>.png``: the same percentiles over the pixels of
every map at each value of that axis (the other axes pooled).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..io import outputs
from ..paper import style
from .store import open_dataset

__all__ = ["PERCENTILES", "QUANTITIES", "sweep_summary"]

#: Percentiles reported.
PERCENTILES = (5, 25, 50, 75, 95)
#: The summarised quantities: column prefix -> (variable, transform to the shown value, label).
QUANTITIES: dict = {
    "delta_d_km": ("delta_d_m", lambda v: v / 1000.0, "Δ_d (km)"),
    "abs_jacobian": ("jacobian", np.abs, "|J|"),
}


def _percentiles(values: np.ndarray) -> list:
    finite = values[np.isfinite(values)]
    if not finite.size:
        return [float("nan")] * len(PERCENTILES)
    return [float(x) for x in np.percentile(finite, PERCENTILES)]


def _header(first: list) -> list:
    cols = list(first)
    for prefix in QUANTITIES:
        cols += [f"{prefix}_p{p}" for p in PERCENTILES]
    return [*cols, "n_no_value"]


def _csv(rows: list) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for row in rows:
        w.writerow([repr(x) if isinstance(x, float) else x for x in row])
    return buf.getvalue()


def _figure(axis: str, values, table: dict, path: Path) -> None:
    numeric = all(isinstance(v, (float, np.floating)) for v in values)
    x = np.asarray(values, dtype=np.float64) if numeric else np.arange(len(values))
    plt = style.pyplot()
    with style.figure_style():
        fig, axes = plt.subplots(1, len(QUANTITIES), figsize=(10, 4))
        try:
            for ax, (prefix, (_, _, label)) in zip(axes, QUANTITIES.items()):
                p = np.array(table[prefix])  # (n_values, n_percentiles)
                ax.fill_between(x, p[:, 0], p[:, 4], alpha=0.2, label="5-95 %")
                ax.fill_between(x, p[:, 1], p[:, 3], alpha=0.4, label="25-75 %")
                ax.plot(x, p[:, 2], marker="o", label="median")
                ax.set_xlabel(axis)
                ax.set_ylabel(label)
                if not numeric:
                    ax.set_xticks(x, [str(v) for v in values], rotation=30, ha="right")
                ax.legend(fontsize=8)
            fig.suptitle(f"percentiles over the pixels of every map, against {axis}")
            fig.tight_layout()
            outputs.write_atomic(path, lambda tmp: style.save_png(fig, tmp))
        finally:
            plt.close(fig)


def sweep_summary(store, out_dir) -> list:
    """Write ``maps.csv`` and, per axis with several values, ``<axis>.csv`` and ``<axis>.png`` into ``out_dir``.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    ValueError
        If ``store`` is not a complete sweep store.
    rps_rs.OutputError
        If ``out_dir`` cannot be created or written.
    """
    ds, config, sweep = open_dataset(store)
    sweep.require_complete()
    out = outputs.prepare_output_dir(out_dir)
    axes = config.axes()
    names = [n for n, _ in axes]
    data = {prefix: f(np.asarray(ds[var].values, dtype=np.float64)) for prefix, (var, f, _) in QUANTITIES.items()}
    no_value = ~np.isfinite(np.asarray(ds["delta_d_m"].values))
    rows = [_header(names)]
    for idx in np.ndindex(*[len(v) for _, v in axes]):
        row = [axes[a][1][i] for a, i in enumerate(idx)]
        for prefix in QUANTITIES:
            row += _percentiles(data[prefix][idx])
        rows.append([*row, int(no_value[idx].sum())])
    written = [outputs.write_text_atomic(out / "maps.csv", _csv(rows))]
    for a, (axis, values) in enumerate(axes):
        if len(values) < 2:
            continue
        table: dict = {prefix: [] for prefix in QUANTITIES}
        axis_rows = [_header([axis])]
        for i, value in enumerate(values):
            row = [value]
            for prefix in QUANTITIES:
                p = _percentiles(np.take(data[prefix], i, axis=a))
                table[prefix].append(p)
                row += p
            axis_rows.append([*row, int(np.take(no_value, i, axis=a).sum())])
        written.append(outputs.write_text_atomic(out / f"{axis}.csv", _csv(axis_rows)))
        _figure(axis, values, table, out / f"{axis}.png")
        written.append(out / f"{axis}.png")
    return written
