"""Where a sweep runs: a Dask ``LocalCluster`` on this machine's cores, an existing scheduler, or a SLURM or
PBS queue through dask-jobqueue, configured by the sweep file's ``[cluster]`` table.

The ``[cluster]`` keys are dask-jobqueue's job arguments (``cores``, ``memory``, ``queue``, ``account``,
``walltime``, ``processes``, ``job_extra_directives``, ``job_script_prologue``, ``interface``,
``local_directory``, ``log_directory``, ...); ``cores`` and ``memory`` are required. Unless the table says
otherwise each job runs one single-threaded worker process per core (``processes = cores``; fewer
processes run ``cores / processes`` cases each, in threads) and its prologue sets ``NUMBA_NUM_THREADS=1``,
so that one case uses one core.

Example ``[cluster]`` for SLURM::

    [cluster]
    cores = 16
    memory = "32GB"
    walltime = "02:00:00"
    queue = "normal"
    account = "myproject"
"""

from __future__ import annotations

import contextlib
import inspect
import logging
import os

from cdmelt.toolkit.errors import ConfigError

QUEUES = ("slurm", "pbs")
CONNECT_TIMEOUT_S = 10


def _queue_class(kind: str):
    if kind not in QUEUES:
        raise ConfigError(f"--cluster = {kind!r}; allowed: {', '.join(QUEUES)}")
    import dask_jobqueue

    return {"slurm": dask_jobqueue.SLURMCluster, "pbs": dask_jobqueue.PBSCluster}[kind]


def _allowed_keys(cls) -> set[str]:
    from dask_jobqueue.core import Job

    names = set(inspect.signature(Job.__init__).parameters) | set(inspect.signature(cls.job_cls.__init__).parameters)
    return names - {"self", "scheduler", "name", "config_name", "base_class_kwargs", "extra", "env_extra",
                    "job_extra"}


def queue_options(kind: str, table: dict) -> dict:
    """The dask-jobqueue keyword arguments for ``kind`` from a ``[cluster]`` table, checked, with the
    one-case-per-core defaults (see the module docstring)."""
    cls = _queue_class(kind)
    allowed = _allowed_keys(cls)
    unknown = sorted(k for k in table if k not in allowed)
    if unknown:
        raise ConfigError(f"[cluster]: unknown key {unknown[0]!r} for the {kind.upper()} queue; allowed: "
                          f"{', '.join(sorted(allowed))}")
    for key in ("cores", "memory"):
        if key not in table:
            raise ConfigError(f"[cluster]: {key!r} is required for --cluster {kind} (cores and memory per job)")
    cores = table["cores"]
    if not isinstance(cores, int) or isinstance(cores, bool) or cores < 1:
        raise ConfigError(f"[cluster]: cores = {cores!r} must be an integer >= 1")
    opts = dict(table)
    processes = opts.setdefault("processes", cores)
    if not isinstance(processes, int) or isinstance(processes, bool) or not 1 <= processes <= cores:
        raise ConfigError(f"[cluster]: processes = {processes!r} must be an integer in [1, cores = {cores}]")
    prologue = list(opts.get("job_script_prologue", []))
    if not any("NUMBA_NUM_THREADS" in line for line in prologue):
        prologue.append("export NUMBA_NUM_THREADS=1")
    opts["job_script_prologue"] = prologue
    return opts


def queue_cluster(kind: str, table: dict, dashboard_address: str | None = None):
    """A dask-jobqueue cluster object (no job submitted until it is scaled); its scheduler's dashboard on
    ``dashboard_address`` (default: Dask's, port 8787)."""
    cls = _queue_class(kind)
    scheduler = {} if dashboard_address is None else {"dashboard_address": dashboard_address}
    try:
        return cls(silence_logs="error", scheduler_options=scheduler, **queue_options(kind, table))
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"[cluster]: {str(exc).splitlines()[0]}") from None


def job_script(kind: str, table: dict) -> str:
    """The batch script dask-jobqueue would submit for one job of the ``[cluster]`` table (no queue needed)."""
    cluster = queue_cluster(kind, table, dashboard_address=":0")
    try:
        return cluster.job_script()
    finally:
        cluster.close()


def local_cluster(workers: int):
    """A ``LocalCluster`` of ``workers`` single-threaded worker processes (each behind a nanny that restarts
    it if it dies); numba in each uses the cores divided among the workers."""
    from distributed import LocalCluster

    if workers < 1:
        raise ConfigError(f"--workers = {workers} is out of range; allowed >= 1")
    threads = max(1, (os.cpu_count() or 1) // workers)
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                        silence_logs=logging.ERROR, env={"NUMBA_NUM_THREADS": str(threads)})


@contextlib.contextmanager
def open_client(workers: int | None = None, scheduler: str | None = None, queue: str | None = None,
                jobs: int = 1, table: dict | None = None):
    """A ``distributed.Client`` on the chosen cluster, closed (with the cluster this made) on exit.
    ``scheduler``: the address of a running scheduler; ``queue``: ``slurm`` or ``pbs`` with ``jobs`` jobs;
    otherwise a local cluster of ``workers`` processes (default: the cores)."""
    from distributed import Client

    cluster = None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--scheduler {scheduler!r}: cannot reach the scheduler "
                              f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    elif queue is not None:
        if jobs < 1:
            raise ConfigError(f"--jobs = {jobs} is out of range; allowed >= 1")
        cluster = queue_cluster(queue, table or {})
        cluster.scale(jobs=jobs)
        client = Client(cluster)
    else:
        cluster = local_cluster(workers or os.cpu_count() or 1)
        client = Client(cluster)
    try:
        yield client
    finally:
        with contextlib.suppress(Exception):
            client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()
