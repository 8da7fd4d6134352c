"""The validation suite: the quick suite passes, its report is complete, and a broken model fails it."""

import csv
import os
import re
from pathlib import Path

import pytest

from cdmelt.validation import cases_particle, registry
from cdmelt.validation.charts import pareto_front
from cdmelt.validation.suite import run_suite


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    """Run the quick suite once; CI keeps it in CDMELT_REPORT_DIR so a failure can be read."""
    out = Path(os.environ.get("CDMELT_REPORT_DIR") or tmp_path_factory.mktemp("report"))
    return run_suite("quick", out, jobs=2)


def test_quick_suite_completes_and_every_check_passes(quick_report):
    crashed = [r.name for r in quick_report.results if r.error]
    assert not crashed, f"cases crashed: {crashed}"
    failed = [(r.name, c.quantity) for r in quick_report.results for c in r.checks if c.passed is False]
    assert not failed, f"failed checks: {failed}"
    names = {r.name for r in quick_report.results}
    assert {"particle_analytic", "single_ice_sphere", "wax_particle", "coarse_graining_reduced",
            "contact_law"} <= names


def test_results_csv_has_the_contract_columns(quick_report):
    with open(quick_report.out_dir / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert rows and list(rows[0]) == ["case", "quantity", "model", "value", "reference", "tolerance", "passed",
                                      "source"]
    assert all(r["source"] for r in rows), "every row names the source of its reference"


def test_every_image_the_page_references_exists(quick_report):
    page = (quick_report.out_dir / "index.html").read_text()
    images = re.findall(r'<img src="([^"]+)"', page)
    assert len(images) >= 6
    for src in images:
        assert (quick_report.out_dir / src).is_file(), src
    assert "Figure 5.2" in page                       # the figures without data are listed
    assert "Physics switched on by" in page           # the plan of each scene is shown
    assert (quick_report.out_dir / "conservation.png").is_file()


def test_a_broken_nusselt_law_makes_the_suite_fail(tmp_path, monkeypatch):
    """Nu raised by 20 % in every particle case: the analytic melt-time checks must fail."""
    real = cases_particle.case_scene

    def broken(name, overrides=()):
        return real(name, [*overrides, "physics.nusselt_factor=1.2"])

    monkeypatch.setattr(cases_particle, "case_scene", broken)
    monkeypatch.setattr(registry, "CASE_MODULES", ("cdmelt.validation.cases_particle",))
    only = {k: v for k, v in registry.REGISTRY.items() if k == "particle_analytic"}
    monkeypatch.setattr(registry, "REGISTRY", only)
    rep = run_suite("quick", tmp_path, jobs=1)
    assert not rep.all_passed
    failed = [c.quantity for r in rep.results for c in r.checks if c.passed is False]
    assert any("Ranz-Marshall" in q for q in failed)


def test_pareto_front():
    pts = [(1.0, 0.1), (2.0, 0.05), (3.0, 0.2), (0.5, 0.5), (2.5, 0.05)]
    assert pareto_front(pts) == [3, 0, 1]
