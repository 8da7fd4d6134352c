"""``sweep.csv``: one row per case, label, every design key's value, status, wall time, the one-line error
and the run's headline metrics (``summary.json``'s ``metrics``, nested keys joined with ``.``; a pair of
numbers such as the gasifier's (mean, std) becomes ``key`` and ``key.std``).

Status is ``done``, ``failed`` or ``pending`` (not run, or interrupted). The file is rewritten whole and
atomically after every finished case, so an interrupted sweep leaves a consistent table.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from cdmelt.toolkit.results import atomic_write_text

TABLE = "sweep.csv"
FIXED_COLUMNS = ("label", "status", "wall_s", "error")


def _scalar(v) -> bool:
    return v is None or isinstance(v, (bool, int, float, str))


def flatten_metrics(metrics: dict, prefix: str = "") -> dict:
    """Scalars of a nested metrics mapping under dotted keys; lists of two numbers as key and key.std,
    other short lists of numbers as key.0, key.1, ...; longer lists and other values are left out."""
    out = {}
    for k, v in (metrics or {}).items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            out.update(flatten_metrics(v, key))
        elif isinstance(v, (list, tuple)):
            if all(isinstance(x, (int, float)) or x is None for x in v):
                if len(v) == 2:
                    out[key], out[f"{key}.std"] = v
                elif len(v) <= 4:
                    out.update({f"{key}.{i}": x for i, x in enumerate(v)})
        elif _scalar(v):
            out[key] = v
    return out


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


def case_row(label: str, values: dict, record: dict | None, summary: dict) -> dict:
    """The table row of one case from its design values, ``case.json`` record and ``summary.json``."""
    row = {"label": label, **values}
    if record is None:
        row.update(status="pending", wall_s=None, error="")
        return row
    row.update(status=record["status"], wall_s=record.get("wall_s"), error=record.get("error", ""))
    if record["status"] == "done":
        row.update(flatten_metrics(summary.get("metrics", {})))
    return row


def write_table(out_dir: Path, keys: tuple[str, ...], rows: list[dict]) -> Path:
    """Write ``sweep.csv`` (columns: label, design keys, status, wall_s, error, then the metrics in order of
    first appearance)."""
    columns = ["label", *keys, "status", "wall_s", "error"]
    for r in rows:
        for k in r:
            if k not in columns:
                columns.append(k)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({c: _cell(r.get(c)) for c in columns})
    path = Path(out_dir) / TABLE
    atomic_write_text(path, buf.getvalue())
    return path
