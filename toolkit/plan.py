"""``cdmelt plan``: which physics a scene switches on, which model runs it, and why.

"Model no more than a scene needs" (docs/design.md): the plan reads a scene and
decides — melting law per solid class, whether the melt is its own Eulerian
phase, whether DEM contacts or chemistry are needed, the drag and Nusselt
closures, lumped or resolved particle (Biot number), with the numbers behind
each decision. The validation report prints it for every case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import contact, convection, derived
from .groups import lumped_biot_sphere, stefan

#: Lumped-capacitance criterion Bi = h R/(3 k) < 0.1 (e.g. Incropera & DeWitt §5.2).
LUMPED_BIOT_LIMIT = 0.1

#: Reactive solids (need the gasification chemistry, thesis Table 3.1).
REACTIVE_MATERIALS = frozenset({"msw", "coal"})

#: The substance the melt of each material becomes, and the substance of each fluid set.
MELT_SUBSTANCE = {"ice": "water", "wax": "wax_liquid", "msw": "slag_liquid", "slag": "slag_liquid"}
FLUID_SUBSTANCE = {"water_table_4_1": "water", "air_table_5_1": "air"}

#: Wall time per particle step [s] of the plan's cost estimate (an order of magnitude, not a
#: promise): the wall time over the steps of the finest-step lumped row and the 40-cell resolved row
#: of benchmarks/results/particle_speed_accuracy.csv (the resolved cost depends little on the cell
#: count below 160).
COST_S_PER_STEP = {"lumped": 9.5e-8, "resolved": 1.4e-4}

#: 1D bed: wall time per cell and simulated second [s / (cell s)] of the plan's cost estimate, from
#: the wax case of benchmarks/bench_bed1d.py (120 cells, 1500 s simulated); the implicit integrator's
#: cost grows roughly with cells x simulated time.
BED1D_S_PER_CELL_SECOND = 0.50 / (120 * 1500.0)

#: Models this version can run (the rest are planned and reported as not available).
AVAILABLE_MODELS = frozenset({"lumped", "resolved", "bed1d", "gasifier1d", "full"})


@dataclass
class Decision:
    topic: str
    choice: str
    why: str


@dataclass
class Plan:
    scene_name: str
    model: str
    model_available: bool
    decisions: list[Decision] = field(default_factory=list)
    numbers: dict = field(default_factory=dict)
    steps: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def add(self, topic: str, choice: str, why: str) -> None:
        self.decisions.append(Decision(topic, choice, why))

    def active_physics(self) -> dict[str, str]:
        """topic -> choice, for the report."""
        return {d.topic: d.choice for d in self.decisions}

    def text(self) -> str:
        lines = [f"scene {self.scene_name!r}: model {self.model}"
                 + ("" if self.model_available else " (not available in this version of cdmelt)")]
        width = max(len(d.topic) for d in self.decisions) if self.decisions else 0
        for d in self.decisions:
            lines.append(f"  {d.topic:<{width}}  {d.choice}  — {d.why}")
        if self.steps:
            lines.append("  steps: " + ", ".join(f"{k} = {v}" for k, v in self.steps.items()))
        if "estimated_wall_s" in self.numbers:
            lines.append(f"  estimated cost: about {self.numbers['estimated_wall_s']:.2g} s wall (to t_end_s), from "
                         "measured costs on a 2-core machine (benchmarks/results)")
        elif self.model_available is False:
            lines.append("  estimated cost: not estimated (model not in this version)")
        for w in self.warnings:
            lines.append(f"  warning: {w}")
        return "\n".join(lines)


def melting_law(scene, solid_class) -> str:
    """'inert', 'isothermal' or 'nonisothermal' for a solid class of a scene.

    A material with a melting range but no latent heat (the thesis gives none
    for MSW and slag) is 'inert' until the scene supplies ``latent_heat_J_kg``.
    """
    mat = derived.solid_material(scene, solid_class)
    if not mat.melts:
        return "inert"
    if scene.physics.melting_law != "auto":
        return scene.physics.melting_law
    return "isothermal" if mat.isothermal else "nonisothermal"


def heat_transfer_coefficient_W_m2K(scene, solid_class) -> tuple[float, float, float, float]:
    """(h, Nu, Re, Pr) of a solid class at its initial diameter in the scene's fluid; h is the models' own
    (`toolkit.convection`, with ``physics.nusselt_factor``), Nu = h d / k_f."""
    fl = derived.fluid_state(scene)
    d = solid_class.diameter_m
    Re, Pr = derived.particle_reynolds_prandtl(fl, d, scene.fluid.velocity_m_s)
    ph = scene.physics
    h = float(convection.particle_h_W_m2K(d, scene.fluid.velocity_m_s, fl.density_kg_m3, fl.viscosity_Pa_s,
                                          fl.conductivity_W_mK, Pr, ph.nusselt, ph.nusselt_constant,
                                          ph.nusselt_factor))
    return h, h * d / fl.conductivity_W_mK, Re, Pr


def make_plan(scene) -> Plan:
    """Decide the physics and the model of a scene (see the module docstring)."""
    laws = {s.name: melting_law(scene, s) for s in scene.solids}
    plan = Plan(scene_name=scene.scene.name, model="", model_available=False, warnings=list(scene.warnings))
    for s in scene.solids:
        mat = derived.solid_material(scene, s)
        law = laws[s.name]
        if law == "inert" and mat.T_solidus_K is not None:
            why = (f"melting range {mat.T_solidus_K}-{mat.T_liquidus_K} K but no latent heat (the thesis gives "
                   f"none for {s.material}): heats only until the scene sets latent_heat_J_kg")
        elif law == "inert":
            why = "no melting range: heats only (Eq. 33)"
        elif law == "isothermal":
            why = f"melts at one temperature {mat.T_solidus_K} K (§3.3.1)"
        else:
            why = (f"melts between {mat.T_solidus_K} and {mat.T_liquidus_K} K with the particle-enthalpy "
                   f"account, mode '{scene.physics.nonisothermal_mode}' (§3.3.2)")
        if law != "inert" and not scene.physics.latent_heat:
            why += "; latent heat switched OFF by the scene"
        plan.add(f"solid {s.name}", law, why)
        if derived.parcel_factor(s) > 1:
            plan.add(f"parcels {s.name}", f"N_p = {derived.parcel_factor(s):.3g}",
                     f"parcel diameter {derived.parcel_diameter_m(s):.4g} m; heat and melt rates on the "
                     "constituent particle, scaled by N_p (§5.3)")

    melting_classes = [s for s in scene.solids if laws[s.name] != "inert"]
    fluid_substance = FLUID_SUBSTANCE.get(scene.fluid.material, scene.fluid.material)
    melt_substances = {MELT_SUBSTANCE.get(s.material, s.material) for s in melting_classes}
    if scene.physics.liquid_phase != "auto":
        liquid = scene.physics.liquid_phase == "on"
        plan.add("liquid phase", "on" if liquid else "off", "set by the scene")
    elif not melting_classes:
        liquid = False
        plan.add("liquid phase", "off", "nothing melts")
    elif melt_substances == {fluid_substance}:
        liquid = False
        plan.add("liquid phase", "off", f"the melt is {fluid_substance}, the fluid itself: it joins the fluid "
                 "(two-phase, §3.2 assumption v)")
    else:
        liquid = True
        plan.add("liquid phase", "on", f"the melt ({', '.join(sorted(melt_substances))}) differs from the fluid "
                 f"({fluid_substance}): tracked as its own Eulerian phase (three-phase, §3.2.1)")

    reactive = sorted({s.material for s in scene.solids} & REACTIVE_MATERIALS)
    plan.add("chemistry", "on" if reactive else "off",
             f"reactive solids {reactive} (Table 3.1)" if reactive else "no reactive solids")

    if scene.physics.softening:
        soft = [s.name for s in scene.solids if s.softening is not None]
        plan.add("softening", "on", f"classes {soft} shrink under load between their onset and liquidus "
                 "(toolkit.softening; the full model's parcels by their contact radius under their contacts' load, "
                 "fullmodel.dem.softening; lifts a thesis assumption)")
    if scene.physics.liquid_solid_heat:
        plan.add("liquid-solid heat", "on", "Onda's wetted area, Ranz-Marshall in the melt (toolkit.liquid_solid_heat; "
                 "§3.2 assumption ii lifted)")
    if scene.physics.contact_conduction:
        plan.add("contact conduction", "on", "Batchelor-O'Brien through particle and wall contacts "
                 "(toolkit.contact_conduction)")
    if scene.physics.liquid_buoyancy:
        plan.add("liquid buoyancy", "on", "the melt's share of the pressure force on the particles (full model, "
                 "three fluids; fullmodel.coupling.liquid_forces)")

    n_particles = sum(s.count for s in scene.solids)
    dem = bool(scene.contacts)
    if dem:
        why = f"{n_particles} particles/parcels with {len(scene.contacts)} contact pairs"
    elif n_particles > 1:
        why = f"{n_particles} particles but no contact constants: they do not touch (e.g. §5.3 set far apart)"
    else:
        why = "a single particle: no collisions to resolve"
    plan.add("DEM contacts", "on" if dem else "off", why)

    drag = scene.physics.drag
    if drag == "auto":
        drag = "gidaspow" if liquid else "morsi_alexander"
    plan.add("drag", drag, "three-phase pairwise Gidaspow (§3.4.2)" if drag.startswith("gidaspow")
             else "spherical drag law for two-phase flow (§3.4.1)")

    # heat transfer and the lumped/resolved decision on the first melting class (else the first class)
    probe = melting_classes[0] if melting_classes else scene.solids[0]
    h, Nu, Re, Pr = heat_transfer_coefficient_W_m2K(scene, probe)
    mat = derived.solid_material(scene, probe)
    plan.add("Nusselt", scene.physics.nusselt, f"{probe.name}: Re = {Re:.4g}, Pr = {Pr:.3g}, Nu = {Nu:.4g}, "
             f"h = {h:.4g} W/m2K")
    plan.numbers.update(Re=Re, Pr=Pr, Nu=Nu, h_W_m2K=h)
    Bi = math.nan
    if mat.conductivity_W_mK:
        Bi = float(lumped_biot_sphere(h, probe.diameter_m / 2.0, mat.conductivity_W_mK))
        plan.numbers["Bi"] = Bi
    if mat.melts and mat.latent_heat_J_kg:
        dT = max(scene.fluid.T_K - mat.T_liquidus_K, 0.0)
        plan.numbers["Stefan"] = float(stefan(mat.cp_J_kgK, dT, mat.latent_heat_J_kg))
        plan.numbers["latent_over_sensible_range"] = (
            mat.latent_heat_J_kg / (mat.cp_J_kgK * (mat.T_liquidus_K - mat.T_solidus_K))
            if not mat.isothermal else math.inf)

    plan.model = _choose_model(scene, plan, Bi)
    plan.model_available = plan.model in AVAILABLE_MODELS
    if plan.model == "full" and scene.scene.kind == "gasifier":
        _full_gasifier_lines(plan)
    plan.steps.update(_steps(scene, plan.model))
    if plan.model in COST_S_PER_STEP:
        plan.numbers["estimated_wall_s"] = (COST_S_PER_STEP[plan.model] * plan.steps["n_steps"]
                                            * len(scene.solids))
    elif plan.model == "bed1d":
        plan.numbers["estimated_wall_s"] = BED1D_S_PER_CELL_SECOND * scene.numerics.bed_cells * scene.numerics.t_end_s
    return plan


def _full_gasifier_lines(plan: Plan) -> None:
    """What the full CFD-DEM gasifier switches on beyond the melting scenes (fullmodel.gasifier)."""
    plan.add("gas", "ideal gas, 8 species", "variable density p M(Y) / (R T) at the operating pressure, enthalpy "
             "sensible + formation (NASA-7), Wilke viscosity and mixture conductivity per cell")
    plan.add("gas kinetics", "laminar finite rate", "Table 6.2 in every cell, Strang-split around the fluid step "
             "(first order in dt: the fluid step is backward Euler); eddy dissipation off: the scene has no "
             "turbulence quantity")
    plan.add("particle heat and film", "wakao_kaguei", "Nu and Sh on the superficial slip, as the 1D gasifier's "
             "cohorts (the Nusselt line above is the scene's estimate); char rates kinetics + film diffusion in "
             "series (the thesis states kinetics alone)")
    plan.add("bed radiation", "effective conductivity", "Breitbach-Barthels between the particles of neighbouring "
             "cells, implicit (fullmodel.dem.radiation): the bed is optically thick on the grid, so a P1 field "
             "would solve the same diffusion with one more equation")


def _choose_model(scene, plan: Plan, Bi: float) -> str:
    kind, asked = scene.scene.kind, scene.scene.model
    if kind == "single_particle":
        if asked in ("lumped", "resolved"):
            plan.add("model", asked, f"set by the scene (Bi = {Bi:.3g})")
            return asked
        if asked != "auto":
            plan.add("model", asked, "set by the scene")
            return asked
        if math.isnan(Bi):
            plan.add("model", "lumped", "no solid conductivity given: the Biot number is unknown")
            return "lumped"
        if Bi < LUMPED_BIOT_LIMIT:
            plan.add("model", "lumped", f"Bi = hR/(3k) = {Bi:.3g} < {LUMPED_BIOT_LIMIT}: uniform temperature holds")
            return "lumped"
        plan.add("model", "resolved", f"Bi = hR/(3k) = {Bi:.3g} >= {LUMPED_BIOT_LIMIT}: intra-particle "
                 "conduction matters (thesis §3.2 assumption iii does not hold)")
        return "resolved"
    if kind == "packed_bed":
        model = asked if asked != "auto" else ("bed1d" if scene.bed is not None else "full")
        plan.add("model", model, "set by the scene" if asked != "auto" else
                 ("layers along one axis: the 1D bed answers pressure drop and melting time" if model == "bed1d"
                  else "no [bed] layers: the full CFD-DEM model"))
        return model
    model = "gasifier1d" if asked == "auto" else asked
    plan.add("model", model, "counter-current shaft with chemistry")
    return model


def _steps(scene, model: str) -> dict:
    n = scene.numerics
    steps = {"t_end_s": n.t_end_s, "dt_s": n.dt_s, "n_steps": int(math.ceil(n.t_end_s / n.dt_s))}
    if model == "resolved":
        steps["radial_cells"] = n.resolved_cells
        steps["dt_s"] = n.resolved_dt_s
        steps["n_steps"] = int(math.ceil(n.t_end_s / n.resolved_dt_s))
    if model == "bed1d":
        steps["bed_cells"] = n.bed_cells
    if scene.dem is not None:
        steps["dem_dt_s"] = scene.dem.dt_s
        t_min = math.inf
        for c in scene.contacts:
            masses = [math.inf if p == "wall" else derived.particle_mass_kg(scene, scene.solid_class(p))
                      for p in c.pair]
            t = float(contact.collision_time_s(c.spring_N_m, float(contact.reduced_mass_kg(*masses)),
                                               c.restitution))
            t_min = min(t_min, t)
        if math.isfinite(t_min):
            steps["min_collision_time_s"] = float(f"{t_min:.4g}")
            steps["dem_steps_per_collision"] = float(f"{t_min / scene.dem.dt_s:.3g}")
    if scene.grid is not None:
        d_max = max(derived.parcel_diameter_m(s) for s in scene.solids)
        steps["cell_to_particle_ratio"] = float(f"{scene.grid.cell_size_m / d_max:.3g}")
    return steps
