"""Particle-fluid heat in the full model (`physics.particle_heat`, fullmodel.driver): the explicit
exchange and its limit, the implicit one, their agreement and order in the fluid step.

Case: one glass parcel (N_p = 3 of 11 mm, inert) held in a 30 mm cell of air at 363.15 K rising at
0.6 m/s (the wax-parcel box of tests/test_fullmodel_three_fluid.py, one fluid phase). The air in its
cell holds alpha rho c_p V = 0.0254 J/K; the parcel's conductance G = h pi d^2 N_p is 0.0254 J/K per
0.84 s, so the explicit exchange takes more than the cell holds beyond a 0.84 s step.
"""

from pathlib import Path

import numpy as np
import pytest

from cdmelt.fullmodel import driver
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
BOX = ["geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]", "geometry.flow_axis=z", "grid.cell_size_m=0.03",
       "grid.kernel=cell", "scene.model=full", "numerics.t_end_s=100", "dem.dt_s=1e-3",
       "solids.wax.position_m=[0.045,0.015,0.165]", "solids.wax.material=glass", "physics.drag=gidaspow",
       "physics.liquid_phase=off"]
T_END_S = 4.0


def heated(dt_s: float, heat: str):
    run = driver.FullRun(load_scene(CASES / "wax_parcel.toml", BOX + [f"numerics.dt_s={dt_s}",
                                                                      f"physics.particle_heat={heat}"]),
                         packing_cache=None)
    for _ in range(int(round(T_END_S / dt_s))):
        run.step()
    return run


def test_explicit_heat_beyond_the_cells_capacity_stops_naming_the_cell():
    with pytest.raises(ConfigError, match=r"particle_heat = 'explicit': in cell \(1, 0, 5\).*allowed < 1.*"
                                          r"fluid step below 0.8"):
        heated(1.0, "explicit")


def test_implicit_heat_is_first_order_and_meets_the_explicit_one():
    """Parcel temperature after 4 s: the implicit exchange converges at first order in the fluid step
    (successive differences halve) to where the explicit one (stable at 0.125 s) goes; ledgers to
    round-off with the pending heat and melt counted."""
    runs = {dt: heated(dt, "implicit") for dt in (1.0, 0.5, 0.25, 0.125)}
    T = np.array([r.particles.T_K[0] for r in runs.values()])
    assert T[-1] > 318.15 + 1.0                                  # it heats: 318.15 K -> about 319.5 K
    steps = -np.diff(T)
    np.testing.assert_allclose(steps[:-1] / steps[1:], 2.0, rtol=0.05)
    explicit = heated(0.125, "explicit").particles.T_K[0]
    assert abs(explicit - T[-1]) < 0.1 * abs(T[0] - T[-1])
    for r in runs.values():
        assert r.ledger.closure("energy_J")["relative_error"] < 1e-14
        assert r.ledger.closure("mass_kg")["relative_error"] < 1e-14
