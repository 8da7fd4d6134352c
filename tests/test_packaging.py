"""The folders at the top of the repository install under the cdmelt namespace, and only there."""

import subprocess
import sys
import tomllib
from pathlib import Path

import cdmelt

ROOT = Path(__file__).resolve().parents[1]
TOP = ("toolkit", "reduced", "fullmodel", "validation")


def _folder_packages() -> set[str]:
    names = {"cdmelt"}
    for top in TOP + ("cdmelt",):
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT)
            if "__pycache__" in rel.parts:
                continue
            names.add(".".join(rel.parts) if top == "cdmelt" else "cdmelt." + ".".join(rel.parts))
    return names


def test_pyproject_lists_every_package_folder():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert set(config["packages"]) == _folder_packages()
    assert config["package-dir"] == {"cdmelt": "cdmelt", **{f"cdmelt.{t}": t for t in TOP}}


def test_cdmelt_subpackages_come_from_this_checkout_and_no_top_level_names_are_taken(tmp_path):
    code = ("import importlib.util, cdmelt.toolkit, cdmelt.reduced, cdmelt.fullmodel, cdmelt.validation\n"
            "print(cdmelt.toolkit.__file__)\n"
            "print(*[importlib.util.find_spec(n) is None or 'cdmelt' not in str(importlib.util.find_spec(n).origin)"
            " for n in " + repr(TOP) + "])\n")
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                         env={"PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr
    toolkit_file, taken = res.stdout.strip().splitlines()
    assert Path(toolkit_file).resolve() == ROOT / "toolkit" / "__init__.py"
    assert taken == "True True True True"


def test_public_api_is_on_the_package():
    assert {"load_scene", "plan", "run", "validate"} <= set(cdmelt.__all__)
