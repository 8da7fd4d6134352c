"""Run a single-particle scene: scene -> per-class setups -> lumped or resolved runs -> results folder.

Each solid class of a ``single_particle`` scene is one particle (or parcel) in
the scene's fluid, repeated ``count`` times (they do not interact: the scene
has no contacts). Totals over classes and counts are reported beside the
per-particle histories.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cdmelt.toolkit import checkpoint, derived, melting, results
from cdmelt.toolkit.checkpoint import CheckpointError, pack_floats, unpack_floats
from cdmelt.toolkit.convection import NU_CONSTANT
from cdmelt.toolkit.correlations import NUSSELT_ID
from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError
from cdmelt.toolkit.plan import make_plan, melting_law

from . import lumped
from .lumped import LumpedSetup, integrate

#: What each model needs beyond the lumped setup.
MODELS = ("lumped", "resolved")


def lumped_setup(scene, solid_class) -> LumpedSetup:
    """The lumped-particle setup of one solid class of a scene."""
    if scene.physics.nusselt == "mixed_convection":
        raise ModelNotAvailableError("physics.nusselt = 'mixed_convection' needs Gr from the fluid's density at the "
                                     "surface minus the free stream, which the particle models do not compute yet; "
                                     "use a forced-convection law")
    mat = derived.solid_material(scene, solid_class)
    fl = derived.fluid_state(scene)
    law = melting_law(scene, solid_class)
    latent = (mat.latent_heat_J_kg or 0.0) if scene.physics.latent_heat else 0.0
    sched = scene.fluid.T_schedule or ((0.0, scene.fluid.T_K),)
    conductance = 0.0
    if scene.physics.fluid_coupling == "local_cell":
        if scene.grid is None:
            raise ConfigError("physics.fluid_coupling = 'local_cell' needs [grid] cell_size_m")
        area = scene.grid.cell_size_m ** 2
        conductance = fl.density_kg_m3 * scene.fluid.velocity_m_s * area * fl.cp_J_kgK
    n = scene.numerics
    return LumpedSetup(
        density_kg_m3=mat.density_kg_m3,
        cp_J_kgK=mat.cp_J_kgK,
        latent_J_kg=latent,
        T_solidus_K=mat.T_solidus_K if mat.T_solidus_K is not None else np.inf,
        T_liquidus_K=mat.T_liquidus_K if mat.T_liquidus_K is not None else np.inf,
        law=law,
        diameter_m=solid_class.diameter_m,
        T_initial_K=solid_class.T_initial_K,
        fluid_density_kg_m3=fl.density_kg_m3,
        fluid_cp_J_kgK=fl.cp_J_kgK,
        fluid_conductivity_W_mK=fl.conductivity_W_mK,
        fluid_viscosity_Pa_s=fl.viscosity_Pa_s,
        slip_m_s=scene.fluid.velocity_m_s,
        schedule_t_s=np.array([p[0] for p in sched]),
        schedule_T_K=np.array([p[1] for p in sched]),
        nusselt_id=NU_CONSTANT if scene.physics.nusselt == "constant" else NUSSELT_ID[scene.physics.nusselt],
        nusselt_constant=scene.physics.nusselt_constant,
        nusselt_factor=scene.physics.nusselt_factor,
        noniso_mode=melting.NONISOTHERMAL_MODES[scene.physics.nonisothermal_mode],
        removal_beta=scene.physics.removal_beta,
        parcel_factor=derived.parcel_factor(solid_class),
        dt_s=n.dt_s,
        t_end_s=n.t_end_s,
        output_interval_s=n.output_interval_s,
        cell_conductance_W_K=conductance,
    )


def _resolved_setup(setup: LumpedSetup, scene, solid_class):
    try:
        from . import resolved
    except ImportError as exc:  # pragma: no cover - depends on the build
        raise ModelNotAvailableError(f"the resolved particle model is not available: {exc}") from None
    mat = derived.solid_material(scene, solid_class)
    if not mat.conductivity_W_mK:
        raise ConfigError(f"solids {solid_class.name!r}: the resolved model needs the solid conductivity; "
                          f"material {solid_class.material!r} has none")
    return resolved, resolved.ResolvedSetup.from_lumped(
        setup, conductivity_W_mK=mat.conductivity_W_mK, n_cells=scene.numerics.resolved_cells,
        dt_s=scene.numerics.resolved_dt_s)


class _ClassRun:
    """One class's particle run that pauses at output rows and continues from a snapshot."""

    def __init__(self, model: str, scene, solid_class, snapshot: dict | None = None):
        self.model = model
        setup = lumped_setup(scene, solid_class)
        if model == "lumped":
            self.setup = setup
            if snapshot is None:
                self.state = lumped.initial_state(setup)
                self.rows = []
            else:
                self.state = unpack_floats(snapshot["state"], "lumped checkpoint")
                if self.state.size != len(lumped.STATE):
                    raise CheckpointError(f"lumped checkpoint: {self.state.size} state values, this version has "
                                          f"{len(lumped.STATE)}; start a fresh run without --restart")
                self.rows = list(unpack_floats(snapshot["rows"]).reshape(-1, len(lumped.COLUMNS)))
        else:
            resolved, rsetup = _resolved_setup(setup, scene, solid_class)
            self.setup = rsetup
            self.stepper = resolved.Stepper(rsetup, None if snapshot is None else snapshot["stepper"])

    @property
    def done(self) -> bool:
        if self.model == "lumped":
            return bool(self.rows) and lumped.finished(self.setup, self.state)
        return self.stepper.done

    @property
    def time_s(self) -> float:
        return float(self.state[0]) if self.model == "lumped" else self.stepper.time_s

    def advance(self, t_pause: float) -> None:
        if self.model == "lumped":
            out, self.state = lumped.advance(self.setup, self.state, t_pause)
            self.rows.extend(out if not self.rows else out[1:])
        else:
            self.stepper.advance(t_pause)

    def snapshot(self) -> dict:
        if self.model == "lumped":
            return {"state": pack_floats(self.state), "rows": pack_floats(np.array(self.rows))}
        return {"stepper": self.stepper.snapshot()}

    def result(self):
        if self.model == "lumped":
            return lumped.result_from_rows(self.setup, np.array(self.rows), self.state)
        return self.stepper.result()


def _run_one(model: str, setup: LumpedSetup, scene, solid_class):
    if model == "lumped":
        return integrate(setup)
    resolved, rsetup = _resolved_setup(setup, scene, solid_class)
    return resolved.integrate(rsetup)


@dataclass
class SingleRun:
    """Results of a single-particle scene: one result per class, plus totals."""

    model: str
    per_class: dict            # class name -> LumpedResult / ResolvedResult (one particle or parcel)
    counts: dict               # class name -> count
    wall_time_s: float

    def timeseries(self) -> dict[str, np.ndarray]:
        """Columns for timeseries.csv: per-class columns (prefixed when several classes) and totals."""
        names = list(self.per_class)
        t = np.unique(np.concatenate([r.columns["t_s"] for r in self.per_class.values()]))
        cols = {"t_s": t}
        total_solid = np.zeros_like(t)
        total_melt = np.zeros_like(t)
        total_heat = np.zeros_like(t)
        for name in names:
            r = self.per_class[name]
            prefix = "" if len(names) == 1 else f"{name}_"
            for key, values in r.columns.items():
                if key == "t_s":
                    continue
                cols[prefix + key] = hold_last(r.columns["t_s"], values, t)
            n = self.counts[name]
            total_solid += n * cols[prefix + "mass_kg"]
            total_melt += n * cols[prefix + "melt_mass_kg"]
            total_heat += n * cols[prefix + "heat_in_J"]
        cols["total_solid_mass_kg"] = total_solid
        cols["total_melt_mass_kg"] = total_melt
        cols["total_heat_in_J"] = total_heat
        return cols


def hold_last(t_src, values, t):
    """Values on the common time axis: linear inside, last value held after the run ended."""
    out = np.interp(t, t_src, values)
    out[t > t_src[-1]] = values[-1]
    return out


def run_scene(scene, model: str | None = None) -> SingleRun:
    """Run every class of a single-particle scene with the planned (or the given) model."""
    model = _check_model(scene, model)
    start = time.perf_counter()
    per_class, counts = {}, {}
    for s in scene.solids:
        per_class[s.name] = _run_one(model, lumped_setup(scene, s), scene, s)
        counts[s.name] = s.count
    return SingleRun(model, per_class, counts, time.perf_counter() - start)


def _check_model(scene, model):
    if scene.scene.kind != "single_particle":
        raise ConfigError(f"scene.kind = {scene.scene.kind!r}: reduced.single runs 'single_particle' scenes")
    model = model or make_plan(scene).model
    if model not in MODELS:
        raise ConfigError(f"model {model!r} cannot run a single-particle scene; use one of {MODELS}")
    return model


#: Format of a single-particle checkpoint (checkpoint.json).
CHECKPOINT_FORMAT = "cdmelt-single-checkpoint-1"
#: Wall time between checkpoints [s]: one is written at the first output row after it, and at the end.
CHECKPOINT_WALL_S = 1.0


def run_with_checkpoints(scene, out_dir, model: str | None = None, restart: bool = False, log=None,
                         checkpoint_wall_s: float = CHECKPOINT_WALL_S) -> SingleRun:
    """Run (or with ``restart`` continue) a single-particle scene, checkpointing into ``out_dir``.

    The classes run one after the other; each pauses at output rows and, once
    ``checkpoint_wall_s`` of wall time has passed, ``checkpoint.json`` is written
    atomically with every class's state and rows so far, the scene's canonical form and
    its physics hash (toolkit.checkpoint). A restart refuses a checkpoint whose scene
    differs in a physics key and continues the classes where they stopped: with the same
    end time (a killed run) the rows equal the uninterrupted run's bit for bit; with a
    longer one the rows up to the old end are bit for bit and after it differ at
    round-off (the finished run's last step was cut short to land on its end time).
    """
    out_dir = Path(out_dir)
    path = out_dir / results.CHECKPOINT
    snapshots, wall_before = {}, 0.0
    if restart:
        chk = checkpoint.read_json(path, CHECKPOINT_FORMAT)
        try:
            old_model, record, snapshots = chk["model"], chk["scene"], chk["classes"]
            wall_before = float(chk["wall_time_s"])
            t_reached = min((float(unpack_floats(v["state"])[0]) if "state" in v else
                             float(unpack_floats(v["stepper"]["floats"])[10])) for v in snapshots.values()) \
                if snapshots else None
        except (KeyError, TypeError, ValueError, IndexError, AttributeError):
            raise CheckpointError(f"--restart: {str(path)!r} lacks the entries of a {CHECKPOINT_FORMAT} checkpoint; "
                                  "start a fresh run without --restart") from None
        if model is not None and model != old_model:
            raise CheckpointError(f"--restart: the checkpoint {str(path)!r} is of the {old_model!r} model, not "
                                  f"{model!r}")
        model = old_model
        for note in checkpoint.check_restart(record, scene, str(path), None if t_reached is None else
                                             max(0.0, t_reached)):
            if log:
                log(note)
    model = _check_model(scene, model)
    record = checkpoint.scene_record(scene)
    start = time.perf_counter()
    runs = {s.name: _ClassRun(model, scene, s, snapshots.get(s.name)) for s in scene.solids}
    last = time.perf_counter()

    def save():
        checkpoint.write_json(path, CHECKPOINT_FORMAT, {
            "model": model, "scene": record, "wall_time_s": wall_before + time.perf_counter() - start,
            "classes": {name: r.snapshot() for name, r in runs.items() if r.time_s > 0.0 or r.done}})

    out_dt = scene.numerics.output_interval_s
    for name, r in runs.items():
        span = out_dt
        while not r.done:
            t0 = time.perf_counter()
            r.advance(r.time_s + span)
            took = time.perf_counter() - t0
            if took < 0.1 * checkpoint_wall_s:
                span *= 2.0
            if time.perf_counter() - last >= checkpoint_wall_s:
                save()
                last = time.perf_counter()
    save()
    per_class = {name: r.result() for name, r in runs.items()}
    counts = {s.name: s.count for s in scene.solids}
    return SingleRun(model, per_class, counts, wall_before + time.perf_counter() - start)


def metrics(run: SingleRun) -> dict:
    """Headline numbers per class: melt start and removal times, heat, latent share, ledger."""
    out = {}
    for name, r in run.per_class.items():
        heat = r.final("heat_in_J")
        latent = r.final("latent_J")
        out[name] = {
            "t_melt_start_s": r.t_solidus_s,
            "t_removed_s": r.t_removed_s,
            "heat_in_J": heat,
            "latent_J": latent,
            "latent_over_sensible": latent / (heat - latent) if heat > latent else float("nan"),
            "handover_mass_kg": r.handover_mass_kg,
            "ledger_error": r.ledger_error,
        }
    return out


def write_run(run: SingleRun, scene, out_dir: Path, plan_text: str = "") -> None:
    """Write ``timeseries.csv`` and ``summary.json`` (docs/design.md §5) of a single-particle run.

    Event times that did not happen are null ("not reached"); the checkpoint is written
    by :func:`run_with_checkpoints`.
    """
    out_dir = Path(out_dir)
    ts = run.timeseries()
    results.write_timeseries(out_dir, ts)
    m = metrics(run)
    for v in m.values():
        v["t_melt_start_s"] = results.not_reached(v["t_melt_start_s"])
        v["t_removed_s"] = results.not_reached(v["t_removed_s"])
    results.write_summary(
        out_dir, scene=scene, model=run.model, wall_time_s=run.wall_time_s,
        sim_time_s=float(ts["t_s"][-1]),
        ledger={name: {"energy_rel_error": v["ledger_error"]} for name, v in m.items()},
        metrics=m, plan_text=plan_text)


__all__ = ["run_scene", "run_with_checkpoints", "write_run", "lumped_setup", "metrics", "SingleRun"]
