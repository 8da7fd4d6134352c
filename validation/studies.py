"""Validation studies over a sweep file's conditions, run by the sweep engine (:func:`cdmelt.sweep.run_sweep`).

:func:`run_study` runs every case of a sweep file into its own folder under a validation case's folder,
writes ``sweep.csv`` there and skips a case already done with the same hash (its scene as built, runner
and model: :func:`cdmelt.sweep.case_hash`; the code's version is not in it, so a report folder reused
after a change of the models keeps the earlier results of its cases). The cases run one after the other
in the suite's process (``workers = 1``, the sweep's synchronous mode) or on a local Dask cluster of
``workers`` processes. A failed case raises :class:`StudyError` naming it, so the validation case is
reported as crashed, as it is when a model run inside it raises; with ``allow_failed`` (a study in which a
run that stops is a result) the failed cases are returned with their status and one-line error instead.

What a study compares is read back from each case's ``summary.json`` (floats written in full, so a value
equals the one the run computed) and, for plots, ``timeseries.csv`` (ten significant digits).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cdmelt.toolkit.errors import CdmeltError, ConfigError

SWEEPS = Path(__file__).resolve().parent / "cases" / "sweeps"


class StudyError(CdmeltError):
    """A case of a validation study's sweep did not finish."""


@dataclass(frozen=True)
class StudyCase:
    """One case of a study: label, design values (key -> value), folder, ``summary.json`` (empty for a failed
    case), status (``done`` or ``failed``), the one-line error of a failed case and the case's wall time [s]
    (``case.json``: the runner's call, None where the worker could not record it)."""

    label: str
    values: dict
    folder: Path
    summary: dict
    status: str = "done"
    error: str = ""
    wall_s: float | None = None

    def metric(self, *path: str) -> float:
        """A number of ``summary.json``'s metrics by its key path; NaN for null (an event not reached)."""
        node = self.summary["metrics"]
        for key in path:
            node = node[key]
        return math.nan if node is None else float(node)

    def timeseries(self) -> dict[str, np.ndarray]:
        """The case's ``timeseries.csv``: column name -> array (empty fields as NaN)."""
        with open(self.folder / "timeseries.csv", newline="") as fh:
            rows = list(csv.reader(fh))
        data = np.array([[float(v) if v else math.nan for v in row] for row in rows[1:]], dtype=float)
        return {name: data[:, j] for j, name in enumerate(rows[0])}


def run_study(sweep_file: str | Path, out: str | Path, model: str | None = None, runner: str | None = None,
              labels=None, workers: int = 1, fixed: tuple[str, ...] = (), allow_failed: bool = False) -> list[StudyCase]:
    """Run the cases of ``sweep_file`` into ``out`` (``out/<label>``, ``out/sweep.csv``) and return them in
    the sweep file's order. ``model``: the model to run instead of the sweep file's (one of
    :data:`cdmelt.sweep.design.MODELS`); ``runner``: the runner instead of the sweep file's (one of
    :data:`cdmelt.sweep.runner.RUNNERS`); ``labels``: only the cases with these labels (default all);
    ``workers``: 1 runs the cases here, more on a local cluster; ``fixed``: overrides put before every case's
    own (e.g. ``outputs.fields=false``: a study that reads only the summaries writes no profiles);
    ``allow_failed``: return failed cases (status ``failed``, their error, an empty summary) instead of raising
    :class:`StudyError` (a case not run, ``pending``, raises either way)."""
    from cdmelt.sweep import load_sweep, run_sweep
    from cdmelt.sweep.design import MODELS
    from cdmelt.sweep.runner import RUNNERS, read_summary

    sweep = load_sweep(sweep_file)
    if model is not None:
        if model not in MODELS:
            raise ConfigError(f"run_study: model = {model!r}; allowed: {', '.join(MODELS)}")
        sweep = dataclasses.replace(sweep, model=model)
    if runner is not None:
        if runner not in RUNNERS:
            raise ConfigError(f"run_study: runner = {runner!r}; allowed: {', '.join(RUNNERS)}")
        sweep = dataclasses.replace(sweep, runner=runner)
    if labels is not None:
        known = [c.label for c in sweep.cases]
        unknown = [x for x in labels if x not in known]
        if unknown or not labels:
            raise ConfigError(f"run_study: labels = {list(labels)!r}; allowed: a non-empty list of {', '.join(known)}")
        sweep = dataclasses.replace(sweep, cases=tuple(c for c in sweep.cases if c.label in labels))
    if fixed:
        sweep = dataclasses.replace(sweep, cases=tuple(dataclasses.replace(c, overrides=tuple(fixed) + c.overrides)
                                                       for c in sweep.cases))
    if not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"run_study: workers = {workers!r} is out of range; allowed: an integer >= 1")
    out = Path(out)
    if workers == 1:
        result = run_sweep(sweep, out, progress=False, in_process=True)
    else:
        result = run_sweep(sweep, out, progress=False, workers=workers)
    accepted = ("done", "failed") if allow_failed else ("done",)
    for row in result.rows:
        if row["status"] not in accepted:
            raise StudyError(f"study {Path(sweep_file).name}: case {row['label']!r} is {row['status']}"
                             + (f": {row['error']}" if row.get("error") else ""))
    rows = {row["label"]: row for row in result.rows}
    return [StudyCase(c.label, dict(c.values), result.out / c.label,
                      read_summary(result.out / c.label) if rows[c.label]["status"] == "done" else {},
                      rows[c.label]["status"], rows[c.label].get("error") or "", rows[c.label].get("wall_s"))
            for c in sweep.cases]


__all__ = ["SWEEPS", "StudyCase", "StudyError", "run_study"]
