"""The full CFD-DEM gasifier from a scene: a small shaft (0.4 m, 0.8 m high) with the gasifier scene's
assumptions, its flows scaled by the cross-section, a start-up coal bed and the feed.

It runs from the command line, writes its time series and summary, closes the ledger of mass,
energy, C, H, O, N and ash to 1e-8 at every step, feeds parcels, burns coal, and refuses a tuyere
outside the shaft by name.
"""
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cdmelt.fullmodel.gasifier.build import build_parts
from cdmelt.toolkit.composition import normal_flow_kg_s
from cdmelt.fullmodel.gasifier.run import run_scene
from cdmelt.toolkit import particle_laws as pl
from cdmelt.toolkit.checkpoint import CheckpointError
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
AREA_SCALE = (0.4 / 1.0) ** 2   # the small shaft's cross-section over the scene's bottom one
DEM_DT_S = 5e-4


def _spring_N_m(m_a_kg, m_b_kg):
    """Spring giving 15 DEM steps per collision of the pair's constituents (thesis §4.3.3), halved for margin."""
    m12 = m_a_kg if math.isinf(m_b_kg) else m_a_kg * m_b_kg / (m_a_kg + m_b_kg)
    return 0.5 * m12 * (math.pi / (15 * DEM_DT_S)) ** 2


def small_shaft_scene(tmp_path, t_end_s=2.0) -> Path:
    """gasifier.toml on a 0.4 m x 0.8 m shaft; MSW and slag parcels of single particles (no coarse graining:
    with the thesis's 10 mm MSW constituents in 70 mm parcels, the springs this DEM step allows let a fed
    parcel fall through the bed)."""
    text = (CASES / "gasifier.toml").read_text()
    text = re.sub(r"size_m = \[[^\]]*\]", "size_m = [0.4, 0.4, 0.8]", text)
    g = {"msw_feed_kg_h": 446.0, "coal_feed_kg_h": 50.0, "slag_recycle_kg_h": 130.0, "main_tuyere_Nm3_h": 400.0,
         "secondary_tuyere_Nm3_h": 100.0}
    for key, value in g.items():
        text = re.sub(rf"^{key}\s*=\s*[0-9.e]+", f"{key} = {value * AREA_SCALE:.6g}", text, flags=re.M)
    text = re.sub(r"^secondary_tuyere_height_m\s*=\s*[0-9.e]+", "secondary_tuyere_height_m = 0.6", text, flags=re.M)
    text = re.sub(r"t_end_s = [0-9.]+", f"t_end_s = {t_end_s}", text)
    text = re.sub(r'(name = "msw"\nmaterial = "msw"\n)diameter_m = [0-9.]+\ndiameter_max_m = [0-9.]+',
                  r"\1diameter_m = 0.05\ndiameter_max_m = 0.05", text)
    text = text.replace('parcel_diameter_m = 0.07\nT_initial_K = 300.0\n\n[[solids]]\nname = "coal"',
                        'parcel_diameter_m = 0.05\nT_initial_K = 300.0\n\n[[solids]]\nname = "coal"')
    text = re.sub(r'(name = "slag"\nmaterial = "slag"\n)diameter_m = [0-9.]+\ndiameter_max_m = [0-9.]+\n'
                  r'parcel_diameter_m = [0-9.]+', r"\1diameter_m = 0.03\ndiameter_max_m = 0.03\nparcel_diameter_m = 0.03",
                  text)
    text += "\n[grid]\ncell_size_m = 0.1\n\n"
    mass = {"msw": pl.new_particle_state("msw", 0.05, 300.0)[:4].sum(),
            "coal": pl.new_particle_state("coal", 0.06, 300.0)[:4].sum(),
            "slag": pl.new_particle_state("slag", 0.03, 300.0)[:4].sum(), "wall": math.inf}
    for a, b in [("msw", "msw"), ("msw", "coal"), ("msw", "slag"), ("coal", "coal"), ("coal", "slag"),
                 ("slag", "slag"), ("msw", "wall"), ("coal", "wall"), ("slag", "wall")]:
        text += (f'[[contacts]]\npair = ["{a}", "{b}"]\nspring_N_m = {_spring_N_m(mass[a], mass[b]):.4g}\n'
                 f"restitution = 0.5\n\n")
    path = tmp_path / "small_gasifier.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("gasifier_full")
    scene_path = small_shaft_scene(tmp)
    out = tmp / "run"
    proc = subprocess.run([sys.executable, "-m", "cdmelt.cli", "run", str(scene_path), "--model", "full", "--out", str(out),
                           "--quiet"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return scene_path, out


def test_the_small_shaft_runs_and_closes_every_ledger(small_run):
    _, out = small_run
    summary = json.loads((out / "summary.json").read_text())
    worst = summary["ledger"]["max_relative_error"]
    assert set(worst) == {"mass_kg", "energy_J", "C_kmol", "H_kmol", "O_kmol", "N_kmol", "ash_kg"}
    assert max(worst.values()) < 1e-8, worst
    assert summary["stopped"] is None and summary["sim_time_s"] == pytest.approx(2.0)
    ts = pd.read_csv(out / "timeseries.csv")
    assert ts["t_s"].iloc[-1] == pytest.approx(2.0) and len(ts) >= 3
    exit_X = ts[[c for c in ts.columns if c.startswith("exit_X_")]].iloc[-1]
    assert exit_X.sum() == pytest.approx(1.0, abs=1e-9)
    assert exit_X["exit_X_CO2"] + exit_X["exit_X_CO"] > 1e-3      # the start-up coal burns
    flows = summary["ledger"]["flows"]
    assert flows["tuyeres"]["mass_kg"] > 0.0 and flows["feed"]["mass_kg"] > 0.0


def test_the_tuyeres_bring_the_scenes_normal_flow(small_run):
    scene_path, out = small_run
    scene = load_scene(scene_path)
    summary = json.loads((out / "summary.json").read_text())
    parts = build_parts(scene)
    expected = sum(s.mass_rate_kg_s for s in parts.gas_sources) * summary["sim_time_s"]
    assert summary["ledger"]["flows"]["tuyeres"]["mass_kg"] == pytest.approx(expected, rel=1e-12)
    # 1 Nm3/s of N2 is 1.2506 kg/s (its density at 0 °C and 1 atm, CRC Handbook; ideal gas to 1e-3)
    assert normal_flow_kg_s(3600.0, {"N2": 1.0}) == pytest.approx(1.2506, rel=1e-3)


def test_a_tuyere_outside_the_shaft_is_refused_by_name(tmp_path):
    with pytest.raises(ConfigError, match=r"gasifier\.secondary_tuyere_height_m = 1\.5 is outside the shaft's wall; "
                                          r"allowed \[0\.0, 0\.8\]"):
        load_scene(small_shaft_scene(tmp_path), ["gasifier.secondary_tuyere_height_m=1.5"])


def test_run_scene_returns_the_summary_it_writes(tmp_path):
    scene = load_scene(small_shaft_scene(tmp_path, t_end_s=0.2))
    summary = run_scene(scene, tmp_path / "out")
    assert summary["sim_time_s"] == pytest.approx(0.2)
    assert np.isfinite(summary["ledger"]["max_relative_error"]["energy_J"])


def test_plan_says_which_kinetics_and_radiation_the_full_gasifier_uses():
    proc = subprocess.run([sys.executable, "-m", "cdmelt.cli", "plan", str(CASES / "gasifier.toml"), "--set",
                           "scene.model=full"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for line in (r"gas kinetics\s+laminar finite rate", "eddy dissipation off", r"bed radiation\s+effective conductivity",
                 "Strang-split"):
        assert re.search(line, proc.stdout), line


def test_a_restart_continues_the_run_bit_for_bit_and_refuses_changed_physics(tmp_path):
    scene_path = small_shaft_scene(tmp_path, t_end_s=0.6)
    whole = run_scene(load_scene(scene_path, ["numerics.output_interval_s=0.2"]), tmp_path / "whole")
    part = tmp_path / "part"
    run_scene(load_scene(scene_path, ["numerics.output_interval_s=0.2", "numerics.t_end_s=0.4"]), part)
    resumed = run_scene(load_scene(scene_path, ["numerics.output_interval_s=0.2"]), part, restart_from=part)
    a, b = pd.read_csv(tmp_path / "whole" / "timeseries.csv"), pd.read_csv(part / "timeseries.csv")
    assert resumed["restarted"] and len(a) == len(b) == 4
    columns = [c for c in a.columns if c != "wall_s"]
    np.testing.assert_array_equal(a[columns].to_numpy(), b[columns].to_numpy())
    assert resumed["ledger"]["max_relative_error"] == whole["ledger"]["max_relative_error"]
    with pytest.raises(CheckpointError, match=r"gasifier.f_h changed from 0.3 to 0.5"):
        run_scene(load_scene(scene_path, ["numerics.output_interval_s=0.2", "gasifier.f_h=0.5"]), part,
                  restart_from=part)


def test_each_tuyere_feeds_the_wall_cell_nearest_its_azimuth(tmp_path):
    from cdmelt.fullmodel.gasifier.build import build_grid, tuyere_cells

    grid = build_grid(load_scene(small_shaft_scene(tmp_path)))
    four = tuyere_cells(grid, 0.15, (0.0, 90.0, 180.0, 270.0), "main_tuyere_height_m")
    assert four.sum() == 4 and np.all(np.argwhere(four)[:, 2] == 1)      # the layer of z = 0.15 m (0.1 m cells)
    x, y = grid.centers_m(0), grid.centers_m(1)
    (i, j, _), = np.argwhere(tuyere_cells(grid, 0.15, (90.0,), "main_tuyere_height_m"))
    assert y[j] == y.max() and abs(x[i]) == np.abs(x).min()                # +y side, the wall cell nearest x = 0
    assert not grid.solid_mask[four].any()
