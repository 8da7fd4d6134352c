"""The results folder of a full-model run (docs/design.md §5) and its checkpoint.

- ``summary.json``, ``timeseries.csv`` through `toolkit.results`;
- ``fields/fluid.pvd`` with one ``fluid_NNNNN.vtr`` per output (cell fields of `vtk_fields`
  plus the solid fraction the particles leave), ``particles/particles.pvd`` with ``.vtu`` frames;
- ``checkpoint.npz``: every array the run continues from (fluid fields of every phase, particle arrays, the DEM
  engine's lists, histories and forces, melting state, pending hand-overs, melt and heat, the ledger and the
  time-series rows so far), written atomically at every output so a diverging run keeps the
  last good one. A restart from it reproduces the uninterrupted run bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cdmelt.toolkit import checkpoint, results
from cdmelt.toolkit.errors import ConfigError

from .dem.particles import SOFTENING_ARRAYS, STATE_ARRAYS
from .dem.vtk import PvdSeries
from .vtk_fields import flow_fields, write_pvd, write_vtr

CHECKPOINT = "checkpoint.npz"
CHECKPOINT_FORMAT = "cdmelt-full-checkpoint-1"
_ENGINE_SCALARS = (int, float, np.integer, np.floating)


class FrameWriter:
    """ParaView series of cell fields and particles in ``out_dir/fields`` and ``out_dir/particles``."""

    def __init__(self, out_dir: Path, entries: list | None = None, particle_frames: list | None = None):
        self.fields_dir = Path(out_dir) / "fields"
        self.fields_dir.mkdir(parents=True, exist_ok=True)
        self.entries = list(entries or [])
        self.particles = PvdSeries(Path(out_dir) / "particles")
        self.particles.frames = list(particle_frames or [])

    def write(self, time_s: float, state, particles, alpha_s=None):
        name = f"fluid_{len(self.entries):05d}.vtr"
        cells = flow_fields(state)
        if alpha_s is not None:
            cells["alpha_solid"] = alpha_s
        write_vtr(self.fields_dir / name, state.grid, cells)
        self.entries.append((float(time_s), name))
        write_pvd(self.fields_dir / "fluid.pvd", self.entries)
        self.particles.write(particles, time_s)


def write_timeseries(out_dir: Path, names: list[str], rows: list[list[float]]) -> Path:
    data = np.asarray(rows, float).reshape(len(rows), len(names))
    return results.write_timeseries(Path(out_dir), {n: data[:, j] for j, n in enumerate(names)})


def write_summary(out_dir: Path, scene, wall_time_s: float, sim_time_s: float, ledger: dict, metrics: dict,
                  extra: dict) -> Path:
    return results.write_summary(Path(out_dir), scene=scene, model="full", wall_time_s=wall_time_s,
                                 sim_time_s=sim_time_s, ledger=ledger, metrics=metrics, extra=extra)


# ------------------------------------------------------------------------------ checkpoint


def _engine_arrays(engine) -> tuple[dict, dict]:
    arrays, scalars = {}, {}
    for k, v in vars(engine).items():
        if isinstance(v, np.ndarray):
            arrays[k] = v
        elif isinstance(v, _ENGINE_SCALARS) and not isinstance(v, bool):
            scalars[k] = v.item() if hasattr(v, "item") else v
    return arrays, scalars


def save_checkpoint(out_dir: Path, *, state, particles, engine, melt_state, queues: dict, ledger, meta: dict,
                    rows: list[list[float]], columns: list[str]) -> Path:
    """Write ``checkpoint.npz`` atomically (see the module docstring); ``queues``: name -> a
    `melt.HandOver` (the hand-over and the pending melt and heat), stored as ``NAME_ARRAY``."""
    data = {"fluid_p": state.p_Pa}
    for q, f in enumerate(state.fields):
        pre = _phase_prefix(q)
        data[f"{pre}_alpha"], data[f"{pre}_h"] = f.alpha, f.h_J_kg
        for a in range(3):
            data[f"{pre}_vel{a}"], data[f"{pre}_flux{a}"] = f.vel_m_s[a], f.mass_flux_kg_s[a]
    for name in STATE_ARRAYS:
        data[f"particles_{name}"] = getattr(particles, name)
    engine_scalars = {}
    if engine is not None:
        arrays, engine_scalars = _engine_arrays(engine)
        data.update({f"engine_{k}": v for k, v in arrays.items()})
    data.update({f"melt_{k}": v for k, v in melt_state.arrays().items()})
    for name, queue in queues.items():
        data.update({f"{name}_{k}": v for k, v in queue.arrays().items()})
    data["rows"] = np.asarray(rows, float).reshape(len(rows), len(columns))
    info = {"format": CHECKPOINT_FORMAT, "time_s": state.time_s, "step": state.step,
            "next_pid": particles._next_pid, "engine_scalars": engine_scalars, "columns": columns,
            "ledger": {"stores": ledger.stores, "initial": ledger.initial, "flows": ledger.flows,
                       "steps": ledger.steps}, **meta}
    return checkpoint.write_npz(Path(out_dir) / CHECKPOINT, data, info)


def load_checkpoint(folder: Path) -> tuple[dict, dict]:
    """The arrays and the info dict of ``folder/checkpoint.npz``, its content hash checked first."""
    return checkpoint.read_npz(Path(folder) / CHECKPOINT, CHECKPOINT_FORMAT)


def _phase_prefix(q: int) -> str:
    """Checkpoint key prefix of fluid phase ``q`` ('fluid' for phase 0, 'fluid1', ... for the others)."""
    return "fluid" if q == 0 else f"fluid{q}"


def restore_fluid(state, arrays: dict):
    state.p_Pa = arrays["fluid_p"]
    for q, f in enumerate(state.fields):
        pre = _phase_prefix(q)
        if f"{pre}_alpha" not in arrays:
            raise ConfigError(f"--restart: the checkpoint has no fluid phase {q} ({state.phases[q].name!r}); "
                              "it was written by a run with fewer fluid phases")
        f.alpha, f.h_J_kg = arrays[f"{pre}_alpha"], arrays[f"{pre}_h"]
        f.vel_m_s = [arrays[f"{pre}_vel{a}"] for a in range(3)]
        f.mass_flux_kg_s = [arrays[f"{pre}_flux{a}"] for a in range(3)]


def restore_particles(particles, arrays: dict, info: dict):
    for name in STATE_ARRAYS:
        key = f"particles_{name}"
        if key not in arrays and name in SOFTENING_ARRAYS:   # a checkpoint written before softening: none
            arrays[key] = np.zeros(arrays["particles_pid"].shape[0])
        setattr(particles, name, arrays[key])
    particles._next_pid = int(info["next_pid"])
    particles._update_derived()


def restore_engine(engine, arrays: dict, info: dict):
    """Put back every array and counter of the DEM engine (lists, histories, forces)."""
    for k, v in arrays.items():
        if k.startswith("engine_"):
            setattr(engine, k[len("engine_"):], v)
    for k, v in info["engine_scalars"].items():
        setattr(engine, k, v)


def restore_ledger(ledger, info: dict):
    led = info["ledger"]
    ledger.stores, ledger.initial, ledger.flows, ledger.steps = led["stores"], led["initial"], led["flows"], led["steps"]
