"""Checkpoint of a full gasifier run: everything a `ReactingBed` needs to continue bit for bit.

``checkpoint.npz`` (`toolkit.checkpoint.write_npz`: written atomically, content-hashed) holds every fluid
phase's fields (the gas's density, temperature and mass fractions included), the pressure, the DEM
particles and engine arrays, each parcel's law state by pid, the deferred melt and heat, the liquid's
component masses, the feed's accumulator, the chemistry's last sub-steps, the ledger, the counters and
the output rows so far, with the scene record that a restart checks (`toolkit.checkpoint.check_restart`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cdmelt.toolkit import checkpoint
from cdmelt.toolkit.errors import ConfigError

from ..dem.feed import FeedState
from ..dem.particles import STATE_ARRAYS
from ..output import _engine_arrays, restore_engine
from .bed import PendingMelt, ReactingBed

CHECKPOINT = "checkpoint.npz"
CHECKPOINT_FORMAT = "cdmelt-gasifier-checkpoint-1"
FIELD_ARRAYS = ("alpha", "h_J_kg", "Y", "rho_kg_m3", "T_K")


def save(bed: ReactingBed, out_dir: Path, rows: list, columns: list[str], scene, wall_s: float) -> Path:
    """Write ``out_dir/checkpoint.npz`` of ``bed`` and the output ``rows`` so far."""
    st = bed.parts.state
    data = {"p_Pa": st.p_Pa}
    for q, f in enumerate(st.fields):
        for name in FIELD_ARRAYS:
            value = getattr(f, name)
            if value is not None:
                data[f"phase{q}_{name}"] = value
        for a in range(3):
            data[f"phase{q}_vel{a}"], data[f"phase{q}_flux{a}"] = f.vel_m_s[a], f.mass_flux_kg_s[a]
    p = bed.particles
    for name in STATE_ARRAYS:
        data[f"particles_{name}"] = getattr(p, name)
    engine_arrays, engine_scalars = _engine_arrays(bed.parts.engine)
    data.update({f"engine_{k}": v for k, v in engine_arrays.items() if k != "p"})
    pids = np.array(sorted(bed.states), np.int64)
    data["law_pid"] = pids
    data["law_state"] = np.array([bed.states[int(i)] for i in pids]).reshape(len(pids), -1)
    pm = bed.pending_melt
    data.update(pending_melt_x=pm.x_m, pending_melt_v=pm.v_m_s, pending_melt_components=pm.components_kg,
                pending_melt_enthalpy=pm.enthalpy_J, pending_heat_x=bed.pending_heat[0],
                pending_heat_J=bed.pending_heat[1], liquid_components_kg=bed.liquid_components_kg,
                film=bed.film, h_constituent=bed.h_constituent, rows=np.asarray(rows, float).reshape(len(rows), len(columns)))
    if bed.reacting._first_substep_s is not None:
        data["chemistry_first_substep_s"] = bed.reacting._first_substep_s
    if bed.feed_state is not None:
        data["feed_owed_kg"] = bed.feed_state.owed_kg
    led = bed.ledger
    info = {"format": CHECKPOINT_FORMAT, "time_s": st.time_s, "step": st.step, "next_pid": p._next_pid,
            "engine_scalars": engine_scalars, "columns": list(columns), "wall_time_s": wall_s,
            "feed": None if bed.feed_state is None else [bed.feed_state.step, bed.feed_state.time_s],
            "ledger": {"stores": led.stores, "initial": led.initial, "flows": led.flows, "steps": led.steps},
            "max_closure": bed.max_closure, "counts": bed.counts, "worst": bed.worst, "timers": bed.timers,
            "solids_time_s": bed.solids_time_s, "fluid_stored": bed.fluid_stored,
            "scene": checkpoint.scene_record(scene)}
    return checkpoint.write_npz(Path(out_dir) / CHECKPOINT, data, info)


def restore(bed: ReactingBed, folder: Path, scene, columns: list[str], log=None) -> tuple[list, float]:
    """Put ``folder/checkpoint.npz`` into ``bed`` (built from the same scene); returns (rows, wall time so far).
    A changed physics key, another format or a corrupt file is refused by name (`toolkit.checkpoint`)."""
    path = Path(folder) / CHECKPOINT
    arrays, info = checkpoint.read_npz(path, CHECKPOINT_FORMAT)
    if info["columns"] != list(columns):
        raise ConfigError(f"--restart: the columns of {path} are not this version's; start a fresh run")
    for note in checkpoint.check_restart(info.get("scene"), scene, str(path), info.get("time_s")):
        (log or print)(note)
    st = bed.parts.state
    if f"phase{len(st.fields) - 1}_alpha" not in arrays or f"phase{len(st.fields)}_alpha" in arrays:
        raise ConfigError(f"--restart: {path} holds another number of fluid phases than this run's {len(st.fields)}")
    st.p_Pa = arrays["p_Pa"]
    for q, f in enumerate(st.fields):
        for name in FIELD_ARRAYS:
            if f"phase{q}_{name}" in arrays:
                setattr(f, name, arrays[f"phase{q}_{name}"])
        f.vel_m_s = [arrays[f"phase{q}_vel{a}"] for a in range(3)]
        f.mass_flux_kg_s = [arrays[f"phase{q}_flux{a}"] for a in range(3)]
    st.time_s, st.step = float(info["time_s"]), int(info["step"])
    p = bed.particles
    for name in STATE_ARRAYS:
        setattr(p, name, arrays[f"particles_{name}"])
    p._next_pid = int(info["next_pid"])
    p._update_derived()
    engine = bed.parts.engine
    restore_engine(engine, {k: v for k, v in arrays.items() if k.startswith("engine_")}, info)
    bed.states = {int(i): s.copy() for i, s in zip(arrays["law_pid"], arrays["law_state"])}
    bed.pending_melt = PendingMelt(arrays["pending_melt_x"], arrays["pending_melt_v"],
                                   arrays["pending_melt_components"], arrays["pending_melt_enthalpy"])
    bed.pending_heat = (arrays["pending_heat_x"], arrays["pending_heat_J"])
    bed.liquid_components_kg = arrays["liquid_components_kg"]
    bed.film = arrays["film"]
    bed.h_constituent = arrays["h_constituent"]
    if "chemistry_first_substep_s" in arrays:
        bed.reacting._first_substep_s = arrays["chemistry_first_substep_s"].copy()
    if info["feed"] is not None:
        bed.feed_state = FeedState(arrays["feed_owed_kg"], int(info["feed"][0]), float(info["feed"][1]))
    led = info["ledger"]
    bed.ledger.stores, bed.ledger.initial, bed.ledger.flows, bed.ledger.steps = (led["stores"], led["initial"],
                                                                                 led["flows"], led["steps"])
    bed.max_closure, bed.counts, bed.worst, bed.timers = (info["max_closure"], info["counts"], info["worst"],
                                                          info["timers"])
    bed.solids_time_s = float(info.get("solids_time_s", st.time_s))
    bed.fluid_stored = info.get("fluid_stored") or bed._fluid_stored(bed.ledger.stores)
    return [list(r) for r in arrays["rows"]], float(info["wall_time_s"])


__all__ = ["CHECKPOINT", "CHECKPOINT_FORMAT", "save", "restore"]
