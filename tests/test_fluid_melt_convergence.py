"""A melting three-fluid step converges (fullmodel/fluids/particle_drag.py `push_is_lo`).

The liquid's face particle drag and force take the donor cell upstream of the push on the liquid,
-dp/dn + rho_l g_n. Taken upstream of the iterate's velocity instead, a face above a wet cell under a
dry one has no fixed point (wet donor: it drains; dry donor: K at ALPHA_Q_MIN stops it; at rest: wet
again), and a melting step ends unconverged after 2 x max_outer outer iterations.
"""

from pathlib import Path

import numpy as np

from cdmelt.fullmodel import driver
from cdmelt.fullmodel.fluids.particle_drag import push_is_lo
from cdmelt.fullmodel.grid import Grid
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"
BOX = ["geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]", "geometry.flow_axis=z", "grid.cell_size_m=0.03",
       "grid.kernel=cell", "scene.model=full", "numerics.t_end_s=100", "dem.dt_s=1e-3",
       "solids.wax.position_m=[0.045,0.015,0.165]", "numerics.dt_s=1.0", "solids.wax.T_initial_K=321"]
G = 9.81


def test_push_donor_is_upstream_of_pressure_and_gravity_not_of_velocity():
    """Column of 4 cells, h = 0.1 m, wax-like rho = 900 kg/m^3 under g = -9.81 m/s^2. Interior faces:
    push = -(p_hi - p_lo)/h + rho g_z. p = (0, 0, 0, 0): push = -8829 N/m^3 < 0, donor the upper cell
    whatever the velocity's sign. p = (3000, 1000, 0, 0) Pa: faces 1, 2 have -dp/h = 20000 and 10000 N/m^3,
    push = +11171, +1171 > 0 (donor the lower cell); face 3 has push < 0. Where push is 0 (g = 0,
    uniform p) the velocity decides, and at rest the side holding more liquid."""
    grid = Grid(shape=(1, 1, 4), lengths_m=(0.1, 0.1, 0.4))
    alpha = np.array([0.0, 0.3, 0.0, 0.0]).reshape(1, 1, 4)
    up = np.full((1, 1, 5), 1e-3)
    flat = push_is_lo(grid, p_Pa=np.zeros((1, 1, 4)), rho_kg_m3=900.0, gravity_m_s2=(0.0, 0.0, -G),
                      alpha=alpha, vel_axis=up, axis=2)
    assert not flat[0, 0, 1:4].any()
    p = np.array([3000.0, 1000.0, 0.0, 0.0]).reshape(1, 1, 4)
    driven = push_is_lo(grid, p_Pa=p, rho_kg_m3=900.0, gravity_m_s2=(0.0, 0.0, -G), alpha=alpha,
                        vel_axis=-up, axis=2)
    assert driven[0, 0, 1] and driven[0, 0, 2] and not driven[0, 0, 3]
    rest = push_is_lo(grid, p_Pa=np.zeros((1, 1, 4)), rho_kg_m3=900.0, gravity_m_s2=(0.0, 0.0, 0.0), alpha=alpha,
                      vel_axis=np.array([0.0, 1e-3, 0.0, 0.0, 0.0]).reshape(1, 1, 5), axis=2)
    assert rest[0, 0, 1] and rest[0, 0, 2]  # face 1: upstream of u > 0 (the dry cell); face 2 at rest: the wet one


def test_melting_three_fluid_steps_converge_within_max_outer():
    """The first four fluid steps of a melting wax parcel (liquid in one cell of a dry column, draining)
    converge in the plain outer iterations, below max_outer, to the solver's tol (with the donor cell
    upstream of the velocity they end unconverged; with relax_alpha = 1, steps 3 and 4 end unconverged
    on a trace of melt carried up by the gas)."""
    run = driver.FullRun(load_scene(CASES / "wax_parcel.toml", BOX), packing_cache=None)
    reports = []
    for _ in range(4):
        run.step()
        reports.append(run.last_report)
    assert run.s.state.fields[1].alpha.max() > 1e-3  # melt is present
    s = run.s.solver.settings
    for r in reports:
        assert r.converged and r.outer_iterations < s.max_outer
        assert r.momentum_residual < s.tol
