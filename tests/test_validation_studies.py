"""Validation studies on the sweep engine: the suite's condition studies run their sweep files through
``run_sweep`` (one folder per condition, ``sweep.csv``, finished cases skipped), their checks carry the
numbers the models compute when run directly, and a failing condition crashes the study by name.

Each test runs in seconds (the lumped ice sphere, the 1D floating bed, the 1D wax bed with its grid study).
"""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cdmelt.reduced import bed1d, single
from cdmelt.sweep import case_hash, load_sweep, run_sweep
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene
from cdmelt.validation import registry
from cdmelt.validation.studies import SWEEPS, StudyError, run_study

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
SPHERE = CASES / "single_ice_sphere.toml"


def _table(folder: Path) -> list[dict]:
    with open(folder / "sweep.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _run_result(name: str, out: Path):
    registry.load_all()
    res = registry.REGISTRY[name].run(out)
    assert not res.error, res.error
    return res


def _run_case(name: str, out: Path):
    return {c.quantity: c for c in _run_result(name, out).checks}


def _run_study(name: str, sweep_file: str, out: Path):
    """Run case ``name`` into ``out``: its sweep, its checks by quantity and its sweep.csv rows, every
    condition of the sweep file finished in the file's order."""
    sweep = load_sweep(SWEEPS / sweep_file)
    checks = _run_case(name, out)
    rows = _table(out)
    assert [r["label"] for r in rows] == [c.label for c in sweep.cases]
    assert all(r["status"] == "done" for r in rows)
    return sweep, checks, rows


def _attempts(folder: Path) -> int:
    return len((folder / "attempts.log").read_text().splitlines())


def test_single_ice_sphere_runs_its_sweep_and_equals_the_direct_lumped_runs(tmp_path):
    sweep, checks, rows = _run_study("single_ice_sphere", "single_ice_sphere_nusselt.toml", tmp_path)
    assert len(rows) == 3
    for c, row in zip(sweep.cases, rows):
        nusselt = c.values["physics.nusselt"]
        record = json.loads((tmp_path / c.label / "case.json").read_text())
        assert record["status"] == "done" and record["hash"] == case_hash(sweep, c)
        direct = single.run_scene(load_scene(SPHERE, ["numerics.dt_s=0.01", "numerics.output_interval_s=1.0",
                                                      f"physics.nusselt='{nusselt}'"]), "lumped").per_class["ice"]
        value = checks[f"time to removal at beta = 0.95 [s] ({nusselt})"].value
        assert value == direct.t_removed_s == float(row["ice.t_removed_s"])
        assert checks[f"energy ledger error (lumped {nusselt})"].value == direct.ledger_error
    # the case again into the same folder: every condition is skipped, the checks are the same
    again = _run_case("single_ice_sphere", tmp_path)
    assert all(_attempts(tmp_path / c.label) == 1 for c in sweep.cases)
    assert {q: c.value for q, c in again.items()} == {q: c.value for q, c in checks.items()}


def test_ice_bed_1d_runs_the_five_floating_conditions_on_the_1d_bed(tmp_path):
    sweep, checks, rows = _run_study("ice_bed_1d", "ice_bed_floating_conditions.toml", tmp_path)
    assert len(rows) == 5
    for c, row in zip(sweep.cases, rows):
        summary = json.loads((tmp_path / c.label / "summary.json").read_text())
        assert summary["model"] == "bed1d"
        value = checks[f"half of the bed melted [s] ({c.label})"].value
        assert math.isfinite(value) and value == float(row["half_melted_s:layer0_ice"])
    first = sweep.cases[0]
    direct = bed1d.run_scene(load_scene(CASES / "ice_bed_floating.toml", first.overrides))
    assert checks[f"half of the bed melted [s] ({first.label})"].value == direct.metrics["half_melted_s:layer0_ice"]
    assert checks[f"energy ledger closure (bed1d {first.label})"].value == direct.ledger["energy_closure_error"]


def test_wax_bed_1d_runs_its_three_heat_laws_and_reads_the_probe_pressure_in_full(tmp_path):
    sweep, checks, rows = _run_study("wax_bed_1d", "wax_bed_heat_laws.toml", tmp_path)
    assert len(rows) == 3
    direct = bed1d.run_scene(load_scene(CASES / "wax_bed.toml"))
    assert checks["base pressure at y = 0.05 m [Pa]"].value == direct.timeseries["p_probe_Pa"][0]
    assert checks["base pressure at y = 0.05 m [mbar]"].value == direct.metrics["p_probe_base_mbar"]
    assert checks["wax melting duration [s] (Wakao-Kaguei)"].value == \
        direct.metrics["melting_duration_s:layer1_wax"] == float(rows[0]["melting_duration_s:layer1_wax"])
    assert checks["energy ledger closure (Wakao-Kaguei)"].value == direct.ledger["energy_closure_error"]


def test_a_failing_condition_crashes_the_study_by_name_and_is_in_the_table(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(f'scene = "{SPHERE}"\nmodel = "lumped"\nfixed = ["numerics.t_end_s=50.0"]\n'
                 '[[set]]\nlabel = "fine"\noverrides = []\n'
                 '[[set]]\nlabel = "bad"\noverrides = ["physics.nusselt=\\"mixed_convection\\""]\n')
    with pytest.raises(StudyError, match="'bad' is failed: .*mixed_convection"):
        run_study(f, tmp_path / "out")
    rows = {r["label"]: r["status"] for r in _table(tmp_path / "out")}
    assert rows == {"fine": "done", "bad": "failed"}
    with pytest.raises(ConfigError, match="model = 'cfd'"):
        run_study(f, tmp_path / "out", model="cfd")
    with pytest.raises(ConfigError, match="in_process"):
        run_sweep(f, tmp_path / "out", in_process=True, workers=2)


@pytest.mark.slow
def test_the_nonfloating_study_runs_its_pairs_through_the_sweep_as_the_direct_full_runs(tmp_path, monkeypatch):
    """One (K, eta) pair to 0.2 and 0.4 s instead of 50 and 60 s (seconds once the full model is compiled)."""
    from cdmelt.validation import cases_full_stability as cfs

    monkeypatch.setattr(cfs, "BED_TIMES_S", (0.2, 0.4))
    label, eta, K, overrides = [r for r in cfs.table_4_3() if r[0] == "eta0.6_K200"][0]
    study = cfs.nonfloating_study(tmp_path / "study", pairs=[label], log=None)
    rows = _table(tmp_path / "study")
    assert [(r["label"], r["status"]) for r in rows] == [(label, "done")]
    e = study["pairs"][label]
    assert (e["eta"], e["K_N_m"]) == (eta, K) and e["times_s"] == [0.2, 0.4]
    direct = cfs.nonfloating_fields(CASES / cfs.NONFLOATING, overrides, tmp_path / "direct", times_s=(0.2, 0.4))
    for key in ("fields", "ledger_max_relative_error", "packing", "sim_time_s"):
        assert json.dumps(e[key], default=float) == json.dumps(direct[key], default=float), key
    assert float(rows[0]["porosity_t0.4"]) == direct["fields"][1]["porosity"]
    cfs.nonfloating_study(tmp_path / "study", pairs=[label], log=None)      # done: not run again
    assert _attempts(tmp_path / "study" / label) == 1


def test_the_lifted_assumptions_table_holds_each_switch_as_its_direct_1d_run(tmp_path):
    from cdmelt.validation.cases_bed1d import LIFTED_RUNS, LiftedRun
    from cdmelt.validation.report import _case_html as case_html

    sweep = load_sweep(SWEEPS / "wax_bed_lifted_assumptions.toml")
    res = _run_result("wax_bed_1d_lifted_assumptions", tmp_path)
    assert res.passed
    table = {row[0]: LiftedRun(*row) for row in res.tables[0].rows}
    assert list(table) == [c.label for c in sweep.cases] == list(LIFTED_RUNS)
    for c in sweep.cases:
        direct = bed1d.run_scene(load_scene(CASES / "wax_bed.toml", c.overrides))
        row = table[c.label]
        assert row.melting_duration_s == direct.metrics["melting_duration_s:layer1_wax"]
        # the case reads timeseries.csv, which holds 10 significant digits
        assert row.p_peak_mbar == pytest.approx(float(np.max(direct.timeseries["p_probe_mbar"])), rel=1e-9)
    # the switches do what they say: liquid-solid heat changes the melting, softening the pressure only
    thesis, soft, lsh, low = (table[k] for k in ("thesis", "softening", "liquid_solid_heat", "liquidus_337"))
    assert lsh.melting_duration_s != thesis.melting_duration_s
    assert soft.melting_duration_s == thesis.melting_duration_s and soft.p_peak_mbar > thesis.p_peak_mbar
    assert low.T_liquidus_K == 337.15 and low.melting_duration_s < thesis.melting_duration_s
    html = case_html(res, 1.0)
    assert "What each switch changes" in html and html.count("<tr>") >= len(sweep.cases) + 1
