"""Global options (--threads, --quiet, --verbose) are accepted before and after the sub-command."""

from pathlib import Path

import pytest

from cdmelt.cli import build_parser, main

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"


@pytest.mark.parametrize("argv", [
    ["--quiet", "--threads", "2", "plan", "scene.toml"],
    ["plan", "scene.toml", "--quiet", "--threads", "2"],
    ["--threads", "2", "run", "scene.toml", "--quiet"],
    ["validate", "--threads=2", "--quiet", "--suite", "quick"],
])
def test_global_options_before_or_after_the_command(argv):
    args = build_parser().parse_args(argv)
    assert args.quiet is True and args.verbose is False and args.threads == 2


def test_an_option_before_the_command_is_kept_when_absent_after_it():
    args = build_parser().parse_args(["--verbose", "--threads", "3", "run", "scene.toml", "--out", "x"])
    assert args.verbose is True and args.quiet is False and args.threads == 3


def test_no_global_option_gives_the_defaults():
    args = build_parser().parse_args(["plan", "scene.toml"])
    assert (args.quiet, args.verbose, args.threads) == (False, False, None)


@pytest.mark.parametrize("argv", [
    ["plan", "scene.toml", "--quiet", "--verbose"],
    ["--quiet", "plan", "scene.toml", "--verbose"],
])
def test_quiet_and_verbose_exclude_each_other(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and "--verbose" in capsys.readouterr().err


def test_bad_threads_after_the_command_is_a_one_line_error(capsys):
    assert main(["plan", str(CASES / "wax_parcel.toml"), "--threads", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--threads = 0 is out of range" in err[0]


def test_quiet_after_run_silences_the_log(tmp_path, capsys):
    scene = str(CASES / "wax_parcel.toml")
    short = ["--set", "numerics.dt_s=0.05", "--set", "numerics.t_end_s=20.0"]
    assert main(["run", scene, "--out", str(tmp_path / "loud"), *short]) == 0
    assert "results in" in capsys.readouterr().err
    assert main(["run", scene, "--out", str(tmp_path / "quiet"), *short, "--quiet"]) == 0
    assert capsys.readouterr().err == ""
