"""A subpackage of ``cdmelt.fullmodel`` as committed at a git revision, importable beside the working tree's.

Used by the A/B benchmarks that time an older revision of one subpackage against the working tree in one
process: its modules are written from ``git show REV:PATH`` into a scratch folder and imported as
``cdmelt.fullmodel.<name>`` (so their relative imports of sibling subpackages resolve to the working tree's).
"""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import cdmelt.fullmodel as fullmodel

ROOT = Path(__file__).resolve().parents[1]


def load_subpackage(rev: str, folder: str, name: str, tmp: Path):
    """The package ``folder`` (e.g. 'fullmodel/dem/') of git ``rev`` as ``cdmelt.fullmodel.<name>``, from ``tmp``."""
    files = subprocess.run(["git", "ls-tree", "--name-only", rev, folder], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    pkg = Path(tmp) / name
    pkg.mkdir()
    for path in files:
        if path.endswith(".py"):
            text = subprocess.run(["git", "show", f"{rev}:{path}"], cwd=ROOT, check=True, capture_output=True,
                                  text=True).stdout
            (pkg / Path(path).name).write_text(text)
    qualified = f"cdmelt.fullmodel.{name}"
    spec = importlib.util.spec_from_file_location(qualified, pkg / "__init__.py", submodule_search_locations=[str(pkg)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[qualified] = module
    spec.loader.exec_module(module)
    setattr(fullmodel, name, module)
    return module
