"""Animations of a sweep store: one Mollweide frame per value of one axis, one fixed colour scale.

The frames are drawn by :func:`rps_rs.maps.files.mollweide_figure` (the map
plotting of ``rps-rs map``: grey above the config's ``cutoff_km`` for Δ_d and
where there is no value), with the colour scale fixed over all frames and the
frame's parameters in its title. GIF through Pillow; MP4 through ffmpeg when it
is on PATH.
"""

from __future__ import annotations

import io
import shutil
import subprocess
from pathlib import Path
from typing import Sequence

import numpy as np

from ..io import outputs
from ..maps.files import mollweide_figure
from ..paper import style
from .store import open_dataset

__all__ = ["animate", "parse_selection", "FORMATS", "OVER_ALIASES", "ANIMATED_VARIABLES"]

#: Output formats by file suffix.
FORMATS = (".gif", ".mp4")
#: Short names of axes for ``--over``.
OVER_ALIASES = {"t": "t_hours", "r": "radius_km", "h": "height_m"}
#: Per-pixel variables that can be animated, with the unit shown and the factor from stored to shown values.
ANIMATED_VARIABLES = {
    "delta_d_m": ("km", 1e-3),
    "delta_t_m": ("km", 1e-3),
    "jacobian": ("", 1.0),
    "tetra_volume": ("", 1.0),
    "status": ("", 1.0),
    "n_visible": ("satellites", 1.0),
}


def _coordinate(ds, axis: str, text: str):
    values = ds[axis].values
    if values.dtype.kind == "f":
        try:
            v = float(text)
        except ValueError:
            v = None
        hit = [i for i, x in enumerate(values) if v is not None and x == v]
    else:
        hit = [i for i, x in enumerate(values) if str(x) == text]
    if not hit:
        shown = ", ".join(f"{x:g}" if values.dtype.kind == "f" else str(x) for x in values)
        raise ValueError(f"--select {axis}={text}: no such value; {axis} has {shown}")
    return values[hit[0]]


def parse_selection(ds, axes: Sequence[str], over: str, items: Sequence[str]) -> dict:
    """``["case=all", "radius_km=15000"]`` -> {axis: coordinate value} for every axis but ``over``.

    An axis with one value needs no ``--select``; every other axis needs exactly one.

    Raises
    ------
    ValueError
        For a malformed item, an unknown axis, ``over`` itself, a value the axis lacks, or an
        axis left unselected (naming its values).
    """
    chosen = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key or not text:
            raise ValueError(f"--select {item!r}: expected AXIS=VALUE, e.g. case=all")
        if key not in axes:
            raise ValueError(f"--select {item!r}: unknown axis {key!r}; axes: {', '.join(axes)}")
        if key == over:
            raise ValueError(f"--select {item!r}: {key} is the --over axis (every value becomes a frame)")
        if key in chosen:
            raise ValueError(f"--select {item!r}: {key} selected twice")
        chosen[key] = _coordinate(ds, key, text)
    for axis in axes:
        if axis != over and axis not in chosen:
            values = ds[axis].values
            if len(values) > 1:
                shown = ", ".join(f"{x:g}" if values.dtype.kind == "f" else str(x) for x in values)
                raise ValueError(f"--select {axis}=VALUE is needed: the store has {len(values)} values ({shown})")
            chosen[axis] = values[0]
    return chosen


def _label(name: str, value) -> str:
    return f"{name} = {value:g}" if isinstance(value, (float, np.floating)) else f"{name} = {value}"


def animate(store, var: str, over: str, out, *, select: Sequence[str] = (), fps: float = 2.0) -> Path:
    """Write an animation of ``var`` over the axis ``over`` to ``out`` (.gif or .mp4).

    Parameters
    ----------
    store : str or pathlib.Path
        A complete sweep store.
    var : str
        One of :data:`ANIMATED_VARIABLES`.
    over : str
        The axis whose values become frames (an axis name, or ``t``, ``r``, ``h``).
    out : str or pathlib.Path
        Output file; its suffix chooses GIF (Pillow) or MP4 (ffmpeg).
    select : sequence of str, optional
        ``AXIS=VALUE`` for each other axis with more than one value.
    fps : float, optional
        Frames per second (default 2).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        Before any work: an unknown variable, axis or value, a missing selection, an incomplete
        store, an unknown suffix, MP4 without ffmpeg, a bad frame rate.
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"--out {str(out)!r}: valid file names end in {' or '.join(FORMATS)}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError(f"--out {str(out)!r}: MP4 needs ffmpeg on PATH, which is not there; write a .gif instead")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not 0 < fps <= 60:
        raise ValueError(f"--fps {fps!r}: expected a frame rate 0 < fps <= 60")
    if var not in ANIMATED_VARIABLES:
        raise ValueError(f"--var {var!r}: unknown; valid: {', '.join(ANIMATED_VARIABLES)}")
    ds, config, sweep = open_dataset(store)
    if var not in ds.data_vars:
        raise ValueError(f"--var {var!r}: this store has no {var} (in-view maps only)")
    axes = [n for n, _ in config.axes()]
    axis = OVER_ALIASES.get(over, over)
    if axis not in axes:
        raise ValueError(f"--over {over!r}: unknown axis; valid: {', '.join(axes)} (t for t_hours)")
    chosen = parse_selection(ds, axes, axis, select)
    sweep.require_complete()
    outputs.prepare_output_dir(out.parent)

    unit, factor = ANIMATED_VARIABLES[var]
    frames = np.asarray(ds[var].sel(chosen).transpose(axis, "pixel").values, dtype=np.float64) * factor
    cutoff = config.cutoff_km if var == "delta_d_m" else None
    coloured = frames[np.isfinite(frames) & (frames <= cutoff if cutoff is not None else True)]
    scale = (float(coloured.min()), float(coloured.max())) if coloured.size else (0.0, 1.0)
    fixed = "   ".join(_label(k, v) for k, v in chosen.items())
    pngs = []
    with style.figure_style():
        for value, frame in zip(ds[axis].values, frames):
            title = f"{var} ({unit})   {_label(axis, value)}   {fixed}" if unit else f"{var}   {_label(axis, value)}"
            fig, _ = mollweide_figure(frame, title=title, unit=unit, cutoff=cutoff, scale=scale)
            try:
                buf = io.BytesIO()
                fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
                pngs.append(buf.getvalue())
            finally:
                style.pyplot().close(fig)
    writer = _write_gif if suffix == ".gif" else _write_mp4
    return outputs.write_atomic(out, lambda tmp: writer(tmp, pngs, fps))


def _write_gif(path: Path, pngs: list, fps: float) -> None:
    from PIL import Image

    images = [Image.open(io.BytesIO(p)).convert("RGB") for p in pngs]
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)


def _write_mp4(path: Path, pngs: list, fps: float) -> None:
    cmd = ["ffmpeg", "-y", "-loglevel", "error", "-f", "image2pipe", "-framerate", f"{fps:g}", "-i", "-"]
    cmd += ["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4", str(path)]
    done = subprocess.run(cmd, input=b"".join(pngs), capture_output=True, check=False)
    if done.returncode != 0:
        raise OSError(f"ffmpeg failed ({done.returncode}): {done.stderr.decode(errors='replace').strip()[:300]}")
