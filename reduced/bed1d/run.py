"""Scene -> setup -> result for the 1D bed, and the results folder (docs/design.md §5).

:func:`build_setup` reads a scene (toolkit.scene) and the physics its plan
switches on (toolkit.plan: melting law per class, liquid phase on or off);
:func:`run_scene` integrates it and returns a :class:`Result` with time series,
axial profiles, event times, the ledger and headline metrics;
:func:`write_results` writes ``summary.json``, ``timeseries.csv`` and
``profiles.csv``.

What the 1D model reads from a scene and what it does not:

* layers from ``[bed]`` (or one layer spread over ``[geometry]``, grid.py);
  particles are counted from the layer's void fraction with the constituent
  particle diameter: a parcel factor only groups particles for DEM and changes
  nothing in 1D (the thesis computes heat and melt on the constituent particle,
  §5.3);
* fluid properties at the inlet temperature, held constant (the thesis's
  tables are constant sets);
* ``numerics.bed_cells`` cells and ``numerics.output_interval_s``; the step
  is chosen by the integrator's error control (``rtol``), so ``numerics.dt_s``,
  DEM contacts, the CFD grid (except its cell size, liquid.py) and
  ``physics.nonisothermal_mode`` (the rates are the limit of both modes) are
  not used; ``physics.contact_conduction = true``, ``physics.nusselt =
  'mixed_convection'`` and ``physics.nusselt_factor != 1`` are refused (not
  available here);
* lifted assumptions of the thesis, each off unless switched on:
  ``physics.softening`` (the classes with a ``softening`` law pack their solid
  at the compacted voidage of toolkit.softening under the load above them:
  the gas's resistance rises, model.py) and ``physics.liquid_solid_heat``
  (toolkit.liquid_solid_heat between the melt and the particles it wets).

The results folder has no ParaView fields (a 1D model; profiles.csv holds the
axial profiles); ``checkpoint.npz`` holds the integrator's state (reduced.bed1d.stepper),
so a killed run continues with ``--restart`` to the same files bit for bit.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cdmelt.reduced.lumped import LAWS, LAW_INERT, LAW_ISOTHERMAL
from cdmelt.toolkit import checkpoint, derived, outdir, plan, results, softening
from cdmelt.toolkit.convection import NU_CONSTANT
from cdmelt.toolkit.correlations import DRAG_PAIR_ID, NUSSELT_ID
from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError, ModelRangeError
from cdmelt.toolkit.liquid_solid_heat import ONDA_RANGES, critical_surface_tension_N_m
from cdmelt.toolkit.refdata import materials_table

from . import model
from .grid import bed_geometry, make_grid
from .liquid import ALPHA_L_MIN, viscosity_nb, viscosity_table
from .model import DEFAULT_RTOL, BedSetup, MS

#: Fraction of a layer's mass that marks "melting has begun", and of the meltable mass that
#: marks "liquid has reached the outlet" (cumulative outflow).
ONSET_FRACTION = 1e-3

#: Profile quantities written at the output times (model.DIAGNOSTICS names plus pressure).
PROFILE_QUANTITIES = ("T_gas_K", "T_solid_K", "T_liquid_K", "diameter_m", "alpha_solid", "alpha_liquid",
                      "alpha_gas", "liquid_speed_m_s", "h_W_m2K", "melt_rate_kg_s", "pressure_Pa")


@dataclass
class Result:
    """Outcome of one bed1d run.

    Attributes
    ----------
    timeseries : dict
        Name (with unit) -> array over the output times; the first key is ``t_s``.
    profiles : dict
        ``t_s`` (output times), ``z_m`` (cell centres) and each of
        PROFILE_QUANTITIES as an array of shape (times, cells).
    events : dict
        Event name -> first time [s] (nan when it did not happen).
    ledger : dict
        Final mass and energy of every account and the largest relative
        closure errors over the run (``mass_closure_error``, ``energy_closure_error``).
    metrics : dict
        Headline numbers (melting times, pressures, hold-up).
    """

    scene: object
    setup: BedSetup
    timeseries: dict
    profiles: dict
    events: dict
    ledger: dict
    metrics: dict
    warnings: list = field(default_factory=list)
    wall_time_s: float = 0.0
    solver: dict = field(default_factory=dict)

    @property
    def sim_time_s(self) -> float:
        return float(self.timeseries["t_s"][-1])


# --------------------------------------------------------------------------- scene -> setup


def _liquid_properties(name: str) -> tuple[float, float]:
    table = materials_table()
    rows = table[table["material"] == name]
    props = dict(zip(rows["property"], rows["value"].astype(float)))
    missing = [k for k in ("density", "cp") if k not in props]
    if not name or missing:
        raise ConfigError(f"liquid = {name!r}: bed1d needs a melt property set with density and cp in "
                          f"data/materials.csv (missing {missing or ['the name']})")
    return props["density"], props["cp"]


def _liquid_conductivity(name: str) -> float:
    table = materials_table()
    rows = table[(table["material"] == name) & (table["property"] == "conductivity")]
    if not len(rows):
        raise ConfigError(f"physics.liquid_solid_heat = true needs the conductivity of the melt {name!r} in "
                          "data/materials.csv; it has none")
    return float(rows["value"].iloc[0])


def _check_melt_joins_fluid(scene) -> None:
    """Two-phase beds add the melt to the fluid: only where the melt is the fluid's substance."""
    fluid = plan.FLUID_SUBSTANCE.get(scene.fluid.material, scene.fluid.material)
    for s in scene.solids:
        if plan.melting_law(scene, s) == "inert":
            continue
        melt = plan.MELT_SUBSTANCE.get(s.material, s.material)
        if melt != fluid:
            raise ConfigError(f"physics.liquid_phase = 'off': the melt of {s.name!r} ({melt}) would join the fluid "
                              f"{scene.fluid.material!r} ({fluid}); bed1d adds a melt to the fluid only when it is "
                              "the same substance — switch the liquid phase on")


#: Why mixed convection is refused: its Grashof number needs the fluid's density difference between the
#: particle surface and the free stream (the 4 °C anomaly of water makes it non-monotonic), not computed yet.
MIXED_CONVECTION_NOT_AVAILABLE = (
    "physics.nusselt = 'mixed_convection' needs Gr from the fluid's density at the surface minus the free "
    "stream, which this model does not compute yet; use a forced-convection law")


def build_setup(scene, n_cells: int | None = None, rtol: float = DEFAULT_RTOL, **changes) -> BedSetup:
    """The bed1d setup of a scene.

    Parameters
    ----------
    scene : toolkit.scene.Scene
    n_cells : int, optional
        Axial cells; default ``scene.numerics.bed_cells``.
    rtol : float
        Relative tolerance of the BDF integrator.
    **changes
        BedSetup fields to replace after the build (tests and benchmarks).

    Raises
    ------
    ConfigError, ModelNotAvailableError
        For what the 1D bed cannot run (see the module docstring).
    """
    phys = scene.physics
    if phys.nusselt == "mixed_convection":
        raise ModelNotAvailableError(MIXED_CONVECTION_NOT_AVAILABLE)
    if phys.nusselt_factor != 1.0:
        raise ModelNotAvailableError(f"physics.nusselt_factor = {phys.nusselt_factor} is not applied by bed1d yet; "
                                     "allowed: 1.0")
    if phys.contact_conduction:
        raise ModelNotAvailableError("physics.contact_conduction = true is not available in bed1d (a 1D cell holds "
                                     "one class at one temperature: its contacts conduct nothing); allowed: false")
    bed = bed_geometry(scene)
    grid = make_grid(bed, n_cells or scene.numerics.bed_cells)
    the_plan = plan.make_plan(scene)
    liquid = the_plan.active_physics()["liquid phase"] == "on"
    if not liquid:
        _check_melt_joins_fluid(scene)
    fluid = derived.fluid_state(scene)
    rho_l, cp_l = _liquid_properties(scene.liquid) if liquid else (1.0, 1.0)
    if phys.liquid_solid_heat and not liquid:
        raise ConfigError("physics.liquid_solid_heat = true needs the melt as its own phase "
                          "(physics.liquid_phase = 'on' or 'auto' with a liquid)")

    N = grid.n_cells
    cols = {k: np.zeros(N) for k in ("rho_s", "cp_s", "latent", "T_s", "T_l", "count", "M0", "gr", "V_ref",
                                     "T0")}
    law = np.zeros(N, dtype=np.int64)
    soft = np.zeros((N, 6))
    sigma_c = np.zeros(N)
    volume = grid.volume_m3
    for j, layer in enumerate(bed.layers):
        cells = grid.cells_of_layer(j)
        sc = scene.solid_class(layer.solid)
        mat = derived.solid_material(scene, sc)
        code = LAWS[plan.melting_law(scene, sc)]
        latent = (mat.latent_heat_J_kg or 0.0) if (code != LAW_INERT and phys.latent_heat) else 0.0
        if code == LAW_ISOTHERMAL and latent == 0.0:
            raise ConfigError(f"solid {sc.name!r}: isothermal melting without latent heat would be instantaneous; "
                              "physics.latent_heat = false needs a melting range")
        if liquid and mat.density_kg_m3 < rho_l:
            raise ModelNotAvailableError(
                f"solid {sc.name!r} ({mat.density_kg_m3} kg/m3) is lighter than the melt {scene.liquid!r} "
                f"({rho_l} kg/m3): bed1d's liquid-solid drag takes the solid as the denser phase (liquid.py)")
        d0 = sc.diameter_m
        solid_volume = (1.0 - layer.void_fraction) * volume[cells]
        law[cells] = code
        cols["rho_s"][cells] = mat.density_kg_m3
        cols["cp_s"][cells] = mat.cp_J_kgK
        cols["latent"][cells] = latent
        cols["T_s"][cells] = mat.T_solidus_K if code != LAW_INERT else 0.0
        cols["T_l"][cells] = mat.T_liquidus_K if code != LAW_INERT else 0.0
        cols["count"][cells] = solid_volume / (math.pi * d0**3 / 6.0)
        cols["M0"][cells] = solid_volume * mat.density_kg_m3
        cols["V_ref"][cells] = scene.grid.cell_size_m**3 if scene.grid is not None else d0**3
        cols["T0"][cells] = sc.T_initial_K
        if phys.softening and sc.softening is not None:
            i_class = [c.name for c in scene.solids].index(sc.name)
            sl = softening.law_from_scene(scene, sc, f"solids[{i_class}].softening")
            soft[cells] = (1.0, sl.onset_K, sl.max_shrinkage, sl.reference_load_Pa, sl.load_exponent,
                           sl.min_void_fraction)
        if phys.liquid_solid_heat:
            sigma_c[cells] = critical_surface_tension_N_m(sc, scene)

    melting = law != LAW_INERT
    if liquid:
        T_lo = float(np.concatenate([cols["T_s"][melting], cols["T0"]]).min()) - 100.0
        T_hi = float(np.concatenate([cols["T_l"][melting], [scene.fluid.T_K]]).max()) + 100.0
        visc = viscosity_table(scene.liquid, max(T_lo, 150.0), T_hi)
    else:
        visc = (1.0, 1.0, np.zeros(2))
    drag = phys.drag if phys.drag in DRAG_PAIR_ID else "gidaspow"
    nusselt_id = NU_CONSTANT if phys.nusselt == "constant" else NUSSELT_ID[phys.nusselt]
    setup = BedSetup(
        grid=grid, layers=bed.layers, solid_names=tuple(layer.solid for layer in bed.layers),
        rho_s=cols["rho_s"], cp_s=cols["cp_s"], latent=cols["latent"], T_s=cols["T_s"], T_l=cols["T_l"],
        law=law, count=cols["count"], M0=cols["M0"], removal_beta=np.full(N, phys.removal_beta),
        gr_per_d3=cols["gr"], V_ref=cols["V_ref"], T_solid_initial_K=cols["T0"],
        T_gas_initial_K=np.full(N, scene.fluid.T_K),
        rho_f=fluid.density_kg_m3, cp_f=fluid.cp_J_kgK, k_f=fluid.conductivity_W_mK, mu_f=fluid.viscosity_Pa_s,
        T_inlet_K=scene.fluid.T_K, U_m_s=scene.fluid.velocity_m_s,
        liquid=liquid, rho_l=rho_l, cp_l=cp_l, viscosity=visc,
        nusselt_id=nusselt_id, nusselt_constant=phys.nusselt_constant, drag_id=DRAG_PAIR_ID[drag],
        gravity_m_s2=phys.gravity_m_s2,
        liquid_outlet_face=grid.liquid_outlet_face(bed.liquid_outlet_height_m),
        pressure_probe_height_m=bed.pressure_probe_height_m,
        t_end_s=scene.numerics.t_end_s, output_interval_s=scene.numerics.output_interval_s, rtol=rtol,
        softening=phys.softening, softening_law=soft, liquid_solid_heat=phys.liquid_solid_heat,
        k_l=_liquid_conductivity(scene.liquid) if phys.liquid_solid_heat else 1.0,
        sigma_l=phys.liquid_surface_tension_N_m, critical_surface_tension=sigma_c)
    return dataclasses.replace(setup, **changes) if changes else setup


def setup_warnings(scene, setup: BedSetup) -> list[str]:
    """What the run should tell its reader about the setup."""
    out = list(scene.warnings) if scene is not None else []
    if scene is not None and scene.physics.drag not in DRAG_PAIR_ID and scene.physics.drag != "auto":
        out.append(f"physics.drag = {scene.physics.drag!r} is a single-sphere law; bed1d uses the pairwise "
                   "Gidaspow exchange for the packed bed")
    if setup.liquid and scene is not None and scene.grid is None:
        out.append("no [grid]: the droplet reference volume of Eq. 51 is the cube of the particle diameter "
                   "(an assumption, liquid.py)")
    return out


# --------------------------------------------------------------------------- events


def layer_events(setup: BedSetup) -> dict:
    """Event functions: per melting layer onset, half and full melt; liquid at the outlet."""
    events = {}
    removal = model.removal_masses(setup)
    for j, layer in enumerate(setup.layers):
        cells = setup.grid.cells_of_layer(j)
        if not np.any(setup.law[cells] != LAW_INERT):
            continue
        idx = model.state_index(setup, cells, MS)
        m0 = float(setup.M0[cells].sum())
        rm = removal[cells]
        events[f"melt_onset:{layer.label}"] = ((lambda i, m: lambda y: y[i].sum() - (1 - ONSET_FRACTION) * m)
                                               (idx, m0), -1)
        events[f"half_melted:{layer.label}"] = ((lambda i, m: lambda y: y[i].sum() - 0.5 * m)(idx, m0), -1)
        events[f"layer_melted:{layer.label}"] = ((lambda i, r: lambda y: np.max(y[i] - r))(idx, rm), -1)
    if setup.liquid:
        k = model.accumulator_index(setup, model.A_LM_OUT)
        m_melt = float(setup.M0[setup.law != LAW_INERT].sum())
        events["liquid_at_outlet"] = ((lambda y: y[k] - ONSET_FRACTION * m_melt), 1)
    return events


# --------------------------------------------------------------------------- run


#: Format of a 1D-bed checkpoint (checkpoint.npz).
CHECKPOINT_FORMAT = "cdmelt-bed1d-checkpoint-1"
CHECKPOINT = "checkpoint.npz"
#: Wall time between checkpoints [s]: one is written at the first output after it, and at the end.
CHECKPOINT_WALL_S = 1.0


def save_checkpoint(out_dir, stepper, scene, wall_s: float) -> Path:
    """Write ``checkpoint.npz`` atomically: the stepper's snapshot, the scene record, a content hash."""
    arrays = stepper.snapshot()
    info = {"format": CHECKPOINT_FORMAT, "scene": checkpoint.scene_record(scene), "wall_time_s": wall_s,
            "time_s": stepper.time_s}
    return checkpoint.write_npz(Path(out_dir) / CHECKPOINT, arrays, info)


def load_checkpoint(out_dir) -> tuple[dict, dict]:
    """The snapshot arrays and the info of ``checkpoint.npz``, its content hash checked first."""
    return checkpoint.read_npz(Path(out_dir) / CHECKPOINT, CHECKPOINT_FORMAT)


def run_setup(setup: BedSetup, scene=None, out_dir=None, restart: bool = False, log=None,
              checkpoint_wall_s: float = CHECKPOINT_WALL_S) -> Result:
    """Integrate a setup and post-process it (see :func:`run_scene`).

    With ``out_dir`` (and a scene) the integration pauses at output times and writes
    ``checkpoint.npz`` once ``checkpoint_wall_s`` of wall time has passed, and at the
    end; with ``restart`` it continues from that checkpoint after checking that the
    scene's physics is the checkpoint's (toolkit.checkpoint). Paused, killed and
    restarted, the outputs equal the uninterrupted run's bit for bit (same end time).
    """
    start = time.perf_counter()
    system = model.BedSystem(setup)
    events = layer_events(setup)
    snapshot, wall_before = None, 0.0
    if restart:
        snapshot, info = load_checkpoint(out_dir)
        for note in checkpoint.check_restart(info.get("scene"), scene, str(Path(out_dir) / CHECKPOINT),
                                             info.get("time_s")):
            if log:
                log(note)
        wall_before = float(info.get("wall_time_s", 0.0))
    try:
        stepper = model.make_stepper(setup, events, system=system, snapshot=snapshot)
    except (KeyError, ValueError, IndexError, TypeError):
        raise checkpoint.CheckpointError(f"--restart: {str(Path(out_dir) / CHECKPOINT)!r} does not fit this "
                                         "scene's bed; start a fresh run without --restart") from None
    if out_dir is None:
        stepper.advance()
    else:
        last, span = time.perf_counter(), setup.output_interval_s
        while not stepper.done:
            t0 = time.perf_counter()
            stepper.advance(stepper.time_s + span)
            if time.perf_counter() - t0 < 0.1 * checkpoint_wall_s:
                span *= 2.0
            if time.perf_counter() - last >= checkpoint_wall_s and not stepper.done:
                save_checkpoint(out_dir, stepper, scene, wall_before + time.perf_counter() - start)
                last = time.perf_counter()
        if stepper.status == 0:
            save_checkpoint(out_dir, stepper, scene, wall_before + time.perf_counter() - start)
    sol = model.solution_of(stepper, setup)
    diags = np.stack([system.evaluate(np.ascontiguousarray(sol.y[:, k]))[1].copy() for k in range(sol.t.size)])
    result = _assemble(setup, scene, sol, diags)
    result.wall_time_s = wall_before + time.perf_counter() - start
    return result


def run_scene(scene, n_cells: int | None = None, rtol: float = DEFAULT_RTOL, out_dir=None, restart: bool = False,
              log=None) -> Result:
    """Run the 1D packed-bed model on a scene.

    Parameters
    ----------
    scene : toolkit.scene.Scene
        A packed-bed scene with ``[bed]`` layers, or one solid class spread over ``[geometry]``.
    n_cells : int, optional
        Axial cells (default ``numerics.bed_cells``).
    rtol : float
        Relative tolerance of the integrator.
    out_dir : path, optional
        Results folder to checkpoint into (:func:`run_setup`).
    restart : bool
        Continue from ``out_dir/checkpoint.npz``.
    log : callable, optional
        Told each allowed scene change of a restart.

    Returns
    -------
    Result
    """
    setup = build_setup(scene, n_cells=n_cells, rtol=rtol)
    result = run_setup(setup, scene, out_dir=out_dir, restart=restart, log=log)
    result.warnings = setup_warnings(scene, setup) + result.warnings
    return result


def _pressure_profiles(setup: BedSetup, dPdz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pressure above the outlet at the cell centres and at the probe [Pa] (times x cells, times)."""
    dz = setup.grid.dz_m
    drop = dPdz * dz                                            # per cell
    above_face = np.cumsum(drop[:, ::-1], axis=1)[:, ::-1]      # pressure at each cell's bottom face
    centre = above_face - 0.5 * drop
    z_probe = setup.pressure_probe_height_m
    if z_probe is None:
        return centre, np.full(dPdz.shape[0], np.nan)
    faces = setup.grid.z_faces_m
    if not faces[0] <= z_probe <= faces[-1]:
        raise ConfigError(f"bed.pressure_probe_height_m = {z_probe} is outside the bed [0, {faces[-1]:.4g}] m")
    i = min(int(np.searchsorted(faces, z_probe, side="right")) - 1, setup.n_cells - 1)
    probe = above_face[:, i] - (z_probe - faces[i]) * dPdz[:, i]
    return centre, probe


def _assemble(setup: BedSetup, scene, sol: model.Solution, diags: np.ndarray) -> Result:
    D = {name: diags[:, :, k] for k, name in enumerate(model.DIAGNOSTICS)}
    t = sol.t
    cells = np.arange(setup.n_cells)
    M_s = sol.y[model.state_index(setup, cells, MS)].T
    p_centre, p_probe = _pressure_profiles(setup, D["dPdz_Pa_m"])
    _, p_probe_dry = _pressure_profiles(setup, D["dPdz_dry_Pa_m"])
    terms = model.ledger_terms(setup, sol.y)
    closure = model.ledger_closure(terms)
    acc = lambda k: sol.y[model.accumulator_index(setup, k)]  # noqa: E731

    ts = {"t_s": t}
    if setup.pressure_probe_height_m is not None:
        ts.update(p_probe_Pa=p_probe, p_probe_mbar=p_probe / 100.0, p_probe_dry_Pa=p_probe_dry,
                  holdup_pressure_rise_Pa=p_probe - p_probe_dry)
    ts["dp_bed_Pa"] = (D["dPdz_Pa_m"] * setup.grid.dz_m).sum(1)
    melting = setup.law != LAW_INERT
    for name in dict.fromkeys(setup.solid_names):
        cols = np.isin(setup.grid.layer_of_cell, [j for j, n in enumerate(setup.solid_names) if n == name])
        if np.any(melting & cols):
            ts[f"solid_{name}_kg"] = M_s[:, cols].sum(1)
    ts["melt_rate_kg_s"] = (D["melt_rate_kg_s"] * melting).sum(1)
    if setup.liquid:
        ts["liquid_in_bed_kg"] = terms["liquid_mass_kg"]
        ts["liquid_out_kg"] = acc(model.A_LM_OUT)
    ts["gas_outlet_T_K"] = D["T_gas_K"][:, -1]
    ts["heat_to_solids_W"] = D["gas_solid_heat_W"].sum(1)
    ts["latent_J"] = acc(model.A_LAT)
    if setup.softening:
        ts["shrinkage_max"] = D["shrinkage"].max(1)
        ts["void_fraction_packed_min"] = np.where(D["shrinkage"] > 0, D["void_fraction_packed"], 1.0).min(1)
    if setup.liquid_solid_heat:
        ts["liquid_solid_heat_W"] = D["liquid_solid_heat_W"].sum(1)
    ts["mass_closure_error"] = closure["mass"]
    ts["energy_closure_error"] = closure["energy"]

    profiles = {"t_s": t, "z_m": setup.grid.z_centres_m}
    for q in PROFILE_QUANTITIES:
        profiles[q] = p_centre if q == "pressure_Pa" else D[q]

    ledger = {k: float(v[-1]) for k, v in terms.items()}
    ledger["mass_closure_error"] = float(closure["mass"].max())
    ledger["energy_closure_error"] = float(closure["energy"].max())

    warnings = []
    held = (D["flooded"] > 0) & (D["alpha_liquid"] > 10 * ALPHA_L_MIN)
    if held.any():
        held_mass = (np.where(held, D["alpha_liquid"], 0.0) * setup.rho_l * setup.grid.volume_m3).sum(1)
        warnings.append(f"flooding: the gas held the liquid up in {int(held.any(0).sum())} cells, at most "
                        f"{held_mass.max():.3g} kg at liquid fraction up to {D['alpha_liquid'][held].max():.3g} "
                        "(droplets at the 1 mm floor of Eq. 51 are carried by the gas until they grow)")
    if setup.liquid_solid_heat:
        warnings += _onda_warnings(setup, D)
    if D["alpha_gas_floored"].any():
        raise ModelRangeError(f"alpha_gas fell below {model.ALPHA_G_FLOOR} in cells "
                              f"{np.flatnonzero(D['alpha_gas_floored'].any(0)).tolist()}: the bed is clogged")
    metrics = _metrics(setup, ts, sol.event_times)
    solver = dict(method="BDF", rtol=setup.rtol, n_rhs=sol.n_rhs, n_jac=sol.n_jac, n_lu=sol.n_lu,
                  n_cells=setup.n_cells, n_states=setup.n_states)
    return Result(scene, setup, ts, profiles, sol.event_times, ledger, metrics, warnings, solver=solver)


def _onda_warnings(setup: BedSetup, D: dict) -> list[str]:
    """Where the melt's wetted area was taken outside Onda's fitted Reynolds range (toolkit.liquid_solid_heat)."""
    L = setup.rho_l * np.maximum(D["alpha_liquid"], 0.0) * D["liquid_speed_m_s"]
    a_t = setup.count * np.pi * D["diameter_m"] ** 2 / setup.grid.volume_m3
    wet = (L > 0) & (a_t > 0) & (D["liquid_solid_heat_W"] != 0)
    if not wet.any():
        return []
    mu = np.array([viscosity_nb(max(T, 1.0), *setup.viscosity) for T in D["T_liquid_K"][wet]])
    Re = L[wet] / (a_t[wet] * mu)
    lo, hi = ONDA_RANGES["Re_l"]
    out = np.mean((Re < lo) | (Re > hi))
    if out == 0:
        return []
    return [f"liquid-solid heat: Onda's wetted area taken at Re_l {Re.min():.3g}-{Re.max():.3g}, outside its fitted "
            f"[{lo:g}, {hi:g}] in {100 * out:.0f} % of the wetted cell outputs"]


def _metrics(setup: BedSetup, ts: dict, events: dict) -> dict:
    m = {}
    for j, layer in enumerate(setup.layers):
        key = f"layer_melted:{layer.label}"
        if key in events:
            onset, done = events[f"melt_onset:{layer.label}"], events[key]
            m[f"melt_onset_s:{layer.label}"] = onset
            m[f"half_melted_s:{layer.label}"] = events[f"half_melted:{layer.label}"]
            m[f"layer_melted_s:{layer.label}"] = done
            m[f"melting_duration_s:{layer.label}"] = done - onset
    if "liquid_at_outlet" in events:
        m["liquid_at_outlet_s"] = events["liquid_at_outlet"]
        m["liquid_in_bed_max_kg"] = float(ts["liquid_in_bed_kg"].max())
    if "p_probe_Pa" in ts:
        m["p_probe_base_Pa"] = float(ts["p_probe_Pa"][0])
        m["p_probe_base_mbar"] = float(ts["p_probe_mbar"][0])
        m["p_probe_max_mbar"] = float(ts["p_probe_mbar"].max())
        m["holdup_pressure_rise_max_Pa"] = float(ts["holdup_pressure_rise_Pa"].max())
    m["dp_bed_base_Pa"] = float(ts["dp_bed_Pa"][0])
    if setup.softening and "p_probe_Pa" in ts:
        m["p_probe_peak_time_s"] = float(ts["t_s"][int(np.argmax(ts["p_probe_mbar"]))])
        m["shrinkage_max"] = float(ts["shrinkage_max"].max())
    return m


# --------------------------------------------------------------------------- results folder


def write_results(result: Result, out_dir) -> Path:
    """Write the results folder of a run (docs/design.md §5).

    Files: ``summary.json`` (scene echo, model "bed1d", wall_time_s, sim_time_s,
    ledger with its closure errors, events, headline metrics, warnings),
    ``timeseries.csv`` (first column ``t_s``), ``profiles.csv`` (long format:
    t_s, z_m, quantity, value; not with ``outputs.fields = false``), summary last. Events that did not happen are null in
    JSON, other non-finite numbers "nan"/"inf" (toolkit.results); empty fields in CSV.

    Returns
    -------
    Path
        The folder.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # an event that did not happen, and a time computed from one, is "not reached" (null)
    events = {k: results.not_reached(v) for k, v in result.events.items()}
    metrics = {k: results.not_reached(v) if ("_s:" in k or k.endswith("_s")) else v
               for k, v in result.metrics.items()}
    results.write_timeseries(out, result.timeseries)
    prof = result.profiles
    if result.scene is None or result.scene.outputs.fields:
        with outdir.atomic_writer(out / "profiles.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t_s", "z_m", "quantity", "value"])
            for k, t in enumerate(prof["t_s"]):
                for q in PROFILE_QUANTITIES:
                    for z, v in zip(prof["z_m"], prof[q][k]):
                        w.writerow([_csv(t), _csv(z), q, _csv(v)])
    results.write_summary(
        out, scene=result.scene, model="bed1d", wall_time_s=result.wall_time_s, sim_time_s=result.sim_time_s,
        ledger=dict(result.ledger, energy_rel_error=result.ledger["energy_closure_error"],
                    mass_rel_error=result.ledger["mass_closure_error"]),
        metrics=metrics,
        extra=dict(ledger_errors=dict(mass=result.ledger["mass_closure_error"],
                                      energy=result.ledger["energy_closure_error"]),
                   events=events, solver=result.solver, warnings=result.warnings))
    return out


def _csv(v) -> str:
    v = float(v)
    return repr(v) if math.isfinite(v) else ""


__all__ = ["Result", "build_setup", "run_scene", "run_setup", "write_results"]
