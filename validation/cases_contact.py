"""Contact-law cases: restitution and collision time recovered, and the stability map over dt/t_coll."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cdmelt.toolkit import contact
from cdmelt.toolkit.errors import SolverDivergedError

from .plotting import figure, save
from .registry import CaseResult, case, check_rel

#: Ice spheres of thesis Table 4.2: 26.2 mm, 920 kg/m3, K = 200 N/m.
ICE_MASS_KG = 920.0 * np.pi / 6.0 * 0.0262**3
SPRING_N_M = 200.0


@case("contact_law", "Linear spring-dashpot: restitution, collision time and the DEM-step stability map",
      models=("cdmelt.toolkit.contact",))
def contact_law(out: Path) -> CaseResult:
    res = CaseResult("contact_law", "Linear spring-dashpot: restitution, collision time and the DEM-step "
                     "stability map")
    res.setup = ("Two 26.2 mm ice spheres (Table 4.2, K = 200 N/m) collide head-on at 0.1 m/s; integrated "
                 "with the DEM's velocity-Verlet scheme at 200 steps per collision, then swept over "
                 "steps per collision for the stability map.")
    m12 = float(contact.reduced_mass_kg(ICE_MASS_KG, ICE_MASS_KG))
    for eta in (0.3, 0.6, 0.8, 0.9):
        t_coll = float(contact.collision_time_s(SPRING_N_M, m12, eta))
        hit = contact.integrate_head_on_collision(ICE_MASS_KG, ICE_MASS_KG, SPRING_N_M, eta, 0.1, t_coll / 200)
        res.checks.append(check_rel(f"restitution (eta = {eta})", "cdmelt.toolkit.contact", hit.restitution, eta, 5e-3,
                                    "the eta given (Eq. 23)", "required: within 0.5 %"))
        res.checks.append(check_rel(f"contact duration [s] (eta = {eta})", "cdmelt.toolkit.contact",
                                    hit.contact_duration_s, t_coll, 1e-2, "Eq. 25", "one step in 200 is 0.5 %"))
    steps = [1.5, 2, 3, 4, 5, 8, 15, 30]
    fig, ax = figure()
    for eta in (0.3, 0.6, 0.8, 0.9):
        t_coll = float(contact.collision_time_s(SPRING_N_M, m12, eta))
        errs = []
        for n in steps:
            try:
                hit = contact.integrate_head_on_collision(ICE_MASS_KG, ICE_MASS_KG, SPRING_N_M, eta, 0.1, t_coll / n)
                err = abs(hit.restitution - eta) / eta
                outcome = "accurate (< 1 %)" if err < 0.01 else ("inaccurate" if np.isfinite(err) else "diverged")
            except SolverDivergedError:
                err, outcome = np.nan, "diverged"
            errs.append(err)
            res.stability.append({"sweep": "steps per collision (t_coll/dt)", "x": n, "y": eta, "outcome": outcome,
                                  "value": err})
        ax.loglog(steps, errs, "o-", label=f"eta = {eta}")
    ax.axvline(contact.MIN_STEPS_PER_COLLISION, color="r", ls="--", lw=0.8, label="hard limit")
    ax.axvline(contact.RECOMMENDED_STEPS_PER_COLLISION, color="g", ls="--", lw=0.8, label="thesis: 15")
    ax.set_xlabel("DEM steps per collision, t_coll / dt")
    ax.set_ylabel("relative restitution error")
    ax.legend(fontsize=7)
    res.plots.append(save(fig, out, "restitution_vs_steps.png"))
    return res
