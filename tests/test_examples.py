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


# --- the README's five-minute tour, run as written -------------------------------------------------------

README = EXAMPLES.parent / "README.md"


def tour_blocks(language: str) -> list[str]:
    """The fenced ``language`` blocks of the README's tour section, in order."""
    text = README.read_text(encoding="utf-8")
    tour = text.split("## A five-minute tour", 1)[1].split("\n## ", 1)[0]
    return re.findall(rf"```{language}\n(.*?)```", tour, re.S)


def tour_commands() -> list[str]:
    return [line.strip() for block in tour_blocks("bash") for line in block.splitlines() if line.strip()]


def _param(cmd):
    marks = [pytest.mark.slow] if cmd.startswith("cdmelt validate") else []  # the quick suite: minutes
    return pytest.param(cmd, marks=marks, id=cmd.split(" --")[0])


@pytest.fixture
def newcomer_dir(tmp_path):
    """An empty folder in which the repository's example scenes are where the README says."""
    (tmp_path / "validation").symlink_to(EXAMPLES.parent / "validation")
    return tmp_path


def test_the_tour_has_its_steps():
    commands = tour_commands()
    assert any(c.startswith("cdmelt run") and "--model lumped" in c for c in commands)
    assert any("ice_bed_floating.toml" in c for c in commands) and any(c.startswith("cdmelt validate") for c in commands)
    assert len(tour_blocks("python")) == 1
    for name in re.findall(r"examples/(\w+\.py)", README.read_text(encoding="utf-8")):
        assert (EXAMPLES / name).exists(), name


@pytest.mark.parametrize("command", [_param(c) for c in tour_commands()])
def test_tour_command_runs_as_written(command, newcomer_dir):
    import shlex

    words = shlex.split(command, comments=True)
    assert words[0] == "cdmelt"
    res = subprocess.run([sys.executable, "-m", "cdmelt.cli", *words[1:]], cwd=newcomer_dir, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    if "--out" in words:
        out = newcomer_dir / words[words.index("--out") + 1]
        assert (out / {"validate": "index.html", "sweep": "sweep.csv"}.get(words[1], "summary.json")).exists()
    if "ice_bed_floating.toml" in command:
        assert (newcomer_dir / "results/ice_bed_small/fields/fluid.pvd").exists()
        assert (newcomer_dir / "results/ice_bed_small/particles/particles.pvd").exists()


def test_tour_python_runs_as_written(newcomer_dir):
    (code,) = tour_blocks("python")
    res = subprocess.run([sys.executable, "-c", code], cwd=newcomer_dir, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "s to melt" in res.stdout and "diameter_m" in res.stdout
