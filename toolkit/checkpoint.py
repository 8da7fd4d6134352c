"""Checkpoints a run continues from: the scene they belong to, a content hash, what a restart may change.

A checkpoint carries the scene's canonical form (every key with its value, defaults
filled in: :func:`canonical_scene`) and the SHA-256 of its physics part
(:func:`physics_hash`: every key except those in :data:`RESTART_MAY_CHANGE`).
:func:`check_restart` compares the checkpoint's scene with the scene of the restart:
a changed physics key is refused naming the key, its old and its new value; the
keys that may change are reported one line each. A shorter end time is refused.

The reduced models' checkpoint is JSON (:func:`write_json`, :func:`read_json`): a
header with the format and the SHA-256 of the payload's canonical JSON, checked
before anything is used; floats that must round-trip bit for bit are stored as
``float.hex`` strings (:func:`pack_floats`, :func:`unpack_floats`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import zipfile
from pathlib import Path

import numpy as np

from .errors import CdmeltError, ConfigError
from .outdir import atomic_write_text, atomic_writer

#: Scene keys a restart may change, and why each is safe.
RESTART_MAY_CHANGE = {
    "numerics.t_end_s": "a longer end time continues the run (a shorter one is refused)",
    "numerics.output_interval_s": "only the rows written from the restart on",
    "outputs.fields": "only which files are written",
    "outputs.checkpoint_interval_s": "only when checkpoints are written",
    "scene.description": "text only",
    "scene.source": "text only",
}


class CheckpointError(CdmeltError):
    """A checkpoint is missing, unreadable, corrupt or does not belong to this scene."""


def _plain(value):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if f.name not in ("warnings", "path")}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else repr(v)
    if isinstance(value, np.integer):
        return int(value)
    return value


def canonical_scene(scene) -> dict:
    """The scene as a plain, JSON-able mapping with every key (defaults included)."""
    return _plain(scene)


def flatten(tree, prefix: str = "") -> dict:
    """``{"fluid.T_K": 299.15, "solids[0].diameter_m": 0.036, ...}`` of a canonical scene."""
    out = {}
    if isinstance(tree, dict):
        for k, v in tree.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else k))
    elif isinstance(tree, list) and any(isinstance(v, (dict, list)) for v in tree):
        for i, v in enumerate(tree):
            out.update(flatten(v, f"{prefix}[{i}]"))
        out[f"{prefix}.length"] = len(tree)
    else:
        out[prefix] = tree
    return out


def physics_part(canonical: dict) -> dict:
    """The flattened keys that change the physics (all but :data:`RESTART_MAY_CHANGE`)."""
    return {k: v for k, v in flatten(canonical).items() if k not in RESTART_MAY_CHANGE}


def physics_hash(canonical: dict) -> str:
    """SHA-256 of the physics keys of a canonical scene."""
    text = json.dumps(physics_part(canonical), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def scene_record(scene) -> dict:
    """What a checkpoint stores of its scene: the canonical form and its physics hash."""
    canon = canonical_scene(scene)
    return {"scene": canon, "physics_sha256": physics_hash(canon)}


def check_restart(record: dict, scene, where, t_reached_s: float | None = None) -> list[str]:
    """Refuse a restart whose scene changes the physics; return one line per allowed change.

    Parameters
    ----------
    record : dict
        :func:`scene_record` as stored in the checkpoint.
    scene : toolkit.scene.Scene
        The scene of the restart.
    where : path
        The checkpoint (named in the messages).
    t_reached_s : float, optional
        Time the checkpoint has reached; an end time below the checkpoint's is refused.

    Raises
    ------
    CheckpointError
        Naming the first changed physics key with its old and new values.
    """
    if not isinstance(record, dict) or "scene" not in record:
        raise CheckpointError(f"--restart: {where} does not record its scene; start a fresh run without --restart")
    old, new = flatten(record["scene"]), flatten(canonical_scene(scene))
    for key in sorted(set(old) | set(new)):
        if key in RESTART_MAY_CHANGE:
            continue
        a, b = old.get(key, "<absent>"), new.get(key, "<absent>")
        if a != b:
            raise CheckpointError(
                f"--restart: {key} changed from {a!r} to {b!r} since the checkpoint {where}; a restart may change "
                f"only {', '.join(RESTART_MAY_CHANGE)} (and --threads); start a fresh run to change the physics")
    if physics_hash(record["scene"]) != record.get("physics_sha256"):
        raise CheckpointError(f"--restart: the scene recorded in {where} does not match its physics hash; "
                              "the checkpoint is corrupt, start a fresh run without --restart")
    notes = []
    t_old, t_new = old["numerics.t_end_s"], new["numerics.t_end_s"]
    if t_new < t_old:
        raise CheckpointError(
            f"--restart: numerics.t_end_s = {t_new!r} is shorter than the checkpoint's {t_old!r} ({where}); "
            "a restart only runs on to the same or a longer end time")
    if t_reached_s is not None and t_new < t_reached_s:
        raise CheckpointError(f"--restart: numerics.t_end_s = {t_new!r} is before the checkpoint's time "
                              f"{t_reached_s!r} s ({where})")
    for key, why in RESTART_MAY_CHANGE.items():
        if old.get(key) != new.get(key):
            notes.append(f"restart: {key} {old.get(key)!r} -> {new.get(key)!r} (allowed: {why})")
    return notes


# --------------------------------------------------------------------------- JSON checkpoint files


def pack_floats(values) -> list[str]:
    """Floats as ``float.hex`` strings (exact, NaN and inf included)."""
    return [float(v).hex() for v in np.asarray(values, dtype=float).ravel()]


def unpack_floats(values, where: str = "checkpoint") -> np.ndarray:
    """Inverse of :func:`pack_floats`."""
    try:
        return np.array([float.fromhex(v) for v in values], dtype=float)
    except (TypeError, ValueError):
        raise CheckpointError(f"{where}: a state value is not a packed float; the checkpoint is corrupt") from None


def _digest(payload) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def write_json(path, fmt: str, payload: dict) -> Path:
    """Write ``{"format", "sha256", "payload"}`` atomically; the hash covers the payload."""
    doc = {"format": fmt, "sha256": _digest(payload), "payload": payload}
    return atomic_write_text(path, json.dumps(doc, separators=(",", ":")) + "\n")


def read_json(path, fmt: str) -> dict:
    """The payload of a checkpoint written by :func:`write_json`, checked before use.

    Raises
    ------
    CheckpointError
        When the file is missing, not UTF-8 JSON, truncated, of another format, or its
        hash does not match its content; the message names the file and what to do.
    """
    path = Path(path)
    advice = "start a fresh run without --restart"
    if not path.is_file():
        raise CheckpointError(f"--restart: there is no checkpoint {str(path)!r} to continue from (no earlier run "
                              f"wrote one there); {advice}")
    try:
        doc = json.loads(path.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise CheckpointError(f"--restart: cannot read {str(path)!r}: {exc.strerror}") from None
    except (UnicodeDecodeError, ValueError):
        raise CheckpointError(f"--restart: {str(path)!r} is empty, truncated or not a checkpoint; {advice}") from None
    if not isinstance(doc, dict) or doc.get("format") != fmt or not isinstance(doc.get("payload"), dict):
        got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise CheckpointError(f"--restart: {str(path)!r} is not a {fmt} checkpoint (format {got!r}); {advice}")
    if doc.get("sha256") != _digest(doc["payload"]):
        raise CheckpointError(f"--restart: {str(path)!r} fails its content hash (corrupted); {advice}")
    return doc["payload"]


def array_digest(arrays: dict) -> str:
    """SHA-256 over named arrays (name, dtype, shape and bytes, in name order)."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_npz(path, arrays: dict, info: dict) -> Path:
    """Write named arrays and an ``info`` dict (JSON) to ``path`` atomically, with a content hash.

    The hash (:func:`array_digest`) covers every array and the info text; :func:`read_npz` checks it.
    """
    data = {**arrays, "info": np.array(json.dumps(info, sort_keys=True))}
    data["sha256"] = np.array(array_digest(data))
    path = Path(path)
    with atomic_writer(path, "wb") as fh:
        np.savez(fh, **data)
    return path


def read_npz(path, fmt: str) -> tuple[dict, dict]:
    """The arrays and the info dict of a checkpoint written by :func:`write_npz`, checked before use.

    Raises
    ------
    CheckpointError
        When the file is missing, unreadable, not an npz archive, of another format than ``fmt``,
        or its hash does not match its content; the message names the file and what to do.
    """
    path = Path(path)
    advice = "start a fresh run without --restart"
    if not path.is_file():
        raise CheckpointError(f"--restart: there is no checkpoint {str(path)!r} to continue from (no earlier run "
                              f"wrote one there); {advice}")
    unreadable = f"--restart: {str(path)!r} is empty, truncated or not a checkpoint; {advice}"
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k].copy() for k in z.files}
    except OSError as exc:
        if exc.errno is not None:
            raise CheckpointError(f"--restart: cannot read {str(path)!r}: {exc.strerror}") from None
        raise CheckpointError(unreadable) from None
    except (ValueError, EOFError, KeyError, zipfile.BadZipFile):
        raise CheckpointError(unreadable) from None
    digest = str(arrays.pop("sha256", ""))
    if "info" not in arrays or array_digest(arrays) != digest:
        raise CheckpointError(f"--restart: {str(path)!r} fails its content hash (corrupted); {advice}")
    info = json.loads(str(arrays.pop("info")))
    if info.get("format") != fmt:
        raise CheckpointError(f"--restart: {str(path)!r} is not a {fmt} checkpoint (format {info.get('format')!r}); "
                              f"{advice}")
    return arrays, info


__all__ = ["RESTART_MAY_CHANGE", "CheckpointError", "canonical_scene", "flatten", "physics_hash", "scene_record",
           "check_restart", "pack_floats", "unpack_floats", "write_json", "read_json", "write_npz", "read_npz", "array_digest",
           "ConfigError"]
