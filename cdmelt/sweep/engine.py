"""Run a sweep on a Dask client (or, one case after the other, in this process): skip finished cases, submit
the rest, collect their records, keep ``sweep.csv`` current, show progress.

A case is finished when its folder's ``case.json`` says ``done`` with the hash of its scene and overrides
(:func:`cdmelt.sweep.design.case_hash`); failed, interrupted, changed and new cases are run. A case that
raises is recorded as ``failed`` with its one-line error and the others go on. A worker that dies
mid-case (killed, out of memory) is replaced by its nanny and the scheduler gives the case to another
worker (Dask's ``distributed.scheduler.allowed-failures`` times; after that the case is recorded failed with
``KilledWorker``). Ctrl-C cancels what has not finished; finished cases and the table stay as they are.
"""

from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass
from pathlib import Path

from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.results import atomic_write_text

from . import runner as case_runner
from .design import Sweep, case_hash, load_sweep
from .table import case_row, write_table

DESIGN_FILE = "sweep_cases.json"
POLL_S = 0.5


@dataclass
class SweepResult:
    """What a sweep did: its folder, the table rows and the counts of cases by outcome."""

    out: Path
    rows: list
    done: int
    failed: int
    skipped: int
    pending: int

    def summary_line(self) -> str:
        return (f"sweep: {self.done} done, {self.failed} failed, {self.skipped} skipped (finished before), "
                f"{self.pending} not run; table {self.out / 'sweep.csv'}")


def _write_design(out: Path, sweep: Sweep, hashes: dict) -> None:
    cases = [{"label": c.label, "overrides": list(c.overrides), "hash": hashes[c.label]} for c in sweep.cases]
    text = json.dumps({"sweep_file": str(sweep.path), "scene": str(sweep.scene_path), "runner": sweep.runner,
                       "model": sweep.model, "design": sweep.design, "cases": cases}, indent=2)
    path = out / DESIGN_FILE
    if not path.exists() or path.read_text() != text:
        atomic_write_text(path, text)


def _running(client, keys: set) -> int:
    """Cases executing at the call: this sweep's tasks on the workers, at most one per worker thread."""
    try:
        processing = client.processing()
        threads = sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values())
    except Exception:  # noqa: BLE001 - the count is for the progress bar only
        return 0
    busy = sum(1 for ks in processing.values() for k in ks if k in keys)
    return min(busy, threads)


def run_sweep(sweep: Sweep | str | Path, out: str | Path, client=None, progress: bool = True,
              in_process: bool = False, **cluster_options) -> SweepResult:
    """Run the cases of ``sweep`` (a :class:`Sweep` or a sweep file) into folders ``out/<label>`` and write
    ``out/sweep.csv``. ``client``: a ``distributed.Client`` to use; without one a cluster is opened from
    ``cluster_options`` (:func:`cdmelt.sweep.cluster.open_client`: ``workers``, ``scheduler``, ``queue``,
    ``jobs``; the sweep's ``[cluster]`` table configures a queue) and closed at the end. ``in_process``:
    no cluster; the cases run one after the other in this process (the synchronous scheduler of one
    worker), with the same folders, records, skipping and table."""
    if in_process and (client is not None or cluster_options):
        raise ConfigError("run_sweep: in_process runs the cases here; it takes no client or cluster options")
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    hashes = {c.label: case_hash(sweep, c) for c in sweep.cases}
    _write_design(out, sweep, hashes)
    records = {}
    for c in sweep.cases:
        rec = case_runner.read_case(out / c.label)
        if rec is not None and rec.get("status") == case_runner.DONE and rec.get("hash") == hashes[c.label]:
            records[c.label] = rec
    skipped = len(records)
    todo = [c for c in sweep.cases if c.label not in records]
    summaries = {}

    def rows():
        table = []
        for c in sweep.cases:
            rec = records.get(c.label)
            if rec is not None and rec.get("status") == case_runner.DONE and c.label not in summaries:
                summaries[c.label] = case_runner.read_summary(out / c.label)
            table.append(case_row(c.label, c.values, rec, summaries.get(c.label, {})))
        return table

    write_table(out, sweep.keys, rows())
    if todo and in_process:
        _run_here(sweep, todo, out, hashes, records, rows, progress, skipped)
    elif todo:
        if client is None:
            from .cluster import open_client

            cluster_options.setdefault("table", sweep.cluster)
            with open_client(**cluster_options) as own_client:
                _run_on(own_client, sweep, todo, out, hashes, records, rows, progress, skipped)
        else:
            _run_on(client, sweep, todo, out, hashes, records, rows, progress, skipped)
    final = rows()
    status = [r["status"] for r in final]
    return SweepResult(out, final, done=status.count("done") - skipped, failed=status.count("failed"),
                       skipped=skipped, pending=status.count("pending"))


def _run_here(sweep, todo, out, hashes, records, rows, progress, skipped) -> None:
    from tqdm import tqdm

    failed = 0
    with tqdm(total=len(sweep.cases), initial=skipped, desc="sweep", unit="case", disable=not progress,
              dynamic_ncols=True) as bar:
        for c in todo:
            rec = case_runner.run_case(sweep.runner, str(sweep.scene_path), c.overrides, str(out / c.label),
                                       hashes[c.label], sweep.model, c.label)
            records[c.label] = rec
            failed += rec["status"] != case_runner.DONE
            bar.update(1)
            bar.set_postfix(done=len(records) - failed, failed=failed, refresh=True)
            write_table(out, sweep.keys, rows())


def _run_on(client, sweep, todo, out, hashes, records, rows, progress, skipped) -> None:
    from distributed import wait
    from tqdm import tqdm

    futures = {}
    for c in todo:
        f = client.submit(case_runner.run_case, sweep.runner, str(sweep.scene_path), c.overrides,
                          str(out / c.label), hashes[c.label], sweep.model, c.label, pure=False)
        futures[f] = c
    keys = {f.key for f in futures}
    counts = {"done": 0, "failed": 0}
    bar = tqdm(total=len(sweep.cases), initial=skipped, desc="sweep", unit="case", disable=not progress,
               dynamic_ncols=True)

    def show():
        bar.set_postfix(done=counts["done"] + skipped, running=_running(client, keys), failed=counts["failed"],
                        refresh=True)

    pending = set(futures)
    try:
        show()
        while pending:
            try:
                finished, pending = wait(pending, timeout=POLL_S, return_when="FIRST_COMPLETED")
            except TimeoutError:
                show()
                continue
            for f in finished:
                c = futures[f]
                if f.status == "finished":
                    rec = f.result()
                else:   # the worker could not record it (e.g. KilledWorker after too many deaths)
                    exc = f.exception()
                    rec = {"label": c.label, "hash": hashes[c.label], "status": case_runner.FAILED,
                           "wall_s": None, "error": case_runner.one_line(exc), "overrides": list(c.overrides),
                           "runner": sweep.runner, "model": sweep.model}
                    atomic_write_text(out / c.label / case_runner.CASE_FILE, json.dumps(rec, indent=2))
                f.release()     # the scheduler forgets it: a worker lost later does not recompute it
                records[c.label] = rec
                counts["done" if rec["status"] == case_runner.DONE else "failed"] += 1
                bar.update(1)
            write_table(out, sweep.keys, rows())
            show()
    finally:
        if pending:     # interrupted: cancel what has not finished
            with contextlib.suppress(Exception):
                client.cancel(list(pending), force=True)
        for c in todo:  # cases that finished on their worker before their result was taken here
            rec = case_runner.read_case(out / c.label)
            if c.label not in records and rec is not None and rec.get("hash") == hashes[c.label]:
                records[c.label] = rec
        write_table(out, sweep.keys, rows())
        bar.close()
