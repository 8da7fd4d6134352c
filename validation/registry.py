"""The case registry: what each validation case runs, extracts, compares and with what tolerance.

A case is a function decorated with :func:`case`; it receives its output folder
and returns a :class:`CaseResult` with checks (value against reference, with
the tolerance and its rationale, and the source of the reference), reported
figures (a value without a reference to pass), plots, ledger errors, wall
times and the speed/accuracy points of every model and resolution it ran.
Cases belong to the ``quick`` suite (the whole of it in a few minutes on two
cores) or only to ``full``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

SUITES = ("quick", "full")


@dataclass
class Check:
    """One row of results.csv."""

    quantity: str
    model: str
    value: float
    reference: float | None
    tolerance: str            # e.g. "rel 1e-3", "abs 0.5 K", "< 1e-9", "" for a reported figure
    passed: bool | None       # None: a reported figure, nothing to pass
    source: str               # where the reference comes from (analytic function, data key, other model)
    rationale: str = ""       # why this tolerance

    @property
    def kind(self) -> str:
        return "reported" if self.passed is None else ("pass" if self.passed else "FAIL")


def check_rel(quantity, model, value, reference, rel_tol, source, rationale="") -> Check:
    """|value - reference| <= rel_tol |reference|."""
    ok = bool(math.isfinite(value) and abs(value - reference) <= rel_tol * abs(reference))
    return Check(quantity, model, float(value), float(reference), f"rel {rel_tol:g}", ok, source, rationale)


def check_abs(quantity, model, value, reference, abs_tol, unit, source, rationale="") -> Check:
    ok = bool(math.isfinite(value) and abs(value - reference) <= abs_tol)
    return Check(quantity, model, float(value), float(reference), f"abs {abs_tol:g} {unit}", ok, source, rationale)


def check_below(quantity, model, value, limit, source, rationale="") -> Check:
    """value <= limit (ledger errors, differences)."""
    ok = bool(math.isfinite(value) and value <= limit)
    return Check(quantity, model, float(value), None, f"<= {limit:g}", ok, source, rationale)


def check_true(quantity, model, value, condition: bool, tolerance, source, rationale="") -> Check:
    """A physical statement (an ordering, a sign) that holds or not."""
    return Check(quantity, model, float(value), None, tolerance, bool(condition), source, rationale)


def reported(quantity, model, value, source, reference=None, note="") -> Check:
    """A figure the report shows without passing or failing it (e.g. against a thesis number we must not tune to)."""
    return Check(quantity, model, float(value), None if reference is None else float(reference), "", None,
                 source, note)


@dataclass
class PerfPoint:
    """One run of one model at one resolution: error against the case's reference and wall time."""

    model: str
    resolution: str
    wall_s: float
    error: float


@dataclass
class Table:
    """A table of figures the report shows as it is (its numbers are also checks or reported figures)."""

    title: str
    columns: list[str]
    rows: list[list]


@dataclass
class CaseResult:
    name: str
    title: str
    setup: str = ""
    checks: list[Check] = field(default_factory=list)
    plots: list[str] = field(default_factory=list)          # file names in the case folder
    ledger: dict[str, float] = field(default_factory=dict)  # model -> relative energy closure error
    wall_s: dict[str, float] = field(default_factory=dict)  # model -> wall time of its main run
    perf: list[PerfPoint] = field(default_factory=list)
    physics: dict[str, dict[str, str]] = field(default_factory=dict)  # scene -> plan topic -> choice
    stability: list[dict] = field(default_factory=list)     # rows: sweep, x, y, outcome
    notes: list[str] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)       # tables the report shows below the checks
    error: str = ""                                         # set when the case itself crashed

    @property
    def passed(self) -> bool:
        return not self.error and all(c.passed is not False for c in self.checks)


@dataclass(frozen=True)
class Case:
    name: str
    title: str
    suite: str
    scenes: tuple[str, ...]   # scene files of validation/cases/ it runs
    models: tuple[str, ...]   # models it runs
    run: Callable[[Path], CaseResult]


REGISTRY: dict[str, Case] = {}


def case(name: str, title: str, suite: str = "quick", scenes: tuple[str, ...] = (), models: tuple[str, ...] = ()):
    """Register a case function ``f(out_dir) -> CaseResult``."""
    if suite not in SUITES:
        raise ValueError(f"suite {suite!r} not in {SUITES}")

    def wrap(fn):
        if name in REGISTRY:
            raise ValueError(f"case {name!r} registered twice")
        REGISTRY[name] = Case(name, title, suite, tuple(scenes), tuple(models), fn)
        return fn

    return wrap


def cases_for(suite: str) -> list[Case]:
    """The cases of a suite: ``quick`` ones, or all for ``full``."""
    load_all()
    return [c for c in REGISTRY.values() if suite == "full" or c.suite == "quick"]


#: Modules that register cases; a new model adds its module here.
CASE_MODULES = ("cdmelt.validation.cases_contact", "cdmelt.validation.cases_particle", "cdmelt.validation.cases_resolved",
                "cdmelt.validation.cases_dem", "cdmelt.validation.cases_bed1d", "cdmelt.validation.cases_reactive",
                "cdmelt.validation.cases_gasifier", "cdmelt.validation.cases_full", "cdmelt.validation.cases_full_lifted",
                "cdmelt.validation.cases_full_stability",
                "cdmelt.validation.cases_wax_layer")


def load_all() -> None:
    """Import every module that registers cases."""
    import importlib

    for name in CASE_MODULES:
        importlib.import_module(name)
