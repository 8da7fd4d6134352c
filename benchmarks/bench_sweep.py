"""cdmelt sweep speed: the 12 (K, eta) pairs of the non-floating ice bed (thesis Table 4.3, full model) to a
short end time, run bare (one ``cdmelt run`` process per case, one after another), then as one sweep on a
LocalCluster of 1 and of 2 worker processes, all in one run.

    PYTHONPATH=. python benchmarks/bench_sweep.py OUT_DIR [--t-end 5.0]

Writes ``OUT_DIR/bench_sweep.csv`` (one row per configuration) and prints the 1-to-2-worker ratio of the
sweep's wall time. ``overhead_per_case_s``: worker-seconds (wall time x workers) beyond the bare runs' own
run times (``summary.json`` wall_time_s), per case: process start and imports for the bare runs; cluster
start, imports, scheduling and the case's bookkeeping for the sweeps. ``cases_wall_s``: the sum of the
cases' wall times as each configuration records them.
Every process uses one numba thread. The sweep's cases are checked to equal the bare runs' (metrics and
time series but for its wall-time columns).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONTACTS = ROOT / "validation" / "cases" / "sweeps" / "ice_bed_nonfloating_contacts.toml"


def sweep_file(out: Path, t_end_s: float) -> Path:
    """The Table 4.3 sweep with every case shortened to ``t_end_s``."""
    sets = tomllib.loads(CONTACTS.read_text())["set"]
    lines = [f'scene = "{(CONTACTS.parent / "../ice_bed_nonfloating.toml").resolve()}"',
             f'fixed = ["numerics.t_end_s={t_end_s!r}"]']
    for s in sets:
        lines += ["[[set]]", f'label = "{s["label"]}"', "overrides = " + json.dumps(s["overrides"])]
    path = out / "nonfloating_contacts_short.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def bare_runs(sweep, out: Path, env: dict) -> tuple[float, float]:
    """Each case as its own ``cdmelt run`` process; returns (total wall, sum of the runs' own wall times)."""
    t0 = time.perf_counter()
    inner = 0.0
    for c in sweep.cases:
        argv = [sys.executable, "-m", "cdmelt.cli", "run", str(sweep.scene_path), "--out", str(out / c.label)]
        for o in c.overrides:
            argv += ["--set", o]
        subprocess.run(argv, check=True, env=env, cwd=ROOT, capture_output=True)
        inner += json.loads((out / c.label / "summary.json").read_text())["wall_time_s"]
    return time.perf_counter() - t0, inner


def same_case(a: Path, b: Path) -> bool:
    """Equal metrics and equal time series to the last digit, leaving out the wall-time columns (``wall_*``)."""
    import pandas as pd

    ma, mb = (json.loads((d / "summary.json").read_text())["metrics"] for d in (a, b))
    ta, tb = (pd.read_csv(d / "timeseries.csv") for d in (a, b))
    keep = [c for c in ta.columns if not c.startswith("wall_")]
    return ma == mb and list(ta.columns) == list(tb.columns) and ta[keep].equals(tb[keep])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--t-end", type=float, default=5.0, help="simulated end time of every case [s]")
    args = p.parse_args(argv)
    os.environ["NUMBA_NUM_THREADS"] = "1"
    sys.path.insert(0, str(ROOT))
    from cdmelt.sweep import load_sweep, run_sweep

    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    sweep = load_sweep(sweep_file(out, args.t_end))
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    rows = []
    bare_wall, bare_inner = bare_runs(sweep, out / "bare", env)
    rows.append({"config": "bare cdmelt run x12", "workers": 1, "wall_s": bare_wall, "cases_wall_s": bare_inner})
    for workers in (1, 2):
        t0 = time.perf_counter()
        res = run_sweep(sweep, out / f"sweep_{workers}w", progress=False, workers=workers)
        wall = time.perf_counter() - t0
        cases = sum(float(r["wall_s"]) for r in res.rows)
        assert res.done == len(sweep.cases) and res.failed == 0, res.summary_line()
        rows.append({"config": f"sweep, LocalCluster of {workers}", "workers": workers, "wall_s": wall,
                         "cases_wall_s": cases})
    same = sum(same_case(out / "bare" / c.label, out / "sweep_2w" / c.label) for c in sweep.cases)
    n = len(sweep.cases)
    with open(out / "bench_sweep.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["config", "workers", "wall_s", "cases_wall_s", "overhead_per_case_s"])
        w.writeheader()
        for r in rows:
            w.writerow({**r, "wall_s": f"{r['wall_s']:.1f}", "cases_wall_s": f"{r['cases_wall_s']:.1f}",
                        "overhead_per_case_s": f"{(r['wall_s'] * r['workers'] - bare_inner) / n:.2f}"})
    print((out / "bench_sweep.csv").read_text())
    print(f"t_end {args.t_end} s, {n} cases; 1 -> 2 workers: {rows[1]['wall_s'] / rows[2]['wall_s']:.2f}x; "
          f"sweep (1 worker) vs bare: {rows[1]['wall_s'] / rows[0]['wall_s']:.2f}x wall; "
          f"cases identical to the bare runs: {same} of {n}; load average {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
