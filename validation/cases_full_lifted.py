"""The full model's lifted assumptions, each switch off and on on the same mesh: contact conduction in a small
floating ice bed, liquid-solid heat and the liquid's pressure force on a fixed wax parcel.

Two sweeps run the five runs through the sweep engine (:func:`validation.studies.run_study`), one scene each:

- ``sweeps/ice_bed_floating_contact_conduction.toml``: 12 spheres of the floating ice bed at 272.5 K for 2 s,
  contact conduction off and on (walls of 2 W/(m K), ASSUMED, at the water's inlet temperature);
- ``sweeps/wax_parcel_liquid_switches.toml``: the parcel N_p = 3 at 321 K in rising 363.15 K air for 10 s,
  off, liquid-solid heat on, the liquid's pressure force (``physics.liquid_buoyancy``) on.

What each run's table row holds is read from its ``summary.json`` (:func:`switch_runs`). The checks: every
run's ledger closes; contact conduction moves heat, and between particles it only passes heat on (the net
contact heat into the particles is the walls'); liquid-solid heat moves heat from the melt into the parcel
and melts more of it; the liquid's pressure force on a fixed parcel changes nothing thermal.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from .registry import CaseResult, Table, case, check_below, check_rel, check_true, reported
from .studies import SWEEPS, StudyCase, run_study

#: (scene name in the table, sweep file, {case label: the switch it turns on})
SWEEP_RUNS = (("ice bed", "ice_bed_floating_contact_conduction.toml",
               {"off": "off", "contact_conduction": "contact conduction"}),
              ("wax parcel", "wax_parcel_liquid_switches.toml",
               {"off": "off", "liquid_solid_heat": "liquid-solid heat", "liquid_buoyancy": "liquid buoyancy"}))

#: The full-model cases' required ledger closure (relative, worst step): the one-fluid ice runs close to
#: round-off; with three fluids the closure error is the fluid scheme's own defect (unconverged primary
#: continuity at ``numerics.fluid_tol``, alpha clipping, the alpha floor's energy), well below this.
LEDGER_TOL = 1e-6
#: Relative agreement asked of two sums of the same heat taken in different orders (round-off).
ROUND_OFF = 1e-9


class SwitchRun(NamedTuple):
    """One row of the switches' table (its headers: `SWITCH_COLUMNS`); energies in J, masses in kg."""

    scene: str
    switch: str
    melted_kg: float
    particle_energy_J: float
    liquid_solid_J: float
    contact_gross_J: float
    contact_net_J: float
    wall_J: float
    energy_closure_max: float
    mass_closure_max: float


SWITCH_COLUMNS = ("scene", "switch on", "solid melted [kg]", "particles' energy at the end [J]",
                  "liquid-solid heat into the particles [J]", "contact heat, summed magnitudes [J]",
                  "contact heat, net [J]", "heat from the walls [J]", "ledger energy, worst rel. error",
                  "ledger mass, worst rel. error")


def switch_row(scene: str, switch: str, c: StudyCase) -> SwitchRun:
    """The table row of one finished full-model case from its ``summary.json``."""
    s = c.summary
    ledger = s["ledger"]
    lifted = s["lifted_heat_J"]
    wall = ledger["flows"].get("wall_conduction", {}).get("energy_J", 0.0)
    return SwitchRun(scene, switch, c.metric("packed_bed_mass_initial_kg") - c.metric("packed_bed_mass_final_kg"),
                     float(ledger["stored"]["particles"]["energy_J"]), float(lifted["liquid_solid"]),
                     float(lifted["contact_gross"]), float(lifted["contact"]), float(wall),
                     float(ledger["max_relative_error"]["energy_J"]), float(ledger["max_relative_error"]["mass_kg"]))


def switch_runs(out: str | Path) -> list[tuple[SwitchRun, StudyCase]]:
    """Run both sweeps into ``out/<sweep file's stem>/`` (finished cases skipped); returns each run's table
    row with its case, in the sweeps' order."""
    runs = []
    for scene, sweep_file, switches in SWEEP_RUNS:
        folder = Path(out) / Path(sweep_file).stem
        for c in run_study(SWEEPS / sweep_file, folder, fixed=("outputs.fields=false",)):
            runs.append((switch_row(scene, switches[c.label], c), c))
    return runs


def markdown_table(rows: list[SwitchRun]) -> list[str]:
    """The rows as a Markdown table (header, rule, one line per run)."""
    lines = ["| " + " | ".join(SWITCH_COLUMNS) + " |", "|" + "---|" * len(SWITCH_COLUMNS)]
    lines += [f"| {r.scene} | {r.switch} | {r.melted_kg:.6g} | {r.particle_energy_J:.8g} | {r.liquid_solid_J:.4g} "
              f"| {r.contact_gross_J:.4g} | {r.contact_net_J:.4g} | {r.wall_J:.4g} | {r.energy_closure_max:.2g} "
              f"| {r.mass_closure_max:.2g} |" for r in rows]
    return lines


@case("full_lifted_switches", "Full model: what each lifted assumption changes (contact conduction on a small "
      "floating ice bed; liquid-solid heat and the liquid's pressure force on a fixed wax parcel)",
      scenes=("ice_bed_floating.toml", "wax_parcel.toml"), models=("full",))
def full_lifted_switches(out: Path) -> CaseResult:
    res = CaseResult("full_lifted_switches", "Full model: the lifted assumptions switched off and on, one at a time")
    res.setup = ("Five short full-model runs, each switch on alone against its scene's run with all off (same mesh "
                 "and packing): 12 spheres of the floating ice bed at 272.5 K in 303.15 K water for 2 s, contact "
                 "conduction with walls of 2 W/(m K) (ASSUMED) at the water's inlet temperature (sweep "
                 "ice_bed_floating_contact_conduction.toml); the fixed wax parcel N_p = 3 at 321 K in rising "
                 "363.15 K air for 10 s on a 3 x 1 x 10 cell column, liquid-solid heat or the liquid's pressure "
                 "force on (sweep wax_parcel_liquid_switches.toml). Folders and sweep.csv of each sweep here.")
    runs = switch_runs(out)
    rows = [r for r, _ in runs]
    by = {(r.scene, r.switch): r for r in rows}
    for r, c in runs:
        name = f"{r.scene}, {r.switch}"
        res.wall_s[f"full {name}"] = float(c.summary["wall_time_s"])
        res.ledger[f"full {name}"] = r.energy_closure_max
        for q, v in (("energy", r.energy_closure_max), ("mass", r.mass_closure_max)):
            res.checks.append(check_below(f"{q} ledger closure, worst step ({name})", "full", v, LEDGER_TOL,
                                          "stored change = inflow - outflow (+ heat from the walls)",
                                          "required closure of the full-model cases: 1e-6 relative"))
        if r.scene == "wax parcel":
            error = float(c.summary["ledger"]["closure"]["energy_J"]["error"])
            defect = float(c.summary["fluid_scheme_defects"]["energy_J"])
            res.checks.append(check_rel(f"energy closure error = the fluid scheme's defect [J] ({name})", "full",
                                        error, defect, 1e-6, "the three-fluid solver's reported defects, summed",
                                        "the parcel's closure is the scheme's own defect, not lost heat"))
    off, on = by[("ice bed", "off")], by[("ice bed", "contact conduction")]
    res.checks.append(check_true("contact heat into the ice, summed magnitudes [J]", "full", on.contact_gross_J,
                                 on.contact_gross_J > 0 and off.contact_gross_J == 0, "> 0 (0 with the switch off)",
                                 "the walls are warmer than the ice (303.15 vs 272.5 K)"))
    res.checks.append(check_true("heat from the walls [J]", "full", on.wall_J, on.wall_J > 0, "> 0",
                                 "the walls are warmer than the ice"))
    res.checks.append(check_rel("net contact heat into the ice = heat from the walls [J]", "full", on.contact_net_J,
                                on.wall_J, ROUND_OFF, "the ledger's wall_conduction flow",
                                "a contact between two particles gives one what it takes from the other"))
    res.checks.append(reported("the ice's energy gain over the off run [J]", "full",
                               on.particle_energy_J - off.particle_energy_J, "heat from the walls", on.wall_J,
                               note="not equal: the water's heat to the ice and the melt leaving it change too"))
    off, lsh, buoy = (by[("wax parcel", k)] for k in ("off", "liquid-solid heat", "liquid buoyancy"))
    res.checks.append(check_true("liquid-solid heat into the parcel [J]", "full", lsh.liquid_solid_J,
                                 lsh.liquid_solid_J > 0 and off.liquid_solid_J == 0, "> 0 (0 with the switch off)",
                                 "the melt is heated by the 363.15 K air above the parcel's melting range"))
    res.checks.append(check_true("solid melted, liquid-solid heat on minus off [kg]", "full",
                                 lsh.melted_kg - off.melted_kg, lsh.melted_kg > off.melted_kg, "> 0",
                                 "the heat the melt gives the parcel melts more of it"))
    same = buoy.melted_kg == off.melted_kg and buoy.particle_energy_J == off.particle_energy_J
    res.checks.append(check_true("liquid buoyancy on minus off: particles' energy at the end [J]", "full",
                                 buoy.particle_energy_J - off.particle_energy_J, same,
                                 "= 0, melted mass too (bitwise)",
                                 "the force acts on the particles only (no reaction in the fluids: "
                                 "coupling.liquid_forces) and a fixed parcel does not move"))
    res.notes.append("The wax parcel's worst energy closure is the three-fluid scheme's own defect (its closure "
                     "error equals the defects the solver reports, checked above); the ice runs have one fluid and "
                     "close to round-off. The ice gains more energy with contact conduction than the walls give it "
                     "(reported above): the extra melt leaves it with its energy and the water's heat to the warmer "
                     "ice changes, so the two are not meant to be equal.")
    res.tables.append(Table("What each switch changes", list(SWITCH_COLUMNS), [list(r) for r in rows]))
    return res


__all__ = ["SWEEP_RUNS", "SWITCH_COLUMNS", "SwitchRun", "switch_row", "switch_runs", "markdown_table",
           "full_lifted_switches"]
