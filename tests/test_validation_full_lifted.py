"""The full model's lifted-switches case: its sweeps run the five runs through the sweep engine, its table holds
what the same scenes give when stepped directly, and its checks pass."""

import math
from pathlib import Path

import pytest

from cdmelt.fullmodel import driver
from cdmelt.sweep import load_sweep
from cdmelt.toolkit.scene import load_scene
from cdmelt.validation import registry
from cdmelt.validation.cases_full_lifted import SWEEP_RUNS, SWITCH_COLUMNS, SwitchRun
from cdmelt.validation.studies import SWEEPS

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"


@pytest.fixture(scope="module")
def lifted(tmp_path_factory):
    out = tmp_path_factory.mktemp("full_lifted")
    registry.load_all()
    res = registry.REGISTRY["full_lifted_switches"].run(out)
    assert not res.error, res.error
    return res, out


def _direct(sweep_file: str, label: str, cache: Path) -> tuple[driver.FullRun, float]:
    """The sweep's case stepped here with `FullRun` to its end time (no results folder): the run and
    its particles' initial mass [kg]."""
    sweep = load_sweep(SWEEPS / sweep_file)
    c = next(c for c in sweep.cases if c.label == label)
    run = driver.FullRun(load_scene(sweep.scene_path, list(c.overrides) + ["outputs.fields=false"]),
                         packing_cache=cache)
    m0 = float(run.particles.mass_kg.sum())
    for _ in range(int(round(run.scene.numerics.t_end_s / run.scene.numerics.dt_s))):
        run.step()
    return run, m0


def test_every_check_passes_and_the_table_has_a_row_per_run(lifted):
    res, out = lifted
    assert res.passed, [(c.quantity, c.value) for c in res.checks if c.passed is False]
    table = res.tables[0]
    assert table.columns == list(SWITCH_COLUMNS)
    rows = [SwitchRun(*r) for r in table.rows]
    assert [(r.scene, r.switch) for r in rows] == [(scene, sw) for scene, _, switches in SWEEP_RUNS
                                                   for sw in switches.values()]
    for _, sweep_file, switches in SWEEP_RUNS:
        assert all((out / Path(sweep_file).stem / label / "summary.json").exists() for label in switches)
    assert all(math.isfinite(v) for r in rows for v in r[2:])


@pytest.mark.parametrize("scene, sweep_file, label", [
    ("ice bed", "ice_bed_floating_contact_conduction.toml", "contact_conduction"),
    ("wax parcel", "wax_parcel_liquid_switches.toml", "liquid_solid_heat"),
])
def test_a_row_holds_the_scenes_direct_run(lifted, tmp_path, scene, sweep_file, label):
    from cdmelt.fullmodel.setup import PACKING_CACHE

    res, _ = lifted
    switch = dict(next(s for s in SWEEP_RUNS if s[1] == sweep_file)[2])[label]
    row = next(SwitchRun(*r) for r in res.tables[0].rows if r[0] == scene and r[1] == switch)
    run, m0 = _direct(sweep_file, label, PACKING_CACHE)   # the packing the case's runs settled (cdmelt run's cache)
    lifted_heat = run.lifted_heat_J()
    assert row.melted_kg == m0 - float(run.particles.mass_kg.sum())
    assert row.particle_energy_J == run.stores()["particles"]["energy_J"]
    assert row.liquid_solid_J == lifted_heat["liquid_solid"]
    assert row.contact_gross_J == lifted_heat["contact_gross"]
    assert row.wall_J == run.ledger.flows.get("wall_conduction", {}).get("energy_J", 0.0)
    assert row.energy_closure_max == run.max_closure["energy_J"]
