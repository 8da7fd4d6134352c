"""cdmelt: melting in packed beds, from a scene file to results and a validation report.

The public API is four functions, the same steps as the ``cdmelt`` command:

- :func:`load_scene` reads and checks a scene file (``cdmelt plan`` and ``run`` start here);
- :func:`plan` says which physics and model a scene switches on, and why (``cdmelt plan``);
- :func:`run` runs a scene and writes its results folder (``cdmelt run``);
- :func:`validate` runs the validation suite and writes the HTML report (``cdmelt validate``).

:func:`example_scene` finds the example scenes shipped with cdmelt (the thesis setups).
Bad input raises :class:`ConfigError`, whose message names the key, the value and the allowed range.

>>> import cdmelt
>>> cdmelt.plan(cdmelt.example_scene("wax_parcel.toml")).model
'lumped'
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from cdmelt.toolkit.errors import CdmeltError, ConfigError

__all__ = ["load_scene", "plan", "run", "validate", "example_scene", "RunResult", "CdmeltError", "ConfigError"]


def example_scene(name: str) -> Path:
    """Path of an example scene shipped with cdmelt (``validation/cases/NAME``).

    >>> example_scene("wax_bed.toml").name
    'wax_bed.toml'
    >>> "ice_bed_floating_conditions.toml" in [p.name for p in example_scene("sweeps").iterdir()]
    True
    """
    from cdmelt import validation

    path = Path(validation.__file__).parent / "cases" / name
    if not path.exists():
        raise ConfigError(f"example scene {name!r} does not exist; allowed: "
                          f"{', '.join(sorted(p.name for p in path.parent.iterdir()))}")
    return path


def load_scene(path: str | Path, overrides: list[str] | tuple[str, ...] = ()):
    """Read, override and check a scene file; returns the frozen :class:`toolkit.scene.Scene`.

    ``overrides`` are ``key.path=value`` strings, as ``--set`` takes them.

    >>> scene = load_scene(example_scene("wax_bed.toml"), ["fluid.T_K=353.15"])
    >>> scene.fluid.T_K, [s.name for s in scene.solids]
    (353.15, ['glass', 'wax'])
    >>> try:
    ...     load_scene(example_scene("wax_bed.toml"), ["solids.wax.diameter_m=-1"])
    ... except ConfigError as exc:
    ...     print(exc)
    solids[1].diameter_m = -1.0 is out of range; allowed [1e-05, 1.0]
    """
    from cdmelt.toolkit.scene import load_scene as _load

    return _load(path, overrides)


def plan(scene, overrides: list[str] | tuple[str, ...] = ()):
    """The physics, model and steps a scene (a path or a loaded scene) switches on, with reasons.

    Returns a :class:`toolkit.plan.Plan`; ``.text()`` is what ``cdmelt plan`` prints.

    >>> p = plan(example_scene("single_ice_sphere.toml"))
    >>> p.model, p.active_physics()["solid ice"]
    ('resolved', 'isothermal')
    """
    from cdmelt.toolkit.plan import make_plan

    if isinstance(scene, (str, Path)):
        scene = load_scene(scene, overrides)
    elif overrides:
        raise ConfigError("plan: overrides apply to a scene file; give its path, not a loaded scene")
    return make_plan(scene)


@dataclass(frozen=True)
class RunResult:
    """A finished run: its results folder and the ``summary.json`` written there."""

    out: Path
    summary: dict

    def timeseries(self):
        """``timeseries.csv`` as a pandas DataFrame (first column ``t_s``, units in the column names)."""
        import pandas as pd

        from cdmelt.toolkit import results

        return pd.read_csv(self.out / results.TIMESERIES)


def run(scene: str | Path, out: str | Path | None = None, *, overrides: list[str] | tuple[str, ...] = (),
        model: str | None = None, restart: bool = False) -> RunResult:
    """Run a scene file and write its results folder, exactly as ``cdmelt run`` does.

    ``out`` defaults to ``results/<scene name>``; ``model`` overrides the planned one
    (``lumped``, ``resolved``, ``bed1d``, ``full``); ``restart`` continues from the checkpoint in ``out``.

    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "ice"
    >>> result = run(example_scene("single_ice_sphere.toml"), out, model="lumped")
    >>> result.summary["model"], 100.0 < result.summary["metrics"]["ice"]["t_removed_s"] < 140.0
    ('lumped', True)
    >>> result.timeseries().columns[0]
    't_s'
    """
    from cdmelt import cli
    from cdmelt.toolkit import results

    overrides = list(overrides)
    if out is None:
        out = Path("results") / load_scene(scene, overrides).scene.name
    args = argparse.Namespace(scene=str(scene), set=overrides, out=str(out), model=model, restart=restart)
    cli.cmd_run(args)
    return RunResult(Path(out), results.read_summary(Path(out)))


def validate(suite: str = "quick", out: str | Path = "report", jobs: int | None = None):
    """Run the validation suite (``quick`` or ``full``); writes ``OUT/index.html`` and ``OUT/results.csv``.

    Returns the :class:`validation.suite.SuiteReport` (``.all_passed``, ``.summary_line()``).
    The cases run in worker processes that import the calling script, so a script calls this under
    ``if __name__ == "__main__":``. The quick suite takes a minute or two:

    >>> report = validate("quick", "report")  # doctest: +SKIP
    >>> report.all_passed  # doctest: +SKIP
    True
    """
    from cdmelt.validation.suite import run_suite

    if suite not in ("quick", "full"):
        raise ConfigError(f"suite = {suite!r} is not allowed; allowed values: 'quick', 'full'")
    return run_suite(suite, Path(out), jobs=jobs)
