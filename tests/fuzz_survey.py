"""Tally the scene fuzz without stopping at the first failure: refused, finite, skipped, failed per scene.

Usage: ``PYTHONPATH=. python tests/fuzz_survey.py N SCENE[,SCENE...] [plan]`` with scene names of
``tests/test_fuzz_scenes.py`` (FAST, SLOW_EXTRA, or with ``plan`` any case scene); prints the counts
and the first failures with their messages.
"""

import collections
import sys
import tempfile
import traceback
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis.errors import UnsatisfiedAssumption

sys.path.insert(0, str(Path(__file__).resolve().parent))
import test_fuzz_scenes as fuzz  # noqa: E402


def main(argv):
    n, names, plan = int(argv[0]), argv[1].split(","), len(argv) > 2 and argv[2] == "plan"
    stats, by_kind, fails = collections.Counter(), collections.Counter(), []
    check = fuzz.check_plan if plan else fuzz.check_example

    @settings(max_examples=n, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(example=fuzz.mutated_scene(dict.fromkeys(names)))
    def survey(example):
        name, data, kind, path = example
        with tempfile.TemporaryDirectory() as d:
            try:
                outcome = check(Path(d), name, data, kind, path)
            except UnsatisfiedAssumption:
                outcome = "skipped: too many steps"
            except BaseException as exc:  # noqa: BLE001 - a survey records every failure
                outcome = "FAIL"
                fails.append((name, kind, path, repr(exc)[:300], traceback.format_exc()[-600:]))
            stats[(name, outcome)] += 1
            by_kind[(kind.split(":")[0] if kind.startswith("encoding") else kind, outcome)] += 1

    survey()
    for key, count in sorted(stats.items()):
        print(key, count)
    for key, count in sorted(by_kind.items()):
        print("kind", key, count)
    print(sum(stats.values()), "examples,", len(fails), "failures")
    for f in fails[:40]:
        print(f[:4])


if __name__ == "__main__":
    main(sys.argv[1:])
