"""Property-based fuzzing of the case scenes: every mutated scene is refused in one line naming the key
(exit code 2) or runs to finite results within physical bounds; never a traceback.

Each example takes a case scene, shortens its run (so that one example takes milliseconds to a second),
and mutates one key: its type, sign or magnitude, NaN or infinity, an element of a nested array or
table, an unknown key, or the file's encoding. The scene is written as TOML and given to ``cdmelt run``
in this process (an exception escaping ``main`` is a traceback). The default run tries a bounded number
of examples on the fast reduced scenes; the slow one tries many more on every case scene it can run.
"""

import contextlib
import io
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cdmelt.cli import main

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
#: Reduced scenes, shortened: (file, overrides of the base, model).
FAST = {
    "single_ice_sphere": ({"numerics": {"t_end_s": 30.0, "dt_s": 0.01}}, "lumped"),
    "wax_parcel": ({"numerics": {"t_end_s": 60.0, "dt_s": 0.01}}, "lumped"),
    "wax_three_particles": ({"numerics": {"t_end_s": 60.0, "dt_s": 0.01}}, "lumped"),
    "single_ice_sphere@resolved": ({"numerics": {"t_end_s": 20.0, "dt_s": 0.01}}, "resolved"),
}
SLOW_EXTRA = {
    "wax_bed": ({"numerics": {"t_end_s": 30.0, "bed_cells": 12, "output_interval_s": 5.0}}, "bed1d"),
    "ice_bed_floating@bed1d": ({"numerics": {"t_end_s": 10.0, "bed_cells": 12}}, "bed1d"),
}
#: Every case scene, for ``cdmelt plan`` (the full model's and the gasifier's runs take minutes).
PLAN_ONLY = {f.stem: ({}, None) for f in sorted(CASES.glob("*.toml"))}
#: Most steps an example may take to be run (larger runs are only loaded and planned).
MAX_STEPS = 200_000


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(base.get(k, {}), v) if isinstance(v, dict) else v
    return out


def base_scene(name: str) -> dict:
    file = name.split("@")[0]
    over = {**PLAN_ONLY, **FAST, **SLOW_EXTRA}[name][0]
    return _merge(tomllib.loads((CASES / f"{file}.toml").read_text()), over)


# --------------------------------------------------------------------------- a small TOML writer


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(data: dict) -> str:
    """TOML of a parsed scene: top-level tables, arrays of tables, inline values."""
    lines = []
    for key, value in data.items():
        if isinstance(value, dict):
            lines.append(f"[{key}]")
            lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()]
        elif isinstance(value, list) and value and all(isinstance(x, dict) for x in value):
            for item in value:
                lines.append(f"[[{key}]]")
                lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in item.items()]
        else:
            lines.insert(0, f"{json.dumps(key)} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- mutations


def leaves(tree, path=()):
    """Paths of every value (tables and arrays included, and each of their elements)."""
    out = []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out.append((*path, k))
            out += leaves(v, (*path, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out.append((*path, i))
            out += leaves(v, (*path, i))
    return out


def get(tree, path):
    for p in path:
        tree = tree[p]
    return tree


def put(tree, path, value):
    get(tree, path[:-1])[path[-1]] = value


def _new_value(draw, old):
    kind = draw(st.sampled_from(["string", "bool", "list", "table", "negate", "zero", "huge", "tiny", "nan", "scale", "scale",
                                 "inf", "-inf", "integer", "scale"]))
    number = isinstance(old, (int, float)) and not isinstance(old, bool)
    if kind == "string":
        return kind, draw(st.sampled_from(["abc", "", "1e3", "ä"]))
    if kind == "bool":
        return kind, draw(st.booleans())
    if kind == "list":
        return kind, [old] if not isinstance(old, list) else old + old
    if kind == "table":
        return kind, {"x": 1.0}
    if kind == "integer":
        return kind, draw(st.integers(-10**6, 10**6))
    if not number:
        return "float", draw(st.floats(allow_nan=True, allow_infinity=True, width=64))
    old = float(old)
    return kind, {"negate": -old, "zero": 0.0, "huge": old * 1e12 if old else 1e12,
                  "tiny": old * 1e-12, "nan": math.nan, "inf": math.inf, "-inf": -math.inf,
                  "scale": old * draw(st.floats(0.01, 100.0))}[kind]


@st.composite
def mutated_scene(draw, names):
    """(scene name, mutated dict or raw bytes, mutation kind, key path)."""
    name = draw(st.sampled_from(sorted(names)))
    data = base_scene(name)
    what = draw(st.sampled_from(["value", "value", "value", "unknown_key", "encoding"]))
    if what == "encoding":
        text = to_toml(data).replace('description = "', 'description = "é ', 1)
        enc = draw(st.sampled_from(["latin-1", "utf-16", "nul", "truncate"]))
        raw = {"latin-1": lambda: text.encode("latin-1", "replace") + "# é\n".encode("latin-1"),
               "utf-16": lambda: text.encode("utf-16"),
               "nul": lambda: text.encode() + b"\x00",
               "truncate": lambda: text.encode()[: draw(st.integers(1, len(text) - 1))]}[enc]()
        return name, raw, f"encoding:{enc}", ()
    if what == "unknown_key":
        tables = [p for p in leaves(data) if isinstance(get(data, p), dict)] + [()]
        path = draw(st.sampled_from(tables))
        get(data, path)["bogus_key"] = 1.0
        return name, data, "unknown_key", (*path, "bogus_key")
    path = draw(st.sampled_from(leaves(data)))
    kind, value = _new_value(draw, get(data, path))
    put(data, path, value)
    return name, data, kind, path


# --------------------------------------------------------------------------- the property


def _names_key(line: str, path: tuple) -> bool:
    """The message names the key: its own name, or the table or array element it sits in."""
    named = [str(p) for p in path if isinstance(p, str)]
    if path and isinstance(path[-1], int):
        named.append(f"[{path[-1]}]")
    text = line.replace("'", "")
    return any(n in text for n in named)


def _steps(data) -> float:
    try:
        n = data["numerics"]
        return float(n["t_end_s"]) / float(n.get("dt_s", 0.01)) + float(n["t_end_s"]) / float(
            n.get("output_interval_s", 1.0))
    except (TypeError, ValueError, KeyError, ZeroDivisionError, AttributeError):
        return 0.0


def check_example(tmp: Path, name: str, data, kind: str, path: tuple) -> str:
    """Run one example through ``cdmelt run``; returns 'refused' or 'finite', asserts the contract."""
    model = {**FAST, **SLOW_EXTRA}[name][1]
    scene = tmp / "scene.toml"
    scene.write_bytes(data if isinstance(data, bytes) else to_toml(data).encode())
    if not isinstance(data, bytes):
        steps = _steps(data)
        assume(not math.isfinite(steps) or steps <= MAX_STEPS or steps != steps)
    out = tmp / "out"
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = main(["--quiet", "run", str(scene), "--model", model, "--out", str(out)])   # a traceback raises here
    text = err.getvalue()
    assert "Traceback" not in text
    if rc == 2:
        lines = text.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("cdmelt: error:"), text
        if kind == "encoding:truncate":
            pass   # the cut may leave valid TOML with another value or a missing key: any one-line refusal
        elif kind.startswith("encoding"):
            assert any(w in lines[0] for w in ("UTF-8", "text file", "TOML")), lines[0]
        else:
            assert _names_key(lines[0], path), (path, lines[0])
        return "refused"
    assert rc == 0, text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["has_non_finite"] is False, summary["non_finite_keys"]
    ts = pd.read_csv(out / "timeseries.csv")
    values = ts.to_numpy(dtype=float)
    assert np.isfinite(values).all(), [c for c in ts if not np.isfinite(ts[c]).all()]
    temps = [c for c in ts if c.endswith("T_K") or c.endswith("T_surface_K") or c.endswith("T_center_K")]
    for c in temps:
        assert (ts[c] > 0.0).all() and (ts[c] < 5000.0).all(), c
    for c in (c for c in ts if c.endswith("mass_kg")):
        assert (ts[c] >= -1e-12).all(), c
    return "finite"


def check_plan(tmp: Path, name: str, data, kind: str, path: tuple) -> str:
    """``cdmelt plan`` of one example: exit 0, or 2 with one line naming the key; never a traceback."""
    scene = tmp / "scene.toml"
    scene.write_bytes(data if isinstance(data, bytes) else to_toml(data).encode())
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = main(["--quiet", "plan", str(scene)])
    text = err.getvalue()
    assert "Traceback" not in text
    assert rc in (0, 2), text
    if rc == 2:
        lines = text.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("cdmelt: error:"), text
        if not kind.startswith("encoding"):
            assert _names_key(lines[0], path), (path, lines[0])
        return "refused"
    return "planned"


FUZZ = settings(max_examples=50, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                       HealthCheck.filter_too_much])


@FUZZ
@given(example=mutated_scene(FAST))
def test_fuzzed_reduced_scenes_are_refused_by_key_or_run_finite(tmp_path_factory, example):
    check_example(tmp_path_factory.mktemp("fz"), *example)


@pytest.mark.slow
@settings(max_examples=1000, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.filter_too_much])
@given(example=mutated_scene({**FAST, **SLOW_EXTRA}))
def test_fuzzed_scenes_long(tmp_path_factory, example):
    check_example(tmp_path_factory.mktemp("fz"), *example)


@FUZZ
@given(example=mutated_scene(PLAN_ONLY))
def test_fuzzed_case_scenes_plan_or_refuse_by_key(tmp_path_factory, example):
    check_plan(tmp_path_factory.mktemp("fz"), *example)
