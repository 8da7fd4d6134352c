"""cdmelt sweep: designs, per-case results equal to `cdmelt run`, skipping finished cases, a failing case, a
killed worker's case rerun, the SLURM/PBS job scripts, and bad sweep files refused in one line.

The runs use a LocalCluster of 2 worker processes on the single ice sphere (lumped and resolved models),
each case a second or so once the worker has imported the models.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from cdmelt.cli import main
from cdmelt.sweep import case_hash, load_sweep, run_sweep
from cdmelt.sweep import cluster as sweep_cluster
from cdmelt.sweep.design import unit_sample
from cdmelt.toolkit.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "validation" / "cases"
SPHERE = CASES / "single_ice_sphere.toml"
GASIFIER = CASES / "gasifier.toml"
FAILING = "physics.nusselt=\"mixed_convection\""   # passes the scene loader, refused by the particle model


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def cdmelt(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "cdmelt.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT, check=False)


@pytest.fixture(scope="module")
def client():
    from distributed import Client

    cluster = sweep_cluster.local_cluster(2)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


# --- designs ---------------------------------------------------------------------------------------------


def test_existing_sweep_files_load_with_their_cases():
    floating = load_sweep(CASES / "sweeps" / "ice_bed_floating_conditions.toml")
    assert floating.design == "set" and len(floating.cases) == 5
    assert floating.cases[0].label == "v0.01_T303.15"
    assert floating.cases[0].overrides == ("fluid.velocity_m_s=0.01", "fluid.T_K=303.15")
    contacts = load_sweep(CASES / "sweeps" / "ice_bed_nonfloating_contacts.toml")
    assert len(contacts.cases) == 12 and contacts.keys[:2] == ("contacts.0.restitution", "contacts.0.spring_N_m")
    assert contacts.scene_path == (CASES / "ice_bed_nonfloating.toml").resolve()


def test_grid_is_the_product_of_its_lists(tmp_path):
    f = write(tmp_path / "g.toml", f'scene = "{SPHERE}"\nfixed = ["numerics.t_end_s=300.0"]\n[grid]\n'
                                   '"fluid.T_K" = [293.15, 303.15]\nfluid.velocity_m_s = [0.03, 0.06, 0.09]\n')
    sw = load_sweep(f)
    assert len(sw.cases) == 6 and sw.keys == ("numerics.t_end_s", "fluid.T_K", "fluid.velocity_m_s")
    assert {(c.values["fluid.T_K"], c.values["fluid.velocity_m_s"]) for c in sw.cases} == {
        (t, v) for t in (293.15, 303.15) for v in (0.03, 0.06, 0.09)}
    assert all(c.overrides[0] == "numerics.t_end_s=300.0" for c in sw.cases)
    assert len({c.label for c in sw.cases}) == 6


@pytest.mark.parametrize("method", ["lhs", "sobol"])
def test_sample_stays_in_its_ranges_and_repeats_with_its_seed(tmp_path, method):
    text = (f'scene = "{GASIFIER}"\nrunner = "gasifier_steady"\n[sample]\nmethod = "{method}"\nn = 16\nseed = 3\n'
            '[sample.ranges]\n"gasifier.f_h" = [0.1, 0.5]\n'
            '"gasifier.liquid_slag_viscosity_Pa_s" = [2.5, 100.0, "log"]\n'
            '"geometry.size_m.0" = [0.8, 1.2]\n"numerics.bed_cells" = [20, 40]\n')
    a, b = load_sweep(write(tmp_path / "a.toml", text)), load_sweep(write(tmp_path / "b.toml", text))
    assert [c.overrides for c in a.cases] == [c.overrides for c in b.cases]
    v = np.array([[c.values[k] for k in a.keys] for c in a.cases], dtype=float)
    assert v.shape == (16, 4)
    assert np.all((v[:, 0] >= 0.1) & (v[:, 0] <= 0.5)) and np.all((v[:, 1] >= 2.5) & (v[:, 1] <= 100.0))
    assert np.all(v[:, 3] == np.round(v[:, 3])) and isinstance(a.cases[0].values["numerics.bed_cells"], int)
    # Latin hypercube / Sobol' (power of 2): each of 16 equal strata of every axis holds one point
    u = unit_sample(method, 16, 4, 3)
    for j in range(4):
        assert sorted(np.floor(u[:, j] * 16).astype(int)) == list(range(16))
    # an array element becomes one override of the whole array, the other elements the scene's
    assert f"geometry.size_m=[{a.cases[0].values['geometry.size_m.0']!r}, 1.4, 4.0]" in a.cases[0].overrides


def test_the_hash_follows_the_built_scene(tmp_path):
    sw = load_sweep(write(tmp_path / "s.toml", f'scene = "{SPHERE}"\n[[set]]\nlabel = "a"\n'
                                              'overrides = ["fluid.T_K=300.0", "fluid.velocity_m_s=0.05"]\n'
                                              '[[set]]\nlabel = "b"\n'
                                              'overrides = ["fluid.velocity_m_s=0.05", "fluid.T_K=300.0"]\n'
                                              '[[set]]\nlabel = "c"\noverrides = ["fluid.T_K=301.0"]\n'))
    ha, hb, hc = (case_hash(sw, c) for c in sw.cases)
    assert ha == hb != hc


# --- bad sweep files: one line, exit 2 ---------------------------------------------------------------------


@pytest.mark.parametrize("body, words", [
    ('[[set]]\nlabel = "x"\noverrides = ["fluid.colour=1"]\n', "sweep case 'x': unknown key 'fluid.colour'"),
    ('[sample]\nn = 4\n[sample.ranges]\n"fluid.T_K" = [310.0, 290.0]\n', "low = 310.0 > high = 290.0"),
    ('[grid]\n', "[grid] has no keys"),
    ('', "exactly one design"),
    ('[grid]\n"fluid.T_K" = []\n', "must be a non-empty list"),
    ('[sample]\nmethod = "halton"\nn = 4\n[sample.ranges]\n"fluid.T_K" = [290.0, 300.0]\n', "sample.method"),
    ('colour = 1\n[grid]\n"fluid.T_K" = [300.0]\n', "unknown key 'colour'"),
    ('[grid]\n"solids.0.diameter_m" = [0.036, -1.0]\n', "solids[0].diameter_m = -1.0 is out of range"),
])
def test_bad_sweep_files_are_refused_in_one_line(tmp_path, capsys, body, words):
    f = write(tmp_path / "bad.toml", f'scene = "{SPHERE}"\n' + body)
    assert main(["sweep", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("cdmelt: error:") and words in err[0], err
    assert not (tmp_path / "out").exists()


def test_unreachable_scheduler_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sweep_cluster, "CONNECT_TIMEOUT_S", 2)
    f = write(tmp_path / "s.toml", f'scene = "{SPHERE}"\nmodel = "lumped"\n[grid]\n"fluid.T_K" = [300.0]\n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cdmelt: error: --scheduler 'tcp://127.0.0.1:9': cannot reach")


# --- job scripts of the queues (no queue needed) --------------------------------------------------------------


CLUSTER = ('[cluster]\ncores = 4\nmemory = "8GB"\nqueue = "normal"\naccount = "proj"\nwalltime = "01:00:00"\n'
           'job_extra_directives = ["--exclusive"]\n')


def test_slurm_and_pbs_job_scripts_follow_the_cluster_table(tmp_path):
    sw = load_sweep(write(tmp_path / "s.toml", f'scene = "{SPHERE}"\n[grid]\n"fluid.T_K" = [300.0]\n' + CLUSTER))
    slurm = sweep_cluster.job_script("slurm", sw.cluster)
    for line in ("#SBATCH -p normal", "#SBATCH -A proj", "#SBATCH -t 01:00:00", "#SBATCH --cpus-per-task=4",
                 "#SBATCH --mem=8G", "#SBATCH --exclusive", "export NUMBA_NUM_THREADS=1"):
        assert line in slurm.splitlines(), (line, slurm)
    assert "--nworkers 4" in slurm and "--nthreads 1" in slurm and "distributed.cli.dask_worker" in slurm
    pbs = sweep_cluster.job_script("pbs", sw.cluster)
    for line in ("#PBS -q normal", "#PBS -A proj", "#PBS -l walltime=01:00:00", "#PBS --exclusive",
                 "export NUMBA_NUM_THREADS=1"):
        assert line in pbs.splitlines(), (line, pbs)
    assert "#PBS -l select=1:ncpus=4:mem=" in pbs and "--nworkers 4" in pbs
    two = sweep_cluster.job_script("slurm", {**sw.cluster, "processes": 2})
    assert "export NUMBA_NUM_THREADS=1" in two and "--nworkers 2" in two and "--nthreads 2" in two
    with pytest.raises(ConfigError, match="unknown key 'colour'"):
        sweep_cluster.job_script("slurm", {**sw.cluster, "colour": 1})
    with pytest.raises(ConfigError, match="'memory' is required"):
        sweep_cluster.job_script("pbs", {"cores": 4})


def test_cli_prints_the_job_script(tmp_path, capsys):
    f = write(tmp_path / "s.toml", f'scene = "{SPHERE}"\n[grid]\n"fluid.T_K" = [300.0]\n' + CLUSTER)
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--cluster", "slurm", "--job-script"]) == 0
    assert "#SBATCH -p normal" in capsys.readouterr().out and not (tmp_path / "o").exists()


# --- runs on a LocalCluster of 2 processes ---------------------------------------------------------------------


def _same_run(case_dir: Path, ref_dir: Path):
    a, b = (json.loads((d / "summary.json").read_text()) for d in (case_dir, ref_dir))
    assert a["metrics"] == b["metrics"] and a["scene"] == b["scene"] and a["ledger"] == b["ledger"]
    assert (case_dir / "timeseries.csv").read_bytes() == (ref_dir / "timeseries.csv").read_bytes()


def test_sweep_equals_cdmelt_run_skips_finished_cases_and_records_a_failure(tmp_path, client):
    f = write(tmp_path / "s.toml", f'scene = "{SPHERE}"\nmodel = "lumped"\nfixed = ["numerics.t_end_s=400.0"]\n'
                                   '[[set]]\nlabel = "warm"\noverrides = ["fluid.T_K=303.15"]\n'
                                   '[[set]]\nlabel = "slow"\noverrides = ["fluid.velocity_m_s=0.03"]\n'
                                   f'[[set]]\nlabel = "bad"\noverrides = [{json.dumps(FAILING)}]\n')
    out = tmp_path / "sweep"
    res = run_sweep(f, out, client=client, progress=False)
    assert (res.done, res.failed, res.skipped, res.pending) == (2, 1, 0, 0)
    import pandas as pd

    table = pd.read_csv(out / "sweep.csv", keep_default_na=False).set_index("label")
    assert list(table.index) == ["warm", "slow", "bad"]
    assert list(table.columns[:7]) == ["numerics.t_end_s", "fluid.T_K", "fluid.velocity_m_s", "physics.nusselt",
                                       "status", "wall_s", "error"]
    assert table.loc["bad", "status"] == "failed" and "mixed_convection" in table.loc["bad", "error"]
    assert "\n" not in table.loc["bad", "error"]
    assert (table.loc[["warm", "slow"], "status"] == "done").all()
    for label, ov in (("warm", ["fluid.T_K=303.15"]), ("slow", ["fluid.velocity_m_s=0.03"])):
        ref = tmp_path / f"ref_{label}"
        argv = ["run", str(SPHERE), "--model", "lumped", "--out", str(ref), "--set", "numerics.t_end_s=400.0"]
        assert main(argv + [x for o in ov for x in ("--set", o)]) == 0
        _same_run(out / label, ref)
        summary = json.loads((ref / "summary.json").read_text())
        assert float(table.loc[label, "ice.t_removed_s"]) == summary["metrics"]["ice"]["t_removed_s"]
    assert float(table.loc["warm", "fluid.T_K"]) == 303.15 and table.loc["slow", "fluid.T_K"] == ""
    # the same command again: the finished cases are skipped (their files untouched), the failed one rerun
    stamps = {p: p.stat().st_mtime_ns for d in ("warm", "slow") for p in (out / d).iterdir()}
    again = run_sweep(f, out, client=client, progress=False)
    assert (again.done, again.failed, again.skipped) == (0, 1, 2)
    assert stamps == {p: p.stat().st_mtime_ns for d in ("warm", "slow") for p in (out / d).iterdir()}
    assert len((out / "bad" / "attempts.log").read_text().splitlines()) == 2
    # a changed case (its hash differs) is rerun, the other finished one is not
    write(f, f.read_text().replace("fluid.T_K=303.15", "fluid.T_K=302.15"))
    changed = run_sweep(f, out, client=client, progress=False)
    assert (changed.done, changed.skipped) == (1, 1)
    assert len((out / "warm" / "attempts.log").read_text().splitlines()) == 2
    assert len((out / "slow" / "attempts.log").read_text().splitlines()) == 1


def test_a_killed_workers_case_is_rerun_and_the_sweep_completes(tmp_path, client):
    f = write(tmp_path / "s.toml", f'scene = "{SPHERE}"\nmodel = "resolved"\n'
                                   'fixed = ["numerics.resolved_dt_s=0.05", "numerics.t_end_s=300.0"]\n'
                                   '[grid]\n"fluid.T_K" = [299.15, 303.15]\n')
    out = tmp_path / "sweep"
    sw = load_sweep(f)
    victim = out / sw.cases[0].label
    done = {}
    t = threading.Thread(target=lambda: done.setdefault("res", run_sweep(sw, out, client=client, progress=False)))
    t.start()
    deadline = time.monotonic() + 120
    while not (victim / "attempts.log").exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    pid = int((victim / "attempts.log").read_text().split()[0])
    assert pid != os.getpid()
    os.kill(pid, signal.SIGKILL)
    killed_mid_case = not (victim / "case.json").exists()
    t.join(timeout=300)
    assert not t.is_alive()
    res = done["res"]
    assert (res.done, res.failed, res.pending) == (2, 0, 0)
    assert killed_mid_case          # the case had started and not finished when its worker died
    starts = [int(line.split()[0]) for line in (victim / "attempts.log").read_text().splitlines()]
    assert len(starts) == 2 and starts[0] == pid and starts[1] != pid
    ref = tmp_path / "ref"
    assert main(["run", str(SPHERE), "--model", "resolved", "--out", str(ref), "--set", "numerics.resolved_dt_s=0.05",
                 "--set", "numerics.t_end_s=300.0", "--set", f"fluid.T_K={sw.cases[0].values['fluid.T_K']!r}"]) == 0
    _same_run(victim, ref)


@pytest.mark.slow
def test_ctrl_c_leaves_finished_cases_and_the_rest_runs_next_time(tmp_path):
    f = write(tmp_path / "s.toml", f'scene = "{SPHERE}"\nmodel = "resolved"\n'
                                   'fixed = ["numerics.resolved_dt_s=0.05", "numerics.t_end_s=300.0"]\n'
                                   '[grid]\n"fluid.T_K" = [299.15, 301.15, 303.15, 305.15]\n')
    out = tmp_path / "sweep"
    labels = [c.label for c in load_sweep(f).cases]
    argv = [sys.executable, "-m", "cdmelt.cli", "sweep", str(f), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and not (out / labels[0] / "case.json").exists():
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)            # what Ctrl-C in a terminal sends to the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "interrupted" in err, err
    first = json.loads((out / labels[0] / "case.json").read_text())
    assert first["status"] == "done"
    import pandas as pd

    table = pd.read_csv(out / "sweep.csv", keep_default_na=False).set_index("label")
    assert table.loc[labels[0], "status"] == "done" and "pending" in set(table["status"]), err[-2000:]
    stamp = (out / labels[0] / "timeseries.csv").stat().st_mtime_ns
    res = cdmelt("sweep", str(f), "--out", str(out), "--workers", "1", timeout=300)
    assert res.returncode == 0, res.stderr
    assert "0 failed" in res.stdout and "not run" in res.stdout
    table = pd.read_csv(out / "sweep.csv", keep_default_na=False)
    assert (table["status"] == "done").all()
    assert (out / labels[0] / "timeseries.csv").stat().st_mtime_ns == stamp
    assert len((out / labels[0] / "attempts.log").read_text().splitlines()) == 1
