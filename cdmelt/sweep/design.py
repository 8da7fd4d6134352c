"""Sweep files: the scene, its design of cases and the queue settings, read into a :class:`Sweep`.

A sweep file (TOML) names a scene (path relative to the sweep file) and exactly one design:

- ``[[set]]`` tables, each ``label`` and ``overrides = ["key.path=value", ...]`` (an explicit list);
- ``[grid]``: scene keys with a list of values each; the cases are the product of the lists;
- ``[sample]``: ``method = "lhs"`` (Latin hypercube) or ``"sobol"`` (scrambled Sobol'), ``n`` cases,
  ``seed``, and ``[sample.ranges]``: scene keys with ``[low, high]`` (uniform) or ``[low, high, "log"]``
  (uniform in the logarithm); two integer bounds give integer values.

Keys are ``--set`` paths (``gasifier.f_h``, ``contacts.0.spring_N_m``); a key ending in an array index
(``geometry.size_m.0``) replaces that element of the scene's array. Optional: ``fixed = [...]``
(overrides applied to every case before the design's), ``runner`` (:data:`cdmelt.sweep.runner.RUNNERS`),
``model`` (as ``cdmelt run --model``) and a ``[cluster]`` table (:mod:`cdmelt.sweep.cluster`).
Every case's scene is built through :func:`toolkit.scene.load_scene` before anything runs, so a bad key
or value is refused with the loader's one-line error.

Example::

    scene = "../gasifier.toml"
    runner = "gasifier_steady"
    [sample]
    method = "lhs"
    n = 256
    seed = 1
    [sample.ranges]
    "gasifier.f_h" = [0.1, 0.5]
    "gasifier.liquid_slag_viscosity_Pa_s" = [2.5, 100.0, "log"]
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import apply_overrides, load_scene, parse_override

TOP_KEYS = ("scene", "runner", "model", "fixed", "set", "grid", "sample", "cluster")
SAMPLE_KEYS = ("method", "n", "seed", "ranges")
SAMPLE_METHODS = ("lhs", "sobol")
MODELS = ("lumped", "resolved", "bed1d", "full")
_LABEL_OK = re.compile(r"[^A-Za-z0-9._=+-]+")


@dataclass(frozen=True)
class Case:
    """One run of a sweep: its folder name, its overrides (``key.path=value``, after ``fixed``) and the
    value of each design key (for the table)."""

    label: str
    overrides: tuple[str, ...]
    values: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file: the scene path (absolute), runner, model, design kind, cases, cluster table."""

    path: Path
    scene_path: Path
    runner: str
    model: str | None
    design: str
    cases: tuple[Case, ...]
    cluster: dict
    keys: tuple[str, ...]


def _flatten(table: dict, prefix: str = "") -> dict:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``: dotted keys written bare in TOML become nested tables."""
    out = {}
    for k, v in table.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            out.update(_flatten(v, key))
        else:
            out[key] = v
    return out


def _format_value(v) -> str:
    """A value as TOML text that :func:`toolkit.scene.parse_override` reads back to the same value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_format_value(x) for x in v) + "]"
    raise ConfigError(f"sweep: value {v!r} cannot be written as a scene override")


def _lookup(data: dict, parts: list[str], key: str):
    node = data
    for p in parts:
        if isinstance(node, list):
            if not p.isdigit() or int(p) >= len(node):
                raise ConfigError(f"sweep: key {key!r}: {p!r} is not an index of a {len(node)}-element array")
            node = node[int(p)]
        elif isinstance(node, dict) and p in node:
            node = node[p]
        else:
            return None
    return node


def overrides_for(values: dict, scene_data: dict) -> tuple[str, ...]:
    """``key.path=value`` overrides setting ``values``; keys ending in an index of an array of the scene
    (``geometry.size_m.0``) are gathered into one override of the whole array."""
    arrays: dict[str, list] = {}
    out = []
    for key, v in values.items():
        parts = key.split(".")
        if parts[-1].isdigit():
            parent = ".".join(parts[:-1])
            current = arrays.get(parent)
            if current is None:
                current = _lookup(scene_data, parts[:-1], key)
                if not isinstance(current, list) or any(isinstance(x, dict) for x in current):
                    out.append(f"{key}={_format_value(v)}")      # not a plain array: the loader says why
                    continue
                current = arrays[parent] = list(current)
            idx = int(parts[-1])
            if idx >= len(current):
                raise ConfigError(f"sweep: key {key!r}: index {idx} is out of range ({len(current)} elements)")
            current[idx] = v
        else:
            out.append(f"{key}={_format_value(v)}")
    out += [f"{k}={_format_value(v)}" for k, v in arrays.items()]
    return tuple(out)


def _label(text: str) -> str:
    return _LABEL_OK.sub("_", text).strip("_") or "case"


def _explicit(sets, scene_data) -> list[Case]:
    if not isinstance(sets, list) or not sets:
        raise ConfigError("sweep: [[set]] has no cases; give at least one [[set]] with label and overrides")
    cases = []
    for i, s in enumerate(sets):
        if not isinstance(s, dict):
            raise ConfigError(f"sweep: set[{i}] must be a table with label and overrides")
        unknown = [k for k in s if k not in ("label", "overrides")]
        if unknown:
            raise ConfigError(f"sweep: unknown key {unknown[0]!r} in set[{i}]; allowed: label, overrides")
        ov = s.get("overrides", [])
        if not isinstance(ov, list) or not all(isinstance(o, str) for o in ov):
            raise ConfigError(f"sweep: set[{i}].overrides must be a list of 'key.path=value' strings")
        values = {}
        for o in ov:
            parts, v = parse_override(o)
            values[".".join(parts)] = v
        cases.append(Case(_label(str(s.get("label", f"set{i:03d}"))), _element_overrides(ov, scene_data), values))
    return cases


def _plain_array(scene_data: dict, parts: list[str], key: str) -> list | None:
    """The scene's array at ``parts`` if it is a plain one (no tables), else None."""
    try:
        node = _lookup(scene_data, parts, key)
    except ConfigError:
        return None
    return node if isinstance(node, list) and not any(isinstance(x, dict) for x in node) else None


def _element_overrides(overrides: list[str], scene_data: dict) -> tuple[str, ...]:
    """``overrides`` as given, but those of one element of a plain array of the scene (``geometry.size_m.0=0.8``)
    gathered into one override of the whole array (the other elements the scene's) where the first of them
    stands: the scene loader sets fields of tables, not elements of arrays."""
    items: list = []                    # an override as given, or the key of a gathered array
    arrays: dict[str, list] = {}
    for o in overrides:
        parts, v = parse_override(o)
        parent = ".".join(parts[:-1])
        if parts[-1].isdigit() and parent not in arrays:
            current = _plain_array(scene_data, parts[:-1], o)
            if current is not None:
                arrays[parent] = list(current)
                items.append(("array", parent))
        if parts[-1].isdigit() and parent in arrays:
            idx = int(parts[-1])
            if idx >= len(arrays[parent]):
                raise ConfigError(f"sweep: override {o!r}: index {idx} is out of range ({len(arrays[parent])} "
                                  "elements)")
            arrays[parent][idx] = v
        else:
            items.append(("as given", o))
    return tuple(f"{x}={_format_value(arrays[x])}" if kind == "array" else x for kind, x in items)


def _grid(grid: dict, scene_data) -> list[Case]:
    axes = _flatten(grid)
    if not axes:
        raise ConfigError("sweep: [grid] has no keys; give scene keys with a list of values each")
    for k, vals in axes.items():
        if not isinstance(vals, list) or not vals:
            raise ConfigError(f"sweep: grid key {k!r} = {vals!r} must be a non-empty list of values")
    keys = list(axes)
    cases = []
    for combo in itertools.product(*(axes[k] for k in keys)):
        values = dict(zip(keys, combo))
        label = _label(",".join(f"{k.split('.')[-1] if not k.split('.')[-1].isdigit() else k}={_format_value(v)}"
                                for k, v in values.items()))
        cases.append(Case(label, overrides_for(values, scene_data), values))
    return cases


def _range(key, spec):
    ok = isinstance(spec, list) and len(spec) in (2, 3) and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) for x in spec[:2])
    if not ok or (len(spec) == 3 and spec[2] not in ("log", "linear")):
        raise ConfigError(f"sweep: range {key!r} = {spec!r} must be [low, high] or [low, high, \"log\"]")
    low, high = spec[0], spec[1]
    if not (math.isfinite(low) and math.isfinite(high)) or low > high:
        raise ConfigError(f"sweep: range {key!r} has low = {low} > high = {high}; give low <= high")
    log = len(spec) == 3 and spec[2] == "log"
    if log and low <= 0:
        raise ConfigError(f"sweep: range {key!r} is logarithmic and needs low > 0, got {low}")
    return low, high, log, isinstance(low, int) and isinstance(high, int)


def unit_sample(method: str, n: int, d: int, seed: int) -> np.ndarray:
    """``n`` points in the unit cube of dimension ``d``: scipy.stats.qmc Latin hypercube or scrambled
    Sobol' (``n`` a power of 2 keeps Sobol' balanced; other ``n`` take its first ``n`` points)."""
    from scipy.stats import qmc

    if method == "lhs":
        return qmc.LatinHypercube(d=d, rng=seed).random(n)
    engine = qmc.Sobol(d=d, scramble=True, rng=seed)
    m = math.ceil(math.log2(max(n, 1)))
    return engine.random_base2(m)[:n]


def _sample(sample: dict, scene_data) -> list[Case]:
    unknown = [k for k in sample if k not in SAMPLE_KEYS]
    if unknown:
        raise ConfigError(f"sweep: unknown key {unknown[0]!r} in [sample]; allowed: {', '.join(SAMPLE_KEYS)}")
    method = sample.get("method", "lhs")
    if method not in SAMPLE_METHODS:
        raise ConfigError(f"sweep: sample.method = {method!r}; allowed: {', '.join(SAMPLE_METHODS)}")
    n = sample.get("n")
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ConfigError(f"sweep: sample.n = {n!r} must be an integer >= 1")
    seed = sample.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f"sweep: sample.seed = {seed!r} must be an integer >= 0")
    ranges = {k: _range(k, v) for k, v in _flatten(sample.get("ranges", {})).items()}
    if not ranges:
        raise ConfigError("sweep: [sample.ranges] is empty; give scene keys with [low, high]")
    u = unit_sample(method, n, len(ranges), seed)
    cases = []
    width = len(str(n - 1))
    for i in range(n):
        values = {}
        for j, (key, (low, high, log, integer)) in enumerate(ranges.items()):
            if log:
                v = math.exp(math.log(low) + u[i, j] * (math.log(high) - math.log(low)))
            else:
                v = low + u[i, j] * (high - low)
            values[key] = min(math.floor(v), high) if integer else float(v)
        cases.append(Case(f"s{i:0{width}d}", overrides_for(values, scene_data), values))
    return cases


def _read_toml(path: Path, cannot: str) -> dict:
    """The TOML file ``path``; an unreadable or invalid one is refused in one line starting with ``cannot``."""
    try:
        return tomllib.loads(path.read_text())
    except OSError as exc:
        raise ConfigError(f"{cannot} {str(path)!r}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None


def load_sweep(path: str | Path, check_scenes: bool = True) -> Sweep:
    """Read and check a sweep file; with ``check_scenes`` every case's scene is built (one-line errors)."""
    from .runner import RUNNERS

    path = Path(path).resolve()
    data = _read_toml(path, "cannot read sweep file")
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise ConfigError(f"sweep: unknown key {unknown[0]!r} in {path.name}; allowed: {', '.join(TOP_KEYS)}")
    if not isinstance(data.get("scene"), str):
        raise ConfigError(f"sweep: {path.name} needs scene = \"path/to/scene.toml\" (relative to the sweep file)")
    scene_path = (path.parent / data["scene"]).resolve()
    runner = data.get("runner", "run")
    if runner not in RUNNERS:
        raise ConfigError(f"sweep: runner = {runner!r}; allowed: {', '.join(RUNNERS)}")
    model = data.get("model")
    if model is not None and model not in MODELS:
        raise ConfigError(f"sweep: model = {model!r}; allowed: {', '.join(MODELS)}")
    fixed = data.get("fixed", [])
    if not isinstance(fixed, list) or not all(isinstance(o, str) for o in fixed):
        raise ConfigError("sweep: fixed must be a list of 'key.path=value' strings")
    designs = [k for k in ("set", "grid", "sample") if k in data]
    if len(designs) != 1:
        raise ConfigError(f"sweep: {path.name} must give exactly one design ([[set]], [grid] or [sample]); "
                          f"found {len(designs)}" + (f": {', '.join(designs)}" if designs else ""))
    design = designs[0]
    scene_data = _read_toml(scene_path, "sweep: cannot read scene")
    base = apply_overrides(copy.deepcopy(scene_data), fixed)
    make = {"set": _explicit, "grid": _grid, "sample": _sample}[design]
    cases = make(data[design], base)
    if not cases:
        raise ConfigError(f"sweep: the {design} design of {path.name} has no cases")
    fixed_values = {}
    for o in fixed:
        parts, v = parse_override(o)
        fixed_values[".".join(parts)] = v
    cases = [Case(c.label, tuple(fixed) + c.overrides, {**fixed_values, **c.values}) for c in cases]
    labels = [c.label for c in cases]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise ConfigError(f"sweep: case label {dup[0]!r} is given more than once; labels name the case folders")
    cluster = data.get("cluster", {})
    if not isinstance(cluster, dict):
        raise ConfigError("sweep: [cluster] must be a table of queue settings")
    keys = tuple(dict.fromkeys(k for c in cases for k in c.values))
    sweep = Sweep(path, scene_path, runner, model, design, tuple(cases), cluster, keys)
    if check_scenes:
        for c in sweep.cases:
            try:
                load_scene(scene_path, c.overrides)
            except ConfigError as exc:
                raise ConfigError(f"sweep case {c.label!r}: {exc}") from None
    return sweep


def case_hash(sweep: Sweep, case: Case) -> str:
    """SHA-256 of what decides a case's result: the scene as built with the case's overrides (its every
    resolved value, not the file's text), the runner and the model."""
    import dataclasses

    scene = load_scene(sweep.scene_path, case.overrides)
    content = dataclasses.asdict(dataclasses.replace(scene, path="", warnings=()))
    text = json.dumps({"scene": content, "runner": sweep.runner, "model": sweep.model}, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()
