"""The validation report: every quick case run and checked, written as HTML and CSV.

Each model is checked against analytic solutions, the thesis's stated results and the other models;
open OUT/index.html in a browser, or read OUT/results.csv (one row per check) with pandas.

    python examples/validation_report.py [OUT]
"""

import sys
from pathlib import Path

import pandas as pd

import cdmelt


def main(out: str = "report") -> bool:
    out = Path(out)
    report = cdmelt.validate("quick", out)
    print(report.summary_line())

    checks = pd.read_csv(out / "results.csv")  # one row per check; passed is empty for reported figures
    outcome = checks["passed"].map({True: "passed", False: "failed"}).fillna("reported")
    print(checks.assign(outcome=outcome).groupby(["case", "outcome"]).size().unstack(fill_value=0).to_string())
    return report.all_passed


if __name__ == "__main__":  # needed: the suite runs its cases in worker processes that import this file
    sys.exit(0 if main(*sys.argv[1:2]) else 1)
