"""What each lifted assumption changes in two small full-model runs, each switch on and off (same mesh): the
runs of the validation case full_lifted_switches (`cdmelt.validation.cases_full_lifted`, its sweeps and
scenes), run into a temporary folder and written as a table.

Writes benchmarks/results/fullmodel_lifted_switches.md. Usage:
    python benchmarks/fullmodel_lifted_switches.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from cdmelt.validation.cases_full_lifted import markdown_table, switch_runs

ROOT = Path(__file__).resolve().parents[1]


def main():
    with tempfile.TemporaryDirectory() as tmp:
        runs = switch_runs(tmp)
    lines = ["# Lifted assumptions in small full-model runs, each switch on and off", "",
             "`python benchmarks/fullmodel_lifted_switches.py`: the runs of the validation case "
             "`full_lifted_switches` (validation/cases_full_lifted.py, its docstring: the cases).", ""]
    lines += markdown_table([r for r, _ in runs])
    out = ROOT / "benchmarks" / "results" / "fullmodel_lifted_switches.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
