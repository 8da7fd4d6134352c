"""The gasifier's one-at-a-time sensitivity study on the sweep engine: every case of its sweep file builds the
GasifierParams of the scene with exactly its one parameter changed, a failed case is a row (with
``allow_failed``) and not a crash, and the table's figures are those of a direct ``run_steady`` call.

The first tests take seconds (scenes only, the lumped ice sphere); the comparison with the direct runs makes
four steady solves of the gasifier from the relaxed start (about 13 s on two shared cores once its numba
kernels are compiled and cached, as by the other gasifier tests).
"""

import csv
import dataclasses
import json
import math
from pathlib import Path

import pytest

from cdmelt.reduced.gasifier1d import run as g1d
from cdmelt.reduced.gasifier1d.params import params_from_scene
from cdmelt.sweep import load_sweep
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene
from cdmelt.validation import cases_gasifier as cg
from cdmelt.validation.studies import SWEEPS, StudyCase, StudyError, run_study

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
SPHERE = CASES / "single_ice_sphere.toml"


def _changed(case) -> tuple[str, object]:
    (key, value), = case.values.items()
    return cg.sensitivity_parameter(key), value


def test_every_case_is_the_scene_with_one_gasifier_parameter_changed():
    sweep = load_sweep(SWEEPS / cg.SENSITIVITY_SWEEP)
    assert sweep.runner == "gasifier_steady" and sweep.scene_path == cg.SCENE.resolve()
    base = cg.base_params()
    assert sweep.cases[0].label == "base" and sweep.cases[0].overrides == ()
    seen = {}
    for c in sweep.cases[1:]:
        name, value = _changed(c)
        from_scene = params_from_scene(load_scene(sweep.scene_path, c.overrides))
        # what the direct loop ran: the scene's parameters with this one field replaced
        assert from_scene == cg.base_params(**{name: value}), c.label
        differ = [f.name for f in dataclasses.fields(base) if getattr(from_scene, f.name) != getattr(base, f.name)]
        assert differ == [name], c.label
        seen.setdefault(name, []).append(value)
    # each parameter at two values, one below and one above the scene's (or at its bound)
    assert len(seen) == 9 and all(len(v) == 2 for v in seen.values())
    for name, (low, high) in seen.items():
        assert low <= getattr(base, name) <= high and low < high, name


def test_an_element_key_of_an_array_in_a_set_sets_that_element_only(tmp_path):
    sweep = load_sweep(SWEEPS / cg.SENSITIVITY_SWEEP)
    height = next(c for c in sweep.cases if c.values == {"geometry.size_m.2": 3.0})
    assert height.overrides == ("geometry.size_m=[1.0, 1.4, 3.0]",)
    f = tmp_path / "s.toml"
    f.write_text(f'scene = "{cg.SCENE}"\nrunner = "gasifier_steady"\n[[set]]\nlabel = "two"\n'
                 'overrides = ["geometry.size_m.2=4.5", "gasifier.f_h=0.2", "geometry.size_m.0=0.9"]\n'
                 '[[set]]\nlabel = "out_of_range"\noverrides = ["geometry.size_m.3=1.0"]\n')
    with pytest.raises(ConfigError, match=r"geometry.size_m.3=1.0.*index 3 is out of range \(3 elements\)"):
        load_sweep(f)
    f.write_text(f.read_text().split('[[set]]\nlabel = "out_of_range"')[0])
    (two,) = load_sweep(f).cases
    assert two.overrides == ("geometry.size_m=[0.9, 1.4, 4.5]", "gasifier.f_h=0.2")
    assert two.values == {"geometry.size_m.2": 4.5, "gasifier.f_h": 0.2, "geometry.size_m.0": 0.9}


def test_a_failed_case_is_returned_with_its_error_when_allowed_and_raises_by_default(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(f'scene = "{SPHERE}"\nmodel = "lumped"\nfixed = ["numerics.t_end_s=50.0"]\n'
                 '[[set]]\nlabel = "fine"\noverrides = []\n'
                 '[[set]]\nlabel = "bad"\noverrides = ["physics.nusselt=\\"mixed_convection\\""]\n')
    with pytest.raises(StudyError, match="'bad' is failed"):
        run_study(f, tmp_path / "out")
    fine, bad = run_study(f, tmp_path / "out", allow_failed=True)
    assert (fine.label, fine.status, fine.error) == ("fine", "done", "") and fine.summary["metrics"]
    assert bad.status == "failed" and "mixed_convection" in bad.error and bad.summary == {}
    assert bad.wall_s is not None and bad.wall_s >= 0.0


def test_a_failed_sensitivity_case_is_a_row_with_its_diagnostic():
    failed = StudyCase("wall_htc_W_m2K=10.0", {"gasifier.wall_htc_W_m2K": 10.0}, Path("."), {}, "failed",
                       "gasifier1d: the gas cell 3 energy balance has no root", 12.34)
    row, check = cg.sensitivity_row(failed)
    assert row == {"parameter": "wall_htc_W_m2K", "value": 10.0, "steady": False, "wall_s": 12.3,
                   "diagnostic": failed.error}
    assert check.passed is None and math.isnan(check.value) and check.source == failed.error
    with pytest.raises(ConfigError, match="sets 2 scene keys"):
        cg.sensitivity_row(dataclasses.replace(failed, values={"gasifier.f_h": 0.2, "gasifier.bed_voidage": 0.4}))
    with pytest.raises(ConfigError, match="'gasifier.colour' sets no GasifierParams field"):
        cg.sensitivity_parameter("gasifier.colour")


def _csv_rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_the_study_table_holds_what_run_steady_computes_for_the_same_parameters(tmp_path):
    """Two cases (the base and the wall loss doubled) through the validation case on the sweep engine and by a
    direct run_steady call with the study's start and criterion: every figure of the table is the same number
    (the wall time aside); run again into the same folder, both cases are skipped and the table is the same."""
    labels = ["base", "wall_htc_W_m2K=10.0"]
    res = cg.gasifier_sensitivity(tmp_path, labels=labels)
    rows = _csv_rows(tmp_path / "gasifier_sensitivity.csv")
    assert [r["parameter"] for r in rows] == ["base", "wall_htc_W_m2K"] and list(rows[0]) == cg.SENSITIVITY_COLUMNS
    for row, change in zip(rows, ({}, {"wall_htc_W_m2K": 10.0})):
        r, st = g1d.run_steady(cg.base_params(**change), start=cg.STEADY_START, criterion=cg.STEADY_CRITERION)
        assert row["steady"] == str(st.converged) and st.converged
        assert float(row["t_steady_s"]) == st.t_steady_s
        assert float(row["residual"]) == float(f"{st.residual:.3g}")
        for q in cg.SENSITIVITY_QUANTITIES:
            assert (float(row[q]), float(row[q + "_std"])) == r.metrics[q], q
        summary = json.loads((tmp_path / ("base" if not change else labels[1]) / "summary.json").read_text())
        assert summary["metrics"]["steady_criterion_residual"] == st.residual
        assert summary["metrics"]["steady_steps"] == st.steps and summary["sim_time_s"] == r.shaft.t_s
    taps = [c.value for c in res.checks]
    assert taps == [float(r["slag_tap_T_K"]) for r in rows]
    cg.gasifier_sensitivity(tmp_path, labels=labels)
    for label in labels:
        assert len((tmp_path / label / "attempts.log").read_text().splitlines()) == 1
    assert _csv_rows(tmp_path / "gasifier_sensitivity.csv") == rows
