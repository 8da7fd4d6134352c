"""The ``cdmelt sweep`` sub-command: its arguments and what it does with them.

Exit code 0 when every case is done, 1 when some case failed (its error is in ``sweep.csv``); a bad sweep
file, ``[cluster]`` table or unreachable scheduler is a :class:`~toolkit.errors.ConfigError` (exit 2).
"""

from __future__ import annotations

import argparse

from cdmelt.toolkit.errors import ConfigError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("sweep_file", help="sweep file (TOML): scene, design ([[set]], [grid] or [sample]), [cluster]")
    p.add_argument("--out", required=True, help="sweep folder: one folder per case and sweep.csv")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="address of a running Dask scheduler (tcp://host:8786)")
    where.add_argument("--cluster", default=None, choices=("slurm", "pbs"),
                       help="submit workers to a SLURM or PBS queue (settings: the sweep file's [cluster])")
    p.add_argument("--jobs", type=int, default=1, help="queue jobs to submit with --cluster (default 1)")
    p.add_argument("--job-script", action="store_true",
                   help="with --cluster: print the job script dask-jobqueue would submit, run nothing")


def run(args, show_progress: bool = True) -> int:
    from .cluster import job_script
    from .design import load_sweep
    from .engine import run_sweep

    if args.job_script and not args.cluster:
        raise ConfigError("--job-script needs --cluster slurm|pbs")
    sweep = load_sweep(args.sweep_file)
    if args.job_script:
        print(job_script(args.cluster, sweep.cluster), end="")
        return 0
    result = run_sweep(sweep, args.out, progress=show_progress, workers=args.workers, scheduler=args.scheduler,
                       queue=args.cluster, jobs=args.jobs)
    print(result.summary_line())
    return 0 if result.failed == 0 and result.pending == 0 else 1
