"""Run a validation suite: cases in parallel, then results.csv, the charts and index.html."""

from __future__ import annotations

import csv
import multiprocessing
import os
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from cdmelt.toolkit import outdir

from . import charts, report
from .registry import CaseResult, cases_for

RESULTS_CSV = "results.csv"
COLUMNS = ("case", "quantity", "model", "value", "reference", "tolerance", "passed", "source")


def _run_case(name: str, out_dir: str) -> tuple[CaseResult, float]:
    from .registry import REGISTRY, load_all

    load_all()
    c = REGISTRY[name]
    start = time.perf_counter()
    case_dir = Path(out_dir) / name
    case_dir.mkdir(parents=True, exist_ok=True)
    try:
        result = c.run(case_dir)
    except Exception as exc:  # a crashing case is reported, never hidden
        result = CaseResult(name, c.title, error=f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}")
    return result, time.perf_counter() - start


@dataclass
class SuiteReport:
    suite: str
    out_dir: Path
    results: list[CaseResult]
    case_wall_s: dict[str, float]
    wall_s: float

    @property
    def all_passed(self) -> bool:
        return all(r.passed for r in self.results)

    def counts(self) -> tuple[int, int, int]:
        checks = [c for r in self.results for c in r.checks]
        return (sum(c.passed is True for c in checks), sum(c.passed is False for c in checks),
                sum(c.passed is None for c in checks))

    def summary_line(self) -> str:
        ok, bad, rep = self.counts()
        crashed = [r.name for r in self.results if r.error]
        line = (f"{self.suite} suite: {len(self.results)} cases, {ok} checks passed, {bad} failed, {rep} reported"
                f" in {self.wall_s:.1f} s -> {self.out_dir / report.INDEX}")
        if crashed:
            line += f"; cases that crashed: {', '.join(crashed)}"
        return line


def write_results_csv(results: list[CaseResult], path: Path) -> None:
    with outdir.atomic_writer(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in results:
            if r.error:
                w.writerow([r.name, "case crashed", "", "", "", "", False, r.error.splitlines()[0]])
            for c in r.checks:
                w.writerow([r.name, c.quantity, c.model, repr(c.value),
                            "" if c.reference is None else repr(c.reference), c.tolerance,
                            "" if c.passed is None else c.passed, c.source])


def run_suite(suite: str, out_dir: Path, jobs: int | None = None) -> SuiteReport:
    """Run every case of ``suite`` (in parallel over ``jobs`` processes) and write the report."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cases = cases_for(suite)
    jobs = jobs or min(len(cases), os.cpu_count() or 1)
    start = time.perf_counter()
    if jobs <= 1:
        outcomes = [_run_case(c.name, str(out_dir)) for c in cases]
    else:
        # spawn, not fork: a parent that has run numba's OpenMP threads (the DEM) cannot fork safely
        with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            outcomes = list(pool.map(_run_case, [c.name for c in cases], [str(out_dir)] * len(cases)))
    results = [o[0] for o in outcomes]
    case_wall = {r.name: w for r, w in outcomes}
    rep = SuiteReport(suite, out_dir, results, case_wall, time.perf_counter() - start)
    write_results_csv(results, out_dir / RESULTS_CSV)
    chart_files = charts.write_all(results, out_dir)
    report.write_index(rep, chart_files)
    return rep
