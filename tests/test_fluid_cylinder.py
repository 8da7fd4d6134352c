"""A vertical cylinder cut from the box by a cell mask: no flow in or into the masked cells."""
import numpy as np

from cdmelt.fullmodel.fluids import Coupling, FlowState, FluidPhase, FluidSolver
from cdmelt.fullmodel.fluids.momentum import to_faces
from cdmelt.fullmodel.fluids.pressure import volume_imbalance
from cdmelt.fullmodel.grid import Grid, Patch, cylinder_mask

WATER = FluidPhase("water", rho_kg_m3=998.2, mu_Pa_s=1.0e-3, cp_J_kgK=4182.0, k_W_mK=0.6)


def test_masked_cylinder_has_no_flow_in_solid_cells():
    box = Grid((10, 10, 6), (0.1, 0.1, 0.12))
    mask = cylinder_mask(box, 0.09, axis=2)
    grid = Grid(box.shape, box.lengths_m, patches={"z-": Patch("inlet", velocity_m_s=0.01, T_K=300.0),
                                                   "z+": Patch("outlet")}, solid_mask=mask)
    assert 0 < mask.sum() < mask.size and not mask[5, 5, 0] and mask[0, 0, 0]
    rng = np.random.default_rng(1)
    alpha_s = rng.uniform(0.0, 0.5, grid.shape)
    state = FlowState.at_rest(grid, [WATER], [1.0 - alpha_s], 300.0)
    c = Coupling.none(grid, alpha_s=alpha_s, K_kg_m3s=1e3 * alpha_s)
    solver = FluidSolver(grid)
    for _ in range(2):
        solver.step(state, [c], 0.1)
    f = state.fields[0]
    for a in range(3):
        touches_solid = to_faces(mask.astype(float), a) > 0
        assert np.all(f.vel_m_s[a][touches_solid] == 0.0)
    assert np.all(f.alpha[mask] == 0.0)
    w_top = f.vel_m_s[2][:, :, -1]
    assert np.all(w_top[~mask[:, :, -1]] > 0)  # all the open outlet cells carry the flow out
    # the inflow through the open inlet faces leaves through the outlet
    A = grid.face_area_m2(2)
    q_in = np.sum(to_faces(f.alpha, 2)[:, :, 0] * f.vel_m_s[2][:, :, 0]) * A
    q_out = np.sum(to_faces(f.alpha, 2)[:, :, -1] * f.vel_m_s[2][:, :, -1]) * A
    assert q_in > 0 and abs(q_out - q_in) < 1e-12 * q_in
    imbalance = volume_imbalance(grid, [f.alpha], [f.alpha], [f.vel_m_s], [np.zeros(grid.shape)], 0.1)
    assert np.max(np.abs(imbalance)) < 1e-12 * q_in
