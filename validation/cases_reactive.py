"""Reactive single-particle case: the life of a sample MSW particle (thesis Fig. 6.2) in a stated gas."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from cdmelt.reduced import reactive
from cdmelt.toolkit import refdata
from cdmelt.toolkit import particle_laws as pl

from .plotting import figure, save
from .registry import CaseResult, case, check_abs, check_below, check_true, reported

#: ASSUMED gas history: the thesis gives none for Fig. 6.2 (see tests/test_reactive_particle.py).
GAS = {"O2": 0.05, "H2O": 0.20, "CO2": 0.10, "N2": 0.65}
SETUP = reactive.ReactiveSetup(particle_class="msw", diameter_m=0.03, T0_K=300.0, schedule_t_s=(0.0,),
                               schedule_T_K=(1700.0,), X=GAS, p_Pa=101325.0, slip_m_s=5.0,
                               nusselt="ranz_marshall", dt_s=0.25, t_end_s=5000.0)

_SHADE = {"vaporization": "tab:blue", "devolatilization": "tab:orange", "surface_reactions": "tab:red",
          "inert_heating": "tab:gray", "combustion_melting": "tab:purple"}


@case("msw_particle_life", "Life of a sample MSW particle: drying, devolatilization, char, combustion-melting",
      models=("cdmelt.reduced.reactive",))
def msw_particle_life(out: Path) -> CaseResult:
    title = "Life of a sample MSW particle: drying, devolatilization, char, combustion-melting"
    res = CaseResult("msw_particle_life", title)
    res.setup = ("30 mm MSW particle (Table 6.1 as received) from 300 K in a prescribed gas of 1700 K, 5 % O2, "
                 "20 % H2O, 10 % CO2, N2, 1 atm, 5 m/s slip, Ranz-Marshall, dt 0.25 s. The gas history is "
                 "ASSUMED (the thesis gives none for Fig. 6.2); f_h = 1 and latent heat 458 kJ/kg ASSUMED; "
                 "kinetics alone (no film limit), as the thesis.")
    t0 = time.perf_counter()
    r = reactive.integrate(SETUP)
    res.wall_s["cdmelt.reduced.reactive"] = time.perf_counter() - t0
    res.ledger["cdmelt.reduced.reactive"] = r.energy_closure
    stated = refdata.stated("msw_sample_removal_temperature_K")
    res.checks.append(check_abs("removal temperature [K]", "cdmelt.reduced.reactive", r.T_removed_K, stated.value, 1.0, "K",
                                f"thesis §{stated.section}: removed at 1517 K (stated_results.csv)",
                                "Eq. 42 geometry: 1421 + (1 - 0.05^(1/3)) 152 = 1517.0 K; whole kelvins"))
    seq = r.law_sequence()
    want = ["vaporization", "devolatilization", "surface_reactions", "combustion_melting"]
    res.checks.append(check_true("law sequence (number of laws)", "cdmelt.reduced.reactive", len(seq), seq == want,
                                 " -> ".join(want), "thesis Fig. 3.2 / Fig. 6.2", "got " + " -> ".join(seq)))
    res.checks.append(check_below("energy ledger closure", "cdmelt.reduced.reactive", r.energy_closure, 1e-9,
                                  "H_end + melt enthalpy - H_0 = heat from gas - gas enthalpy (particle_laws)"))
    res.checks.append(check_below("element ledger closure (C, H, O, N)", "cdmelt.reduced.reactive", r.element_closure,
                                  1e-9, "particle + melt + exchanged gas"))
    for label, value in (("drying end", r.t_drying_end_s), ("devolatilization end", r.t_devolatilization_end_s),
                         ("solidus reached", r.t_solidus_s), ("char burnout", r.t_char_burnout_s),
                         ("removal", r.t_removed_s)):
        res.checks.append(reported(f"time of {label} [s]", "cdmelt.reduced.reactive", value,
                                   "no digitised data (Fig. 6.2); depends on the assumed gas history"))
    c = r.columns
    fig, (ax1, ax2) = figure(ncols=2)
    laws = c["law"][1:].astype(int)
    edges = np.flatnonzero(np.diff(laws)) + 1
    for a, b in zip(np.r_[0, edges], np.r_[edges, laws.size]):
        name = r.law_names[laws[a]]
        for ax in (ax1, ax2):
            ax.axvspan(c["t_s"][a], c["t_s"][b], color=_SHADE[name], alpha=0.12, lw=0)
    ax1.plot(c["t_s"], c["T_K"], "k", label="particle")
    ax1.axhline(pl.particle_class("msw").T_solidus_K, color="0.6", label="solidus")
    ax1.set_xlabel("t [s]"), ax1.set_ylabel("T [K]"), ax1.legend()
    for key in ("mass_kg", "m_water_kg", "m_volatile_kg", "m_char_kg", "m_ash_kg"):
        ax2.plot(c["t_s"], c[key] * 1e3, label=key.replace("_kg", "").replace("m_", ""))
    ax2.set_xlabel("t [s]"), ax2.set_ylabel("mass [g]"), ax2.legend()
    res.plots.append(save(fig, out, "msw_particle_life.png"))
    res.notes.append("Shaded: active law (blue drying, orange devolatilization, red char, purple "
                     "combustion-melting). The removal temperature is Eq. 42 geometry, not a fit.")
    return res
