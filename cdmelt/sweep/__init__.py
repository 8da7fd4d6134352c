"""Sweeps of a scene on Dask (``cdmelt sweep``): a design of cases (:mod:`.design`), each run in its own
folder (:mod:`.runner`) on a local cluster, a scheduler or a SLURM/PBS queue (:mod:`.cluster`), collected
in ``sweep.csv`` (:mod:`.table`) by :func:`run_sweep` (:mod:`.engine`).

Example::

    from cdmelt.sweep import run_sweep
    result = run_sweep("validation/cases/sweeps/ice_bed_floating_conditions.toml", "results/floating",
                       workers=2)
"""

from .design import Case, Sweep, case_hash, load_sweep
from .engine import SweepResult, run_sweep

__all__ = ["Case", "Sweep", "SweepResult", "case_hash", "load_sweep", "run_sweep"]
