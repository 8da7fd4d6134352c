"""The full-model run (fullmodel.driver): ledger closure, results folder, restart, diagnostics, CLI."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cdmelt.cli import main
from cdmelt.fullmodel import driver, output
from cdmelt.fullmodel.fluids import FluidSolver
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
#: The single ice sphere of thesis §4.2.1 in its 500 x 152 x 130 mm channel, on a coarse 50 mm grid.
SPHERE = ["geometry.shape=box", "geometry.size_m=[0.5,0.152,0.13]", "geometry.flow_axis=x", "numerics.dt_s=0.1",
          "dem.dt_s=0.01", "grid.cell_size_m=0.05", "numerics.output_interval_s=0.5"]
#: A small floating bed (12 spheres) to exercise the DEM side.
BED = ["solids.ice.count=12", "numerics.output_interval_s=0.2", "grid.kernel=gaussian"]


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One settled packing of the small bed for the whole module."""
    return tmp_path_factory.mktemp("packings")


def sphere(t_end, *more):
    return load_scene(CASES / "single_ice_sphere.toml", SPHERE + [f"numerics.t_end_s={t_end}", *more])


def bed(t_end, *more):
    return load_scene(CASES / "ice_bed_floating.toml", BED + [f"numerics.t_end_s={t_end}", *more])


def test_single_sphere_run_closes_the_ledger_and_writes_the_folder(tmp_path):
    summary = driver.run_scene(sphere(1.5), tmp_path, progress=False)
    assert summary["model"] == "full"
    for q in ("mass_kg", "energy_J"):
        assert summary["ledger"]["max_relative_error"][q] < 1e-9
    ts = pd.read_csv(tmp_path / "timeseries.csv")
    assert list(ts.columns) == driver.COLUMNS
    assert ts["t_s"].iloc[-1] == pytest.approx(1.5)
    # the ice takes heat from 299 K water: particle warms, the water leaving is colder than the inlet
    assert ts["mean_T_particle_K"].iloc[-1] > 257.15
    assert (ts["heat_rate_W"].iloc[1:] > 0).all()
    assert ts["fluid_T_out_K"].iloc[-1] < 299.15
    pvd = (tmp_path / "fields" / "fluid.pvd").read_text()
    assert pvd.count("<DataSet") == len(ts) == 4
    assert len(list((tmp_path / "particles").glob("*.vtu"))) == len(ts)
    assert (tmp_path / output.CHECKPOINT).exists()


def _final(folder):
    arrays, info = output.load_checkpoint(folder)
    rows = pd.read_csv(folder / "timeseries.csv").drop(columns=[c for c in driver.COLUMNS if c.startswith("wall")])
    return arrays, info, rows


@pytest.mark.parametrize("make, t_half, t_end", [(sphere, 0.5, 1.0), (bed, 0.4, 0.8)])
def test_restart_reproduces_the_uninterrupted_run_bitwise(tmp_path, cache, make, t_half, t_end):
    straight, part = tmp_path / "straight", tmp_path / "part"
    driver.run_scene(make(t_end), straight, progress=False, packing_cache=cache)
    driver.run_scene(make(t_half), part, progress=False, packing_cache=cache)
    driver.run_scene(make(t_end), part, restart_from=part, progress=False, packing_cache=cache)
    a, info_a, rows_a = _final(straight)
    b, info_b, rows_b = _final(part)
    assert info_a["time_s"] == info_b["time_s"] == pytest.approx(t_end)
    skip = {"rows"}
    assert set(a) == set(b)
    for k in a:
        if k not in skip:
            assert np.array_equal(a[k], b[k]), k
    pd.testing.assert_frame_equal(rows_a, rows_b, check_exact=True)
    assert info_a["ledger"] == info_b["ledger"]


def test_bed_particles_move_and_melt_with_closed_ledger(tmp_path, cache):
    summary = driver.run_scene(bed(0.6, "solids.ice.T_initial_K=272.5"), tmp_path, progress=False,
                               packing_cache=cache)
    for q in ("mass_kg", "energy_J"):
        assert summary["ledger"]["max_relative_error"][q] < 1e-9
    ts = pd.read_csv(tmp_path / "timeseries.csv")
    assert ts["solid_mass_kg"].iloc[-1] < ts["solid_mass_kg"].iloc[0]
    assert summary["timers_s"]["dem"] > 0


def test_dem_step_must_divide_the_fluid_step(tmp_path):
    with pytest.raises(ConfigError, match="does not divide"):
        driver.run_scene(sphere(1.0, "dem.dt_s=0.03"), tmp_path, progress=False)


def test_divergence_keeps_the_last_checkpoint_and_names_it(tmp_path, monkeypatch):
    original = FluidSolver.step

    def failing(self, state, couplings, dt):
        if state.step == 7:
            raise SolverDivergedError(f"step 8 (t = {state.time_s:g} s): velocity = 1e9 at index (1, 1, 1)")
        return original(self, state, couplings, dt)

    monkeypatch.setattr(FluidSolver, "step", failing)
    with pytest.raises(SolverDivergedError, match=r"velocity = 1e9 at index \(1, 1, 1\).*checkpoint.*t = 0.5 s"):
        driver.run_scene(sphere(2.0), tmp_path, progress=False)
    _, info = output.load_checkpoint(tmp_path)
    assert info["time_s"] == pytest.approx(0.5)


def test_cli_runs_and_restarts_the_full_model(tmp_path):
    out = tmp_path / "cli"
    args = ["--quiet", "run", str(CASES / "single_ice_sphere.toml"), "--model", "full", "--out", str(out)]
    sets = [x for s in SPHERE for x in ("--set", s)]
    assert main(args + sets + ["--set", "numerics.t_end_s=1.0"]) == 0
    assert json.loads((out / "summary.json").read_text())["model"] == "full"
    assert main(args + sets + ["--set", "numerics.t_end_s=1.5", "--restart"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["sim_time_s"] == pytest.approx(1.5) and summary["restarted"]
    assert pd.read_csv(out / "timeseries.csv")["t_s"].tolist() == pytest.approx([0.0, 0.5, 1.0, 1.5])


def test_plane_mean_pressure_is_exact_for_a_linear_field_and_refuses_outside_the_cells():
    """The wax bed's probe (thesis §5.2.1: surface average at y = 0.05 m): on the 0.3 m cylinder of
    30 mm cells a field p = 700 - 1000 z [Pa] is averaged over the masked plane to 700 - 50 = 650 Pa
    exactly (linear between the centres at 45 and 75 mm); a probe below the first centre is refused."""
    from cdmelt.fullmodel.setup import build_grid

    grid = build_grid(load_scene(CASES / "wax_bed_full.toml"))
    z = grid.origin_m[2] + (np.arange(grid.shape[2]) + 0.5) * grid.h[2]
    p = np.broadcast_to(700.0 - 1000.0 * z, grid.shape).copy()
    p[~grid.fluid] = 1e9                                    # outside the cylinder: never averaged
    assert driver.plane_mean_pressure_Pa(grid, p, 0.05) == pytest.approx(650.0, rel=1e-13)
    with pytest.raises(ConfigError, match="pressure_probe_height_m"):
        driver.plane_mean_pressure_Pa(grid, p, 0.01)
