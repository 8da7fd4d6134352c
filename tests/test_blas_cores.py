"""`toolkit.blas.openblas_cores`: the OpenBLAS kernels a process runs, as summary.json records them."""
import json
import os
import platform
import subprocess
import sys

import pytest

from cdmelt.toolkit.blas import openblas_cores


def cores_in_child(env_extra: dict) -> dict:
    """`openblas_cores` of a fresh interpreter with this process's environment and ``env_extra``."""
    code = "import json; from cdmelt.toolkit.blas import openblas_cores; print(json.dumps(openblas_cores()))"
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, **env_extra}, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_cores_are_named_for_both_packages():
    cores = openblas_cores()
    assert set(cores) == {"numpy", "scipy"}
    assert all(v is None or (isinstance(v, str) and v) for v in cores.values())


def test_a_core_named_in_the_environment_is_the_one_reported():
    """OPENBLAS_CORETYPE picks the kernels (every x86-64 CPU runs the Sandybridge ones): the report follows it;
    with this process's own environment a fresh interpreter reports what this one does."""
    if all(v is None for v in openblas_cores().values()) or platform.machine() != "x86_64":
        pytest.skip("no bundled OpenBLAS, or not a CPU with Sandybridge kernels: nothing to pick")
    forced = cores_in_child({"OPENBLAS_CORETYPE": "SANDYBRIDGE"})
    bundled = [k for k, v in openblas_cores().items() if v is not None]
    assert all(forced[k].lower() == "sandybridge" for k in bundled)
    assert cores_in_child({}) == openblas_cores()
