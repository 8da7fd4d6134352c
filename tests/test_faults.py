"""Faults: killed runs restart to the uninterrupted run's files, restarts check their scene, every bad
input or failing disk is one line with exit code 2, a partial folder is never taken for a finished one."""

import errno
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cdmelt.cli import main
from cdmelt.toolkit import checkpoint, outdir, results

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
WAX = str(CASES / "wax_parcel.toml")
ICE = str(CASES / "single_ice_sphere.toml")
BED = str(CASES / "wax_bed.toml")
#: The 1D wax bed cut down so that a run takes seconds.
BED_SMALL = ("--set", "numerics.bed_cells=20", "--set", "numerics.t_end_s=300", "--set",
             "numerics.output_interval_s=5")
WALL_KEYS = {"wall_time_s", "timers_s"}


def cdmelt(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "cdmelt.cli", "--quiet", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def run_cli(*args, timeout=600):
    p = cdmelt(*args)
    out, err = p.communicate(timeout=timeout)
    return p.returncode, err


def one_line_error(capsys_or_err, rc, *words):
    err = capsys_or_err if isinstance(capsys_or_err, str) else capsys_or_err.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("warning:")]   # the scene's warnings
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("cdmelt: error:"), err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def strip_wall(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in WALL_KEYS}


def assert_same_folder(a: Path, b: Path, files=("timeseries.csv",)):
    """Result files equal byte for byte; summary.json equal but for the wall times."""
    for name in files:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert strip_wall(sa) == strip_wall(sb)
    assert outdir.is_complete(a) and outdir.is_complete(b)


def kill_when_checkpointed(args, folder: Path, name: str, timeout=300.0):
    """Start a run, SIGKILL it as soon as it has written a checkpoint; returns whether it was killed mid-run."""
    p = cdmelt(*args)
    t0 = time.monotonic()
    assert args[0] == "run"
    while time.monotonic() - t0 < timeout:
        if (folder / name).exists():
            break
        if p.poll() is not None:
            break
        time.sleep(0.02)
    killed = p.poll() is None
    if killed:
        os.kill(p.pid, signal.SIGKILL)
    p.communicate()
    return killed


# --------------------------------------------------------------------------- kill and restart


def test_lumped_killed_by_pid_restarts_to_the_uninterrupted_files(tmp_path):
    args = ("run", WAX, "--set", "numerics.dt_s=1e-5", "--set", "numerics.t_end_s=120", "--set",
            "outputs.checkpoint_interval_s=2")
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    killed = kill_when_checkpointed((*args, "--out", str(cut)), cut, "checkpoint.json")
    assert killed, "the run ended before it could be killed; lengthen it"
    assert not outdir.is_complete(cut)
    assert not (cut / "summary.json").exists()
    assert run_cli(*args, "--out", str(cut), "--restart")[0] == 0
    assert main(["--quiet", *args, "--out", str(ref)]) == 0
    assert_same_folder(ref, cut)


def test_bed1d_killed_by_pid_restarts_to_the_uninterrupted_files(tmp_path):
    args = ("run", BED, *BED_SMALL)
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    killed = kill_when_checkpointed((*args, "--out", str(cut)), cut, "checkpoint.npz")
    assert killed, "the run ended before it could be killed; lengthen it"
    assert not outdir.is_complete(cut)
    assert run_cli(*args, "--out", str(cut), "--restart")[0] == 0
    assert main(["--quiet", *args, "--out", str(ref)]) == 0
    assert_same_folder(ref, cut, files=("timeseries.csv", "profiles.csv"))


def test_resolved_interrupted_restarts_to_the_uninterrupted_rows(tmp_path, monkeypatch):
    from cdmelt.reduced import single
    from cdmelt.toolkit.scene import load_scene

    scene = load_scene(ICE, ["numerics.t_end_s=60"])
    straight = single.run_with_checkpoints(scene, tmp_path / "ref", "resolved", checkpoint_wall_s=1e9)
    calls = {"n": 0}
    real = checkpoint.write_json

    def write_then_die(*a, **kw):
        real(*a, **kw)
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt   # an interruption right after the third checkpoint

    monkeypatch.setattr(checkpoint, "write_json", write_then_die)
    with pytest.raises(KeyboardInterrupt):
        single.run_with_checkpoints(scene, tmp_path / "cut", "resolved", checkpoint_wall_s=0.0)
    monkeypatch.setattr(checkpoint, "write_json", real)
    chk = checkpoint.read_json(tmp_path / "cut" / results.CHECKPOINT, single.CHECKPOINT_FORMAT)
    t_chk = float(checkpoint.unpack_floats(chk["classes"]["ice"]["stepper"]["floats"])[10])
    assert 0.0 < t_chk < 60.0
    again = single.run_with_checkpoints(scene, tmp_path / "cut", restart=True)
    a, b = straight.per_class["ice"], again.per_class["ice"]
    for k in a.columns:
        assert np.array_equal(a.columns[k], b.columns[k]), k
    assert a.ledger_error == b.ledger_error and a.t_removed_s == b.t_removed_s or (
        math.isnan(a.t_removed_s) and math.isnan(b.t_removed_s))


def test_lumped_restart_to_a_longer_end_keeps_the_junction_heat_rate(tmp_path):
    """Rows up to the old end are the straight run's bit for bit; after it, the old run's last step (cut
    short to land on its end time) leaves a round-off difference; the junction row keeps its heat rate."""
    short, full = tmp_path / "short", tmp_path / "full"
    base = (WAX, "--set", "numerics.dt_s=0.01")
    assert main(["--quiet", "run", *base, "--set", "numerics.t_end_s=100", "--out", str(short)]) == 0
    assert main(["--quiet", "run", *base, "--out", str(short), "--restart"]) == 0
    assert main(["--quiet", "run", *base, "--out", str(full)]) == 0
    a, b = pd.read_csv(short / "timeseries.csv"), pd.read_csv(full / "timeseries.csv")
    assert a.shape == b.shape
    before = a["t_s"] < 100.0 - 1e-9
    assert a[before].equals(b[before])
    for col in ("mass_kg", "T_K", "heat_in_J", "heat_rate_W"):
        assert np.allclose(a[col], b[col], rtol=1e-9, atol=1e-12), col
    junction = int(np.flatnonzero(np.isclose(a["t_s"], 100.0))[0])
    assert a["heat_rate_W"][junction] > 0.0
    assert a["heat_rate_W"][junction] == pytest.approx(b["heat_rate_W"][junction], rel=1e-9)


# --------------------------------------------------------------------------- restart integrity


@pytest.mark.parametrize("key, value", [
    ("fluid.T_K", "310.0"), ("solids.wax.diameter_m", "0.012"), ("numerics.dt_s", "0.02"),
    ("physics.nusselt", "'whitaker'"), ("fluid.velocity_m_s", "0.5"), ("physics.removal_beta", "0.9"),
])
def test_restart_refuses_a_changed_physics_key_naming_it(tmp_path, capsys, key, value):
    out = tmp_path / "r"
    base = ["--quiet", "run", WAX, "--set", "numerics.dt_s=0.01", "--set", "numerics.t_end_s=50", "--out", str(out)]
    assert main(base) == 0
    before = (out / "checkpoint.json").read_bytes()
    rc = main([*base, "--set", f"{key}={value}", "--restart"])
    line = one_line_error(capsys, rc, key.replace("solids.wax", "solids[0]"), "changed from")
    assert value.strip("'") in line
    assert (out / "checkpoint.json").read_bytes() == before


def test_restart_with_only_allowed_keys_changed_continues_and_says_so(tmp_path, capsys):
    out = tmp_path / "r"
    base = ["run", WAX, "--set", "numerics.dt_s=0.01", "--out", str(out)]
    assert main([*base, "--set", "numerics.t_end_s=50"]) == 0
    capsys.readouterr()
    assert main([*base, "--set", "numerics.t_end_s=80", "--set", "outputs.fields=false",
                 "--set", "scene.description='x'", "--restart"]) == 0
    err = capsys.readouterr().err
    assert "restart: numerics.t_end_s 50.0 -> 80.0 (allowed" in err
    assert "restart: outputs.fields" in err
    assert json.loads((out / "summary.json").read_text())["sim_time_s"] == pytest.approx(80.0)


def test_restart_refuses_a_shorter_end_time(tmp_path, capsys):
    out = tmp_path / "r"
    base = ["--quiet", "run", WAX, "--set", "numerics.dt_s=0.01", "--out", str(out)]
    assert main([*base, "--set", "numerics.t_end_s=50"]) == 0
    one_line_error(capsys, main([*base, "--set", "numerics.t_end_s=20", "--restart"]), "numerics.t_end_s = 20.0",
                   "shorter")


def test_bed1d_restart_refuses_a_changed_physics_key(tmp_path, capsys):
    out = tmp_path / "b"
    base = ["--quiet", "run", BED, *BED_SMALL, "--set", "numerics.t_end_s=30", "--out", str(out)]
    assert main(base) == 0
    one_line_error(capsys, main([*base, "--set", "fluid.T_K=370", "--restart"]), "fluid.T_K", "363.15", "370.0")


# --------------------------------------------------------------------------- checkpoints refused by name


@pytest.mark.parametrize("damage", ["truncate", "empty", "garbage", "flip"])
def test_corrupt_lumped_checkpoint_is_refused_by_name(tmp_path, capsys, damage):
    out = tmp_path / "c"
    base = ["--quiet", "run", WAX, "--set", "numerics.dt_s=0.01", "--set", "numerics.t_end_s=50", "--out", str(out)]
    assert main(base) == 0
    path = out / "checkpoint.json"
    data = path.read_bytes()
    damaged = {"truncate": data[: len(data) // 2], "empty": b"", "garbage": os.urandom(300),
               "flip": data.replace(b'"rows":["0x0', b'"rows":["0x1', 1)}[damage]
    assert damaged != data
    path.write_bytes(damaged)
    one_line_error(capsys, main([*base, "--restart"]), str(path))


@pytest.mark.parametrize("damage", ["truncate", "empty", "garbage", "flip"])
def test_corrupt_bed1d_checkpoint_is_refused_by_name(tmp_path, capsys, damage):
    out = tmp_path / "c"
    base = ["--quiet", "run", BED, *BED_SMALL, "--set", "numerics.t_end_s=30", "--out", str(out)]
    assert main(base) == 0
    path = out / "checkpoint.npz"
    data = bytearray(path.read_bytes())
    if damage == "flip":   # one byte inside the stored arrays (npz members are stored uncompressed)
        data[len(data) // 2] ^= 0xFF
    damaged = {"truncate": bytes(data[: len(data) // 2]), "empty": b"", "garbage": os.urandom(300),
               "flip": bytes(data)}[damage]
    path.write_bytes(damaged)
    one_line_error(capsys, main([*base, "--restart"]), str(path))


def test_restart_with_nothing_to_restart(tmp_path, capsys):
    one_line_error(capsys, main(["run", WAX, "--out", str(tmp_path / "none"), "--restart"]), "no checkpoint")
    one_line_error(capsys, main(["run", BED, "--out", str(tmp_path / "none2"), "--restart"]), "no checkpoint")


# --------------------------------------------------------------------------- the folder and the disk


def test_out_that_is_a_file_or_under_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    one_line_error(capsys, main(["run", WAX, "--out", str(f)]), "is a file")
    one_line_error(capsys, main(["run", WAX, "--out", str(f / "sub")]), "under the file")
    one_line_error(capsys, main(["validate", "--out", str(f)]), "is a file")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_out_not_writable(tmp_path, capsys):
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    try:
        one_line_error(capsys, main(["run", WAX, "--out", str(d)]), "not writable")
    finally:
        d.chmod(0o700)


def test_full_disk_is_one_line_keeps_the_last_checkpoint_and_leaves_no_temporary(tmp_path, capsys, monkeypatch):
    out = tmp_path / "d"
    base = ["--quiet", "run", WAX, "--set", "numerics.dt_s=0.01", "--out", str(out)]
    assert main([*base, "--set", "numerics.t_end_s=50"]) == 0
    good = (out / "checkpoint.json").read_bytes()

    def no_space(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(outdir.os, "fsync", no_space)
    line = one_line_error(capsys, main([*base, "--restart"]), "No space left on device", "disk is full")
    assert "checkpoint.json" in line or "timeseries.csv" in line or "summary.json" in line
    assert (out / "checkpoint.json").read_bytes() == good
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]
    assert not outdir.is_complete(out)


def test_atomic_write_failure_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "a.txt"
    outdir.atomic_write_text(target, "old")

    class Boom(Exception):
        pass

    with pytest.raises(Boom):
        with outdir.atomic_writer(target, "w") as fh:
            fh.write("new, half")
            raise Boom
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_second_run_into_a_locked_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "busy"
    out.mkdir()
    with outdir.FolderLock(out):
        line = one_line_error(capsys, main(["run", WAX, "--out", str(out)]), "in use by another cdmelt run")
        assert str(os.getpid()) in line
    assert main(["--quiet", "run", WAX, "--set", "numerics.t_end_s=10", "--out", str(out)]) == 0


def test_scene_not_utf8_or_not_text(tmp_path, capsys):
    latin = tmp_path / "latin1.toml"
    latin.write_bytes(Path(WAX).read_text().replace("wax_parcel", "wäx").encode("latin-1"))
    one_line_error(capsys, main(["plan", str(latin)]), "not UTF-8")
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\x00\x01\x02" * 50)
    one_line_error(capsys, main(["run", str(binary), "--out", str(tmp_path / "o")]), "not a text file")
    one_line_error(capsys, main(["plan", str(tmp_path)]), "cannot read scene")


def test_threads_beyond_the_cores(capsys):
    one_line_error(capsys, main(["--threads", str((os.cpu_count() or 1) + 1), "plan", WAX]), "--threads")


# --------------------------------------------------------------------------- summary values


def test_non_finite_values_are_strings_with_a_flag_and_not_reached_is_null(tmp_path):
    results.write_summary(tmp_path, scene={"x": 1}, model="m", wall_time_s=1.0, sim_time_s=2.0, ledger={},
                          metrics={"a": math.nan, "b": math.inf, "c": -math.inf, "d": results.not_reached(math.nan),
                                   "e": [1.0, math.nan]})
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["metrics"] == {"a": "nan", "b": "inf", "c": "-inf", "d": None, "e": [1.0, "nan"]}
    assert s["has_non_finite"] is True
    assert s["non_finite_keys"] == ["metrics.a", "metrics.b", "metrics.c", "metrics.e[1]"]


def test_a_particle_that_is_never_removed_reports_null_not_nan(tmp_path):
    out = tmp_path / "n"
    assert main(["--quiet", "run", WAX, "--set", "numerics.t_end_s=20", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["metrics"]["wax"]["t_removed_s"] is None
    assert s["has_non_finite"] is False


# --------------------------------------------------------------------------- numbers read from scenes


@pytest.mark.parametrize("override, words", [
    ("fluid.T_schedule=[[0.0, 300.0], [10.0, -100.0]]", "fluid.T_schedule[1][1] = -100.0 is out of range"),
    ("fluid.T_schedule=[[-5.0, 300.0]]", "fluid.T_schedule[0][0] = -5.0 is out of range"),
    ("numerics.dt_s=500", "numerics.dt_s = 500.0 exceeds the heating time constant"),
])
def test_nested_and_coarse_values_are_refused(capsys, override, words):
    one_line_error(capsys, main(["plan", WAX, "--set", override]), words)


def test_cell_larger_than_the_domain_is_refused(capsys):
    one_line_error(capsys, main(["plan", str(CASES / "ice_bed_floating.toml"), "--set", "grid.cell_size_m=5.0"]),
                   "grid.cell_size_m = 5.0 exceeds the domain's smallest extent")


def test_output_interval_beyond_the_run_is_warned(capsys):
    assert main(["plan", WAX, "--set", "numerics.output_interval_s=1e5"]) == 0
    assert "numerics.output_interval_s = 100000.0 s exceeds numerics.t_end_s" in capsys.readouterr().out


# --------------------------------------------------------------------------- the full model

#: The single ice sphere of §4.2.1 on a coarse 50 mm grid (as tests/test_fullmodel_driver.py).
SPHERE = ["geometry.shape=box", "geometry.size_m=[0.5,0.152,0.13]", "geometry.flow_axis=x", "numerics.dt_s=0.1",
          "dem.dt_s=0.01", "grid.cell_size_m=0.05", "numerics.output_interval_s=0.5"]
FULL_WALL_COLUMNS = ("wall",)


def _full_args(out, t_end, *more):
    sets = [x for s in (*SPHERE, f"numerics.t_end_s={t_end}", *more) for x in ("--set", s)]
    return ["run", ICE, "--model", "full", "--out", str(out), *sets]


def _without_wall(folder):
    ts = pd.read_csv(folder / "timeseries.csv")
    return ts.drop(columns=[c for c in ts if c.startswith(FULL_WALL_COLUMNS)])


def test_full_model_restart_refuses_a_changed_physics_key_and_a_corrupt_checkpoint(tmp_path, capsys):
    out = tmp_path / "f"
    assert main(["--quiet", *_full_args(out, 0.5)]) == 0
    line = one_line_error(capsys, main(["--quiet", *_full_args(out, 1.0, "fluid.T_K=310"), "--restart"]),
                          "fluid.T_K", "299.15", "310.0")
    assert "checkpoint.npz" in line
    one_line_error(capsys, main(["--quiet", *_full_args(out, 1.0, "grid.cell_size_m=0.04"), "--restart"]),
                   "grid.cell_size_m")
    path = out / "checkpoint.npz"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    one_line_error(capsys, main(["--quiet", *_full_args(out, 1.0), "--restart"]), str(path))


@pytest.mark.slow
def test_full_model_killed_by_pid_restarts_to_the_uninterrupted_rows(tmp_path):
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    killed = kill_when_checkpointed(tuple(_full_args(cut, 4.0)), cut, "checkpoint.npz")
    assert killed, "the run ended before it could be killed; lengthen it"
    assert not outdir.is_complete(cut)
    assert run_cli(*_full_args(cut, 4.0), "--restart")[0] == 0
    assert run_cli(*_full_args(ref, 4.0))[0] == 0
    pd.testing.assert_frame_equal(_without_wall(ref), _without_wall(cut), check_exact=True)
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (ref, cut))
    skip = WALL_KEYS | {"restarted", "dem_time_fraction"}
    assert {k: v for k, v in sa.items() if k not in skip} == {k: v for k, v in sb.items() if k not in skip}
    assert outdir.is_complete(cut)


def test_full_model_failing_before_its_first_output_says_no_checkpoint_was_written(tmp_path, monkeypatch):
    from cdmelt.fullmodel import driver
    from cdmelt.fullmodel.fluids import FluidSolver
    from cdmelt.toolkit.errors import SolverDivergedError
    from cdmelt.toolkit.scene import load_scene

    original = FluidSolver.step

    def failing(self, state, couplings, dt):
        if state.step == 1:
            raise SolverDivergedError("velocity = 1e9 at index (1, 1, 1)")
        return original(self, state, couplings, dt)

    monkeypatch.setattr(FluidSolver, "step", failing)
    scene = load_scene(ICE, [*SPHERE, "numerics.t_end_s=2.0"])
    with pytest.raises(SolverDivergedError, match="no checkpoint was written yet"):
        driver.run_scene(scene, tmp_path, progress=False)
    assert not (tmp_path / "checkpoint.npz").exists()
