"""Sweeps of a scene on Dask (``cdmelt sweep``): a design of cases (:mod:`.design`), each run in its own
folder (:mod:`.runner`) on a local cluster, a scheduler or a SLURM/PBS queue (:mod:`.cluster`), collected
in ``sweep.csv`` (:mod:`.table`) by :func:`run_sweep` (:mod:`.engine`).

Example::

    from cdmelt.sweep import run_sweep
    result = run_sweep("validation/cases/sweeps/ice_bed_floating_conditions.toml", "results/floating",
                       workers=2)
"""

_EXPORTS = {"Case": "design", "Sweep": "design", "case_hash": "design", "load_sweep": "design",
            "SweepResult": "engine", "run_sweep": "engine"}
__all__ = list(_EXPORTS)


def __getattr__(name):
    """Import on first use, so that building the command's parser stays light."""
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
