"""One case of a sweep, run in its own folder (on a Dask worker or in this process).

:func:`run_case` runs the case with a named runner and writes ``case.json`` (hash, status, wall time, the
one-line error of a failed case) atomically last, so a folder with ``case.json`` status ``done`` and the
same hash is a finished case and any other folder is run again. Each start appends the worker's process id
to ``attempts.log`` (a case whose worker was killed shows two starts).

Runners (:data:`RUNNERS`):

- ``run``: the ``cdmelt run`` sub-command itself (``cdmelt.cli``), with the case's overrides as ``--set``
  and the sweep's ``model`` as ``--model``: the case folder is what ``cdmelt run --out`` writes.
- ``gasifier_steady``: the 1D gasifier (:mod:`reduced.gasifier1d`) from its relaxed start to the steady
  state by the window criterion (as the validation sensitivity study), written by
  :func:`reduced.gasifier1d.run.write_results`; its metrics are (mean, std) over the judged steps.
- ``nonfloating_bed_fields``: the full model on one (K, eta) pair of the non-floating ice bed to each time
  at which the validation study measures the bed (porosity, the alpha_f = 0.8 interface):
  :func:`validation.cases_full_stability.write_nonfloating_case` (the run in ``run/``, the measures in
  ``bed_fields.json``); the sweep's ``model`` is not used.
"""

from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

from cdmelt.toolkit.errors import CdmeltError
from cdmelt.toolkit.results import SUMMARY, atomic_write_text

CASE_FILE = "case.json"
ATTEMPTS_FILE = "attempts.log"
DONE, FAILED = "done", "failed"


def _run_cli(scene_path: str, overrides: tuple, out: Path, model: str | None) -> None:
    from cdmelt import cli

    argv = ["run", scene_path, "--out", str(out)]
    for o in overrides:
        argv += ["--set", o]
    if model:
        argv += ["--model", model]
    args = cli.build_parser().parse_args(argv)
    logger = logging.getLogger("cdmelt")
    level = logger.level
    logger.setLevel(logging.ERROR)      # warnings: see `cdmelt plan`
    try:
        args.func(args)
    finally:
        logger.setLevel(level)          # a case run in the caller's process leaves its logging as it was


def _run_gasifier_steady(scene_path: str, overrides: tuple, out: Path, model: str | None) -> None:
    from cdmelt.reduced.gasifier1d import run as g1d
    from cdmelt.reduced.gasifier1d.params import params_from_scene
    from cdmelt.toolkit.scene import load_scene

    scene = load_scene(scene_path, overrides)
    result, _ = g1d.run_steady(params_from_scene(scene), scene=scene, start="relaxed", criterion="window")
    g1d.write_results(result, out)


def _run_nonfloating_bed_fields(scene_path: str, overrides: tuple, out: Path, model: str | None) -> None:
    from cdmelt.validation.cases_full_stability import write_nonfloating_case

    write_nonfloating_case(scene_path, overrides, out)


RUNNERS = {"run": _run_cli, "gasifier_steady": _run_gasifier_steady,
           "nonfloating_bed_fields": _run_nonfloating_bed_fields}


def one_line(exc: BaseException) -> str:
    """The error as one line: a cdmelt error's own message, otherwise its type and first line."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, CdmeltError):
        return text or type(exc).__name__
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def read_case(case_dir: Path) -> dict | None:
    """The ``case.json`` of a case folder, or None if there is none (never run, or not finished)."""
    try:
        return json.loads((Path(case_dir) / CASE_FILE).read_text())
    except (OSError, ValueError):
        return None


def read_summary(case_dir: Path) -> dict:
    try:
        return json.loads((Path(case_dir) / SUMMARY).read_text())
    except (OSError, ValueError):
        return {}


def run_case(runner: str, scene_path: str, overrides: tuple, case_dir: str, case_hash: str,
             model: str | None = None, label: str = "") -> dict:
    """Run one case into ``case_dir``; returns (and writes as ``case.json``) its record: label, hash,
    status (``done`` or ``failed``), wall_s, error (one line, empty when done), pid, host. A case already
    done with this hash is not run again (Dask recomputes a result lost with its worker): its record is
    returned as it is."""
    out = Path(case_dir)
    earlier = read_case(out)
    if earlier is not None and earlier.get("status") == DONE and earlier.get("hash") == case_hash:
        return earlier
    out.mkdir(parents=True, exist_ok=True)
    (out / CASE_FILE).unlink(missing_ok=True)
    with open(out / ATTEMPTS_FILE, "a") as fh:
        fh.write(f"{os.getpid()} {time.time():.3f}\n")
    t0 = time.perf_counter()
    try:
        RUNNERS[runner](scene_path, tuple(overrides), out, model)
    except Exception as exc:  # noqa: BLE001 - a failing case is a result of the sweep, recorded in one line
        status, error = FAILED, one_line(exc)
    else:
        status, error = DONE, ""
    record = {"label": label, "hash": case_hash, "status": status, "wall_s": time.perf_counter() - t0,
              "error": error, "overrides": list(overrides), "runner": runner, "model": model, "pid": os.getpid(),
              "host": os.uname().nodename}
    atomic_write_text(out / CASE_FILE, json.dumps(record, indent=2))
    return record
