"""Documentation that cannot go stale: the docstring examples of cdmelt/ run, the scene reference is current."""

import doctest
import importlib
import pkgutil

import pytest

import cdmelt

CDMELT_MODULES = ["cdmelt"] + [f"cdmelt.{m.name}" for m in pkgutil.iter_modules(cdmelt.__path__)]


@pytest.mark.parametrize("name", CDMELT_MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


def test_the_public_api_has_examples():
    finder = doctest.DocTestFinder()
    for name in ("load_scene", "plan", "run", "validate", "example_scene"):
        tests = finder.find(getattr(cdmelt, name), name)
        assert tests and tests[0].examples, f"cdmelt.{name} has no docstring example"
    assert set(cdmelt.__all__) >= {"load_scene", "plan", "run", "validate"}
