"""Which OpenBLAS kernels this process runs: the CPU core type that numpy's and scipy's OpenBLAS picked.

OpenBLAS built with DYNAMIC_ARCH (the wheels numpy and scipy ship) chooses its kernels for the CPU at load
time, or the core named in the environment variable ``OPENBLAS_CORETYPE``. Kernels of different cores
round differently, so a run that goes through LAPACK (the fluid's banded and sparse LU) repeats bit for bit
only where the same kernels run; the contacts of a DEM bed amplify the round-off into visibly different
histories (docs/notes/reproducibility.md).

Example::

    >>> from cdmelt.toolkit.blas import openblas_cores
    >>> openblas_cores()          # doctest: +SKIP
    {'numpy': 'Haswell', 'scipy': 'Haswell'}
"""
from __future__ import annotations

import ctypes
import glob
import importlib
import os

#: the core-name functions of the OpenBLAS builds numpy and scipy ship (64-bit and 32-bit integer builds)
CORENAME_SYMBOLS = ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename64_",
                    "openblas_get_corename")


def _corename(package: str) -> str | None:
    """The core name of the OpenBLAS library bundled with ``package`` (``<package>.libs`` beside it), or None
    where there is none or it does not say."""
    try:
        root = os.path.dirname(importlib.import_module(package).__file__)
    except ImportError:
        return None
    for path in sorted(glob.glob(os.path.join(root, "..", f"{package}.libs", "*openblas*"))):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for symbol in CORENAME_SYMBOLS:
            fn = getattr(lib, symbol, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                name = fn()
                return name.decode() if name else None
    return None


def openblas_cores() -> dict[str, str | None]:
    """{'numpy': core, 'scipy': core}: the OpenBLAS core type each package's bundled library runs (None where
    it bundles none, e.g. a build against a system BLAS)."""
    return {"numpy": _corename("numpy"), "scipy": _corename("scipy")}
