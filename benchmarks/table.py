"""The runner's one table: rows of pairings, checked and formatted as Markdown.

A row is a dict with the keys of :data:`COLUMNS`: ``quantity`` (str),
``ours`` and ``peer`` (str, with units), ``ratio`` (float; the quantity says
whether it is peer/ours or ours/peer), ``target`` (str such as "≥ 3×") and
``met`` (bool, or None for a row given for information, without a target).
A module that could not run gives a note instead (a row with ``note`` and
``quantity`` only).
"""

from __future__ import annotations

import math

COLUMNS = ("quantity", "ours", "peer", "ratio", "target", "met")


def check_row(row: dict) -> dict:
    """The row itself, or ValueError naming the missing or mistyped key."""
    if "note" in row:
        return row
    missing = [k for k in COLUMNS if k not in row]
    if missing:
        raise ValueError(f"pairing row {row.get('quantity', row)!r}: missing keys {missing}")
    if not (row["met"] is None or isinstance(row["met"], bool)):
        raise ValueError(f"pairing row {row['quantity']!r}: met must be a bool or None, got {row['met']!r}")
    float(row["ratio"])
    return row


def format_ratio(r: float) -> str:
    """A ratio with three significant digits, or "—" when not finite."""
    return f"{r:.3g}×" if math.isfinite(r) else "—"


def markdown(rows: list[dict], header: dict[str, str]) -> str:
    """The header facts as a list, then the rows as a Markdown table (notes below it)."""
    lines = [f"- {k}: {v}" for k, v in header.items()]
    lines += ["", "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    notes = []
    for row in map(check_row, rows):
        if "note" in row:
            notes.append(f"- {row['quantity']}: {row['note']}")
            continue
        cells = [str(row["quantity"]), str(row["ours"]), str(row["peer"]), format_ratio(float(row["ratio"]))]
        cells += [str(row["target"]), "—" if row["met"] is None else "yes" if row["met"] else "no"]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    if notes:
        lines += ["", "Not run:", *notes]
    return "\n".join(lines)
