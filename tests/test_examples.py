"""Every script in examples/ runs as a newcomer would run it, and prints what its docstring promises."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name: str, tmp_path: Path) -> str:
    out = tmp_path / "out"
    res = subprocess.run([sys.executable, str(EXAMPLES / name), str(out)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "Traceback" not in res.stderr
    return res.stdout


def test_every_example_is_tested():
    tested = {"particle_melt_time.py", "wax_bed_pressure_drop.py", "full_run_pandas.py", "validation_report.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_particle_melt_time(tmp_path):
    stdout = run_example("particle_melt_time.py", tmp_path)
    removed = dict(re.findall(r"(\w+): melting starts at .* removed at\s+([\d.]+) s", stdout))
    assert set(removed) == {"ranz_marshall", "whitaker", "melissari_argyropoulos"}
    # the correlation alone moves the melt time: Whitaker's Nu is the highest here, Melissari-Argyropoulos' the lowest
    assert float(removed["whitaker"]) < float(removed["ranz_marshall"]) < float(removed["melissari_argyropoulos"])
    assert (tmp_path / "out" / "whitaker" / "summary.json").exists()


def test_wax_bed_pressure_drop_is_ergun_before_melting(tmp_path):
    stdout = run_example("wax_bed_pressure_drop.py", tmp_path)
    hand, model = re.search(r"Ergun by hand: ([\d.]+) mbar .*1D bed at t = 0: ([\d.]+) mbar", stdout).groups()
    assert hand == model
    assert "wax layer melted at" in stdout


def test_full_run_read_back_with_pandas(tmp_path):
    stdout = run_example("full_run_pandas.py", tmp_path)
    out = tmp_path / "out"
    assert (out / "fields" / "fluid.pvd").exists() and (out / "particles" / "particles.pvd").exists()
    melted = float(re.search(r"ice melted in 5 s: ([\d.]+)%", stdout).group(1))
    assert 0.0 < melted < 100.0


@pytest.mark.slow
def test_validation_report(tmp_path):
    stdout = run_example("validation_report.py", tmp_path)
    assert (tmp_path / "out" / "index.html").exists()
    assert re.search(r"quick suite: \d+ cases, \d+ checks passed, 0 failed", stdout)
