"""Documentation that cannot go stale: the docstring examples of cdmelt/ run, the scene reference is current."""

import doctest
import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import cdmelt
from cdmelt.docs import scene_keys, scene_reference, write_scene_reference
from cdmelt.toolkit.scene import Scene
from cdmelt.toolkit.schema import describe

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


REPO = Path(__file__).resolve().parents[1]
SCENE_REFERENCE = REPO / "docs" / "scene_reference.md"


def test_committed_scene_reference_is_current():
    assert SCENE_REFERENCE.read_text(encoding="utf-8") == scene_reference(), (
        "docs/scene_reference.md is out of date: run `python -m cdmelt.docs`")


def test_scene_reference_covers_every_key_of_the_schema():
    text = SCENE_REFERENCE.read_text(encoding="utf-8")
    schema_keys = [row[0] for row in describe(Scene)]  # the schema's own walk, not the generator's
    assert len(schema_keys) > 90
    missing = [k for k in schema_keys if f"| `{k}` |" not in text]
    assert not missing, f"keys missing from docs/scene_reference.md: {missing}"
    assert [k.key for k in scene_keys()] == schema_keys


def test_scene_reference_rows_carry_unit_default_and_range():
    rows = {k.key: k for k in scene_keys()}
    assert (rows["fluid.T_K"].unit, rows["fluid.T_K"].default, rows["fluid.T_K"].allowed) == (
        "K", "**required**", "[200.0, 3000.0]")
    assert rows["numerics.t_end_s"].allowed == "(0.0, inf]"
    assert rows["gasifier.wall_htc_W_m2K"].unit == "W/(m2 K)"
    assert rows["physics.nusselt"].default == '"ranz_marshall"' and '"wakao_kaguei"' in rows["physics.nusselt"].allowed


def test_scene_reference_writer(tmp_path):
    out = write_scene_reference(tmp_path / "ref.md")
    assert out.read_text(encoding="utf-8") == scene_reference()


DOC_PAGES = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]


@pytest.mark.parametrize("page", DOC_PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_doc_links_resolve_inside_the_repository(page):
    text = page.read_text(encoding="utf-8")
    for target in re.findall(r"\]\(([^)#\s]+)\)", text):
        if "://" in target:
            continue
        assert (page.parent / target).exists(), f"{page.name} links to {target}, which does not exist"
    for outside in ("/work/", "shared/seed", "../shared", "DESIGN.md"):
        assert outside not in text, f"{page.name} cites {outside!r}, a path outside the repository"


def test_the_data_cite_no_path_outside_the_repository():
    for f in sorted((REPO / "data").iterdir()):
        if f.suffix in (".csv", ".md", ".yaml"):
            text = f.read_text(encoding="utf-8")
            for outside in ("/work/", "shared/seed", "../shared", "DESIGN.md"):
                assert outside not in text, f"data/{f.name} cites {outside!r}, a path outside the repository"


def test_every_model_has_a_theory_page_with_its_assumptions():
    for name in ("single_particle", "bed1d", "gasifier1d", "fullmodel", "fullmodel_gasifier"):
        text = (REPO / "docs" / "theory" / f"{name}.md").read_text(encoding="utf-8")
        assert "## Assumptions" in text and "Eq. " in text, name
