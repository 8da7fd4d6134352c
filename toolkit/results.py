"""The results folder of a run (docs/design.md §5): summary.json, timeseries.csv, checkpoint.

Every model writes through these helpers, so that validation and users read
one format: ``timeseries.csv`` opens in pandas with ``t_s`` as first column and
units in every column name; ``summary.json`` echoes the scene and reports the
model, wall and simulated time, ledger errors and headline metrics.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from . import outdir

SUMMARY = "summary.json"
TIMESERIES = "timeseries.csv"
CHECKPOINT = "checkpoint.json"


def not_reached(t_s):
    """An event time for summary.json: None ("not reached", written null) when it is NaN."""
    return None if t_s is None or (isinstance(t_s, (float, np.floating)) and math.isnan(t_s)) else float(t_s)


def _jsonable(value, path: str = "", non_finite: list | None = None):
    """Plain JSON values; a non-finite float becomes the string "nan", "inf" or "-inf" and its
    key path is appended to ``non_finite`` (None stays null: "not reached")."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v, f"{path}.{k}" if path else str(k), non_finite) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, f"{path}[{i}]", non_finite) for i, v in enumerate(value)]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        if math.isfinite(v):
            return v
        if non_finite is not None:
            non_finite.append(path)
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def atomic_write_text(path: Path, text: str) -> None:
    """Write a file so that a crash never leaves it half written (toolkit.outdir)."""
    outdir.atomic_write_text(path, text)


def write_summary(out_dir: Path, *, scene, model: str, wall_time_s: float, sim_time_s: float,
                  ledger: dict, metrics: dict, plan_text: str = "", extra: dict | None = None) -> Path:
    """Write ``summary.json``.

    Non-finite numbers are written as the strings "nan", "inf", "-inf" and their key
    paths listed in ``non_finite_keys`` (``has_non_finite`` true); null means "not
    reached" (an event that did not happen, :func:`not_reached`).
    """
    summary = {
        "scene": _jsonable(scene),
        "model": model,
        "wall_time_s": wall_time_s,
        "sim_time_s": sim_time_s,
        "ledger": ledger,
        "metrics": metrics,
        "plan": plan_text,
    }
    if extra:
        summary.update(extra)
    path = Path(out_dir) / SUMMARY
    bad: list[str] = []
    doc = _jsonable(summary, "", bad)
    doc["has_non_finite"] = bool(bad)
    doc["non_finite_keys"] = bad
    atomic_write_text(path, json.dumps(doc, indent=2))
    return path


def write_timeseries(out_dir: Path, columns: dict[str, np.ndarray]) -> Path:
    """Write ``timeseries.csv``; the first column must be ``t_s``."""
    names = list(columns)
    if not names or names[0] != "t_s":
        raise ValueError(f"the first time-series column must be 't_s', got {names[:1]}")
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    lines = [",".join(names)]
    lines += [",".join(f"{v:.10g}" for v in row) for row in data]
    path = Path(out_dir) / TIMESERIES
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


def read_summary(out_dir: Path) -> dict:
    return json.loads((Path(out_dir) / SUMMARY).read_text())
