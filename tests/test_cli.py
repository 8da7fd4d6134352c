"""The cdmelt command: one-line errors without traceback, plan and run on example scenes."""

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from cdmelt.cli import main

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"


def cdmelt(*args):
    return subprocess.run([sys.executable, "-m", "cdmelt.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("override, words", [
    ("fluid.colour=1", "unknown key 'fluid.colour'"),
    ("solids.wax.diameter_m=-1", "solids[1].diameter_m = -1.0 is out of range"),
    ("dem.dt_s=0.005", "dem.dt_s = 0.005 is too large"),
])
def test_plan_bad_scene_exits_nonzero_with_one_line(override, words):
    res = cdmelt("plan", str(CASES / "wax_bed.toml"), "--set", override)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cdmelt: error:") and words in lines[0]
    assert "Traceback" not in res.stderr


def test_plan_solidus_above_liquidus_one_line():
    res = cdmelt("plan", str(CASES / "wax_parcel.toml"), "--set", "solids.wax.T_solidus_K=350",
                 "--set", "solids.wax.T_liquidus_K=340")
    assert res.returncode == 2 and "must be below T_liquidus_K" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_missing_scene_file_is_a_clear_error(tmp_path, capsys):
    assert main(["plan", str(tmp_path / "nope.toml")]) == 2
    assert "cannot read scene" in capsys.readouterr().err


def test_version():
    res = cdmelt("--version")
    assert res.returncode == 0 and res.stdout.startswith("cdmelt ")


def test_run_writes_the_results_folder_and_restarts(tmp_path, capsys):
    out = tmp_path / "wax"
    scene = str(CASES / "wax_parcel.toml")
    assert main(["--quiet", "run", scene, "--out", str(out), "--set", "numerics.dt_s=0.01"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "lumped"
    assert summary["scene"]["scene"]["name"] == "wax_parcel"
    assert summary["ledger"]["wax"]["energy_rel_error"] < 1e-9
    ts = pd.read_csv(out / "timeseries.csv")
    assert ts.columns[0] == "t_s" and "mass_kg" in ts and "heat_in_J" in ts
    # run 100 s, then restart to the full time: same final state as the straight run
    out2 = tmp_path / "wax2"
    assert main(["--quiet", "run", scene, "--out", str(out2), "--set", "numerics.dt_s=0.01",
                 "--set", "numerics.t_end_s=100.0"]) == 0
    assert main(["--quiet", "run", scene, "--out", str(out2), "--set", "numerics.dt_s=0.01", "--restart"]) == 0
    ts2 = pd.read_csv(out2 / "timeseries.csv")
    assert ts2["t_s"].iloc[-1] == pytest.approx(ts["t_s"].iloc[-1])
    assert ts2["mass_kg"].iloc[-1] == pytest.approx(ts["mass_kg"].iloc[-1], rel=1e-12, abs=1e-15)
    assert ts2["heat_in_J"].iloc[-1] == pytest.approx(ts["heat_in_J"].iloc[-1], rel=1e-12)


def test_run_of_a_model_not_yet_built_says_so(tmp_path, capsys):
    # The full model softens parcels under the load of their DEM contacts: a single fixed particle has none, and
    # its full run is refused by name.
    more = ["scene.model=full", "geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]", "geometry.flow_axis=z",
            "grid.cell_size_m=0.03", "physics.softening=true", "solids.wax.softening.onset_K=330"]
    assert main(["run", str(CASES / "wax_parcel.toml"), *[a for m in more for a in ("--set", m)],
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("cdmelt: error: physics.softening = true: a parcel softens under the load of its DEM")


def test_run_gasifier_scene_writes_a_complete_folder_and_refuses_restart(tmp_path):
    out = tmp_path / "gasifier"
    res = cdmelt("run", str(CASES / "gasifier.toml"), "--out", str(out), "--set", "numerics.t_end_s=20", "--quiet")
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["sim_time_s"] == pytest.approx(20.0)
    errors = summary["ledger_errors"]
    assert set(errors["elements"]) == {"C", "H", "O", "N"}
    assert max(abs(e) for e in errors["elements"].values()) <= 1e-10 and abs(errors["energy"]) <= 1e-10
    assert (out / "COMPLETE").is_file() and (out / "profiles.csv").is_file()
    res = cdmelt("run", str(CASES / "gasifier.toml"), "--out", str(out), "--restart", "--quiet")
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and "writes no checkpoint" in lines[0]
