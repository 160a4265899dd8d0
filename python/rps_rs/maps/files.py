"""HEALPix maps to files: Mollweide images (healpy, matplotlib Agg) and FITS.

Grey pixels: a value above the cut-off, or no value at all (NaN: the user
has no solution), both drawn as healpy's "unseen" colour; the title says
how many of each. Figures are drawn and written by :mod:`rps_rs.paper.style`
(the style and the atomic writer of every figure), the FITS file through
:func:`rps_rs.io.outputs.write_atomic`; all byte-for-byte reproducibly (no time
stamps in PNG, PDF or FITS).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..io import outputs
from ..paper import style

__all__ = ["GREY_RGB", "validate_map", "map_title", "mollweide_figure", "render_mollweide", "write_fits_map"]

#: The grey of excluded pixels, RGB in 0..1 (matplotlib's "grey", #808080).
GREY_RGB = (128 / 255, 128 / 255, 128 / 255)


def validate_map(values) -> np.ndarray:
    """The map as a float64 (Npix,) array; ValueError unless Npix = 12 Nside^2 for a power-of-two Nside."""
    import healpy as hp

    m = np.asarray(values)
    if m.ndim != 1 or m.dtype.kind not in "fiu" or not hp.isnpixok(m.size):
        raise ValueError(
            f"a HEALPix map must be a 1-D numeric array of 12*nside**2 values (48, 192, 768, 3072, ...), "
            f"got shape {m.shape} dtype {m.dtype}"
        )
    return m.astype(np.float64)


def map_title(quantity: str, *, t_hours: float, radius_km: float, satellites, case: str) -> str:
    """Title line: quantity, user time (h), sphere radius (km), the four satellites and the case."""
    sats = ", ".join(str(int(s)) for s in satellites)
    return f"{quantity}   t = {t_hours:g} h   R = {radius_km:g} km   satellites {sats}   case {case}"


def mollweide_figure(
    values,
    *,
    title: str,
    unit: str,
    cutoff: float | None = None,
    cmap: str = "jet",
    flip: str = "geo",
    scale: tuple | None = None,
):
    """Draw a RING-ordered HEALPix map in Mollweide projection.

    Values above ``cutoff`` and missing values (NaN) are grey; the colour scale spans the
    remaining finite values.

    Parameters
    ----------
    values : array_like, shape (12 nside^2,)
        The map, in ``unit``; NaN means no value.
    title : str
        Title line.
    unit : str
        Unit of the values (colour-bar label).
    cutoff : float or None, optional
        Grey above it (None: no cut-off).
    cmap : str, optional
        Colour map (default "jet").
    flip : str, optional
        ``"geo"``: the sphere seen from outside, longitude growing to the right.
    scale : (float, float) or None, optional
        Fixed colour-scale limits (e.g. shared by the frames of an animation); None: the
        coloured pixels' own minimum and maximum.

    Returns
    -------
    figure : matplotlib.figure.Figure
        The caller closes it.
    counts : dict
        ``n_above_cutoff``, ``n_no_value`` and the colour-scale limits ``scale_min``,
        ``scale_max`` (None if no pixel is coloured).

    Raises
    ------
    ValueError
        For a malformed map or a non-finite cut-off.
    """
    import healpy as hp

    plt = style.pyplot()
    m = validate_map(values)
    if cutoff is not None and not math.isfinite(cutoff):
        raise ValueError(f"cutoff must be a finite number or None, got {cutoff!r}")
    no_value = ~np.isfinite(m)
    above = np.zeros_like(no_value) if cutoff is None else (~no_value) & (m > cutoff)
    shown = np.where(no_value | above, hp.UNSEEN, m)
    coloured = shown[~(no_value | above)]
    lo = float(coloured.min()) if coloured.size else None
    hi = float(coloured.max()) if coloured.size else None
    if scale is not None:
        lo, hi = float(scale[0]), float(scale[1])
    grey = []
    if cutoff is not None:
        grey.append(f"{int(above.sum())} above {cutoff:g} {unit}")
    grey.append(f"{int(no_value.sum())} without a value")
    hp.mollview(
        shown,
        title=title,
        unit=unit,
        cmap=cmap,
        badcolor="grey",
        bgcolor="white",
        flip=flip,
        min=lo if lo is not None else 0.0,
        max=hi if hi is not None else 1.0,
        nest=False,
        format="%.3g",
    )
    fig = plt.gcf()
    fig.text(0.5, 0.015, "grey pixels: " + ", ".join(grey), ha="center", va="bottom", fontsize=9)
    counts = {"n_above_cutoff": int(above.sum()), "n_no_value": int(no_value.sum()), "scale_min": lo, "scale_max": hi}
    return fig, counts


def render_mollweide(
    values,
    png_path,
    *,
    title: str,
    unit: str,
    cutoff: float | None = None,
    pdf_path=None,
    cmap: str = "jet",
    flip: str = "geo",
    dpi: int = style.DPI,
) -> dict:
    """:func:`mollweide_figure` written to ``png_path`` (and ``pdf_path``), atomically.

    Parameters
    ----------
    values, title, unit, cutoff, cmap, flip
        As :func:`mollweide_figure`.
    png_path : str or pathlib.Path
        PNG destination.
    pdf_path : str, pathlib.Path or None, optional
        PDF destination (None: no PDF).
    dpi : int, optional
        PNG resolution.

    Returns
    -------
    dict
        The counts of :func:`mollweide_figure`.
    """
    with style.figure_style():
        fig, counts = mollweide_figure(values, title=title, unit=unit, cutoff=cutoff, cmap=cmap, flip=flip)
        try:
            style.save_figure(fig, png_path, pdf_path, dpi=dpi)
        finally:
            style.pyplot().close(fig)
    return counts


def write_fits_map(path, values, *, unit: str, column_name: str, extra_header=()) -> Path:
    """Write a RING-ordered HEALPix map to a FITS file with healpy, atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        Destination.
    values : array_like, shape (12 nside^2,)
        The map; NaN (no value) is stored as healpy's UNSEEN (-1.6375e30).
    unit : str
        Column unit.
    column_name : str
        Column name.
    extra_header : iterable of (str, object), optional
        Further header cards.

    Returns
    -------
    pathlib.Path
    """
    import healpy as hp

    m = validate_map(values)
    m = np.where(np.isfinite(m), m, hp.UNSEEN)
    return outputs.write_atomic(
        path,
        lambda tmp: hp.write_map(
            str(tmp),
            m,
            nest=False,
            dtype=np.float64,
            coord="C",
            column_names=[column_name],
            column_units=unit,
            extra_header=list(extra_header),
            overwrite=True,
        ),
    )
