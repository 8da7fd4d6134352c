"""Drag coefficient, heat conductance, fluid sampling and the coupling fields by hand."""
import math

import numpy as np
import pytest

from cdmelt.fullmodel.coupling import CellSources, FluidAtParticles, ParticleExchange, build_coupling, fluid_at_particles
from cdmelt.fullmodel.coupling import make_kernel
from cdmelt.fullmodel.dem import Particles
from cdmelt.fullmodel.fluids import FlowState, FluidPhase
from cdmelt.fullmodel.grid import T_REF_K, Grid
from cdmelt.toolkit.convection import NU_CONSTANT, particle_h_W_m2K_nb
from cdmelt.toolkit.correlations import NUSSELT_ID
from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError, ModelRangeError

# thesis Table 4.1: water at 299.15 K, ice
RHO_W, MU_W, CP_W, K_W = 995.67, 800.82e-6, 4180.0, 0.62
RHO_ICE, D_ICE = 920.0, 0.036


def _fluid(u, alpha_f=1.0, T_K=299.15):
    u = np.atleast_2d(np.asarray(u, float))
    n = u.shape[0]
    return FluidAtParticles(u_m_s=u, T_K=np.full(n, T_K), alpha_f=np.full(n, alpha_f), rho_kg_m3=RHO_W,
                            mu_Pa_s=MU_W, cp_J_kgK=CP_W, k_W_mK=K_W)


def _ice(n_p=1.0, v=(0.0, 0.0, 0.0), d=D_ICE):
    p = Particles()
    p.add([[0.05, 0.05, 0.05]], d, RHO_ICE, 0, n_p=n_p, v_m_s=[v])
    return p


@pytest.mark.parametrize("n_p", [1.0, 3.0])
def test_morsi_alexander_drag_by_hand(n_p):
    # 36 mm ice sphere at the thesis's 0.06 m/s: Re = 995.67 * 0.06 * 0.036 / 800.82e-6
    # = 2685.6, Table 3.2 row 1000-5000: C_d = 0.357 + 148.62/Re - 47500/Re^2 = 0.40575;
    # F = 1/2 rho C_d (pi d^2/4) |slip| slip, so c = 1/2 rho C_d pi d^2/4 |slip| per constituent.
    Re = RHO_W * 0.06 * D_ICE / MU_W
    assert Re == pytest.approx(2685.6, rel=1e-4)
    Cd = 0.357 + 148.62 / Re - 47500.0 / Re**2
    assert Cd == pytest.approx(0.40575, rel=1e-4)
    expected = n_p * 0.5 * RHO_W * Cd * math.pi * D_ICE**2 / 4 * 0.06
    ex = ParticleExchange("morsi_alexander")
    # slip is fluid minus particle: the same c for a still sphere in a 0.06 m/s flow and
    # a sphere moving at -0.06 m/s... and at +0.02 in a 0.08 m/s flow
    for v, u in (((0, 0, 0), (0.06, 0, 0)), ((0, 0, -0.06), (0, 0, 0)), ((0, 0.02, 0), (0, 0.08, 0))):
        c = ex.drag_coefficient_kg_s(_ice(n_p, v), _fluid(u))
        assert c[0] == pytest.approx(expected, rel=1e-12)
    # no slip: the Stokes limit 3 pi mu d per constituent
    c0 = ex.drag_coefficient_kg_s(_ice(n_p), _fluid((0, 0, 0)))
    assert c0[0] == pytest.approx(n_p * 3 * math.pi * MU_W * D_ICE, rel=1e-14)


def test_gidaspow_drag_by_hand_is_the_volume_share_of_K():
    # alpha_f = 0.45 <= 0.8: Ergun branch (Eq. 50), K = 150 a_s^2 mu/(a_f d^2) + 1.75 a_s rho |slip|/d;
    # the particle takes c = K V_p / alpha_s; alpha_f = 0.9: Wen-Yu (Eq. 48-49)
    slip, d = 0.01, 0.005
    ex = ParticleExchange("gidaspow")
    V = math.pi * d**3 / 6
    for a_f in (0.45, 0.9):
        a_s = 1 - a_f
        if a_f <= 0.8:
            K = 150 * a_s**2 * MU_W / (a_f * d**2) + 1.75 * a_s * RHO_W * slip / d
        else:
            Re = RHO_W * d * slip / MU_W
            Cd = 24 / (a_f * Re) * (1 + 0.15 * (a_f * Re) ** 0.687)
            K = 0.75 * Cd * a_s * a_f * RHO_W * slip / d * a_f**-2.65
        c = ex.drag_coefficient_kg_s(_ice(d=d), _fluid((0, 0, slip), alpha_f=a_f))
        assert c[0] == pytest.approx(K * V / a_s, rel=1e-12)
    with pytest.raises(ModelRangeError, match="alpha_f = 0 at particle 0"):
        ex.drag_coefficient_kg_s(_ice(d=d), _fluid((0, 0, slip), alpha_f=0.0))


def test_ranz_marshall_conductance_by_hand():
    # Re = 2685.6 (above), Pr = 4180 * 800.82e-6 / 0.62 = 5.399; Nu = 2 + 0.6 Re^0.5 Pr^(1/3)
    # = 2 + 0.6 * 51.82 * 1.7542 = 56.55; h = Nu k / d = 973.9 W/(m2 K); G = h pi d^2 = 3.965 W/K
    Re = RHO_W * 0.06 * D_ICE / MU_W
    Pr = CP_W * MU_W / K_W
    Nu = 2 + 0.6 * Re**0.5 * Pr ** (1 / 3)
    assert Nu == pytest.approx(56.55, rel=1e-3)
    G = ParticleExchange(nusselt="ranz_marshall").heat_conductance_W_K(_ice(), _fluid((0.06, 0, 0)))
    assert G[0] == pytest.approx(Nu * K_W / D_ICE * math.pi * D_ICE**2, rel=1e-13)
    assert G[0] == pytest.approx(3.965, rel=1e-3)
    G2 = ParticleExchange(nusselt="ranz_marshall", nusselt_factor=1.5).heat_conductance_W_K(
        _ice(n_p=2.0), _fluid((0.06, 0, 0)))
    assert G2[0] == pytest.approx(3.0 * G[0], rel=1e-13)


@pytest.mark.parametrize("name", [n for n in NUSSELT_ID if n != "mixed_convection"] + ["constant"])
def test_conductance_uses_the_shared_heat_transfer_law(name):
    # the full and the reduced models see the same h for the same slip (toolkit.convection)
    ex = ParticleExchange(nusselt=name, nusselt_factor=1.2, nusselt_constant=7.0)
    G = ex.heat_conductance_W_K(_ice(), _fluid((0.0, 0.3, 0.0)))
    h = particle_h_W_m2K_nb(D_ICE, 0.3, RHO_W, MU_W, K_W, CP_W * MU_W / K_W, NUSSELT_ID.get(name, NU_CONSTANT), 7.0,
                            1.2, 0.0)
    assert G[0] == pytest.approx(h * math.pi * D_ICE**2, rel=1e-14)


def test_unknown_laws_are_refused():
    with pytest.raises(ConfigError, match="drag = 'stokes'"):
        ParticleExchange("stokes")
    with pytest.raises(ModelNotAvailableError, match="mixed_convection"):
        ParticleExchange(nusselt="mixed_convection")


def test_fluid_at_particles_samples_the_cell_centre_fields():
    g = Grid((4, 3, 2), (0.4, 0.3, 0.2))
    water = FluidPhase("water", RHO_W, MU_W, CP_W, K_W)
    state = FlowState.at_rest(g, [water], [0.7], 300.0)
    xf = g.faces_m(0)
    state.fields[0].vel_m_s[0][:] = (2.0 * xf)[:, None, None]        # u_x = 2 x on the x faces
    state.fields[0].h_J_kg[2, 1, 0] = water.enthalpy_J_kg(310.0)
    k = make_kernel(g, "cell")
    fa = fluid_at_particles(k, [[0.25, 0.15, 0.05], [0.01, 0.01, 0.19]], state)
    # cell (2, 1, 0): centre x = 0.25, u_x = mean of the faces 0.2 and 0.3 -> 0.5 m/s
    np.testing.assert_allclose(fa.u_m_s, [[0.5, 0.0, 0.0], [0.1, 0.0, 0.0]], rtol=1e-14)
    np.testing.assert_allclose(fa.T_K, [310.0, 300.0], rtol=1e-14)
    np.testing.assert_allclose(fa.alpha_f, 0.7, rtol=1e-14)
    assert (fa.rho_kg_m3, fa.mu_Pa_s, fa.cp_J_kgK, fa.k_W_mK) == (RHO_W, MU_W, CP_W, K_W)


def test_build_coupling_fields_by_hand():
    # cells of 0.1 m (V = 1e-3 m3); particles 0, 1 in cell (0, 0, 0), particle 2 in cell (1, 0, 0)
    g = Grid((2, 1, 1), (0.2, 0.1, 0.1))
    p = Particles()
    p.add([[0.02, 0.05, 0.05], [0.07, 0.05, 0.05], [0.15, 0.05, 0.05]], [0.02, 0.03, 0.04], RHO_ICE, 0,
          v_m_s=[[1.0, 0, 0], [0, 2.0, 0], [0, 0, 3.0]], T_K=[260.0, 270.0, 250.0])
    c = np.array([1.0, 3.0, 0.0])
    G = np.array([0.5, 1.5, 0.0])
    src = CellSources(g)
    src.add(make_kernel(g, "cell"), p.x[:1], mass_kg=[0.002], momentum_kg_m_s=[[0.001, 0, 0]], enthalpy_J=[-40.0])
    src.add(make_kernel(g, "cell"), p.x[:1], mass_kg=[0.001], enthalpy_J=[-20.0])
    cp = build_coupling(make_kernel(g, "cell"), p, c, G, src, 0.5)
    V = 1e-3
    vol = math.pi * np.array([0.02, 0.03, 0.04]) ** 3 / 6
    np.testing.assert_allclose(cp.alpha_s[:, 0, 0], [(vol[0] + vol[1]) / V, vol[2] / V], rtol=1e-14)
    np.testing.assert_allclose(cp.K_kg_m3s[:, 0, 0], [4.0 / V, 0.0], rtol=1e-14)
    # K-weighted in cell 0: (1 * (1, 0, 0) + 3 * (0, 2, 0)) / 4; cell 1 has no drag: its particle's velocity
    np.testing.assert_allclose([v[0, 0, 0] for v in cp.v_p_m_s], [0.25, 1.5, 0.0], rtol=1e-14)
    np.testing.assert_allclose([v[1, 0, 0] for v in cp.v_p_m_s], [0.0, 0.0, 3.0], rtol=1e-14)
    np.testing.assert_allclose(cp.H_pf_W_m3K[:, 0, 0], [2.0 / V, 0.0], rtol=1e-14)
    np.testing.assert_allclose(cp.T_p_K[:, 0, 0], [(0.5 * 260 + 1.5 * 270) / 2.0, 250.0], rtol=1e-14)
    # sources: (0.002 + 0.001) kg over V dt = 5e-4 m3 s
    np.testing.assert_allclose(cp.S_mass_kg_m3s[:, 0, 0], [6.0, 0.0], rtol=1e-14)
    np.testing.assert_allclose(cp.S_momentum_N_m3[0][:, 0, 0], [2.0, 0.0], rtol=1e-14)
    np.testing.assert_allclose(cp.S_heat_W_m3[:, 0, 0], [-120000.0, 0.0], rtol=1e-14)
    assert np.all(cp.Q_pf_W_m3 == 0)
    src.reset()
    empty = build_coupling(make_kernel(g, "cell"), Particles(), [], [], src, 0.5)
    assert np.all(empty.alpha_s == 0) and np.all(empty.S_mass_kg_m3s == 0) and np.all(empty.T_p_K == T_REF_K)


def test_gidaspow_uses_the_solid_fraction_not_one_minus_the_gas():
    # Three fluids: gas 0.5, melt 0.1, solid 0.4 around a particle. The pairwise drag is
    # K(alpha_s = 0.4, alpha_g = 0.5) V_p / 0.4, not K(0.5, 0.5) V_p / 0.5 (1 - alpha_g counts the melt as solid).
    from cdmelt.toolkit.correlations import gidaspow_K
    p = Particles()
    p.add([[0.0, 0.0, 0.0]], 0.011, 900.0, 0)
    fa = FluidAtParticles(u_m_s=np.array([[0.0, 0.0, 0.6]]), T_K=np.full(1, 363.15), alpha_f=np.full(1, 0.5),
                          rho_kg_m3=0.97, mu_Pa_s=2.1e-5, cp_J_kgK=1009.0, k_W_mK=0.031, alpha_s=np.full(1, 0.4))
    c = ParticleExchange(drag="gidaspow").drag_coefficient_kg_s(p, fa)[0]
    V = math.pi * 0.011**3 / 6.0
    assert c == pytest.approx(float(gidaspow_K(0.4, 0.5, 0.97, 2.1e-5, 0.011, 0.6)) * V / 0.4, rel=1e-12)


@pytest.mark.parametrize("name", list(NUSSELT_ID) + ["constant"])
def test_vectorised_particle_h_equals_the_numba_one(name):
    from cdmelt.toolkit.convection import particle_h_W_m2K

    rng = np.random.default_rng(3)
    d = np.concatenate([[0.0], rng.uniform(1e-3, 0.05, 30)])       # a vanished particle gets h = 0
    slip = rng.uniform(0.0, 1.0, d.size)
    Gr = rng.uniform(0.0, 1e5, d.size)
    nu_id = NU_CONSTANT if name == "constant" else NUSSELT_ID[name]
    want = [particle_h_W_m2K_nb(di, si, 998.0, 1e-3, 0.6, 7.0, nu_id, 3.5, 1.2, gi) for di, si, gi in zip(d, slip, Gr)]
    got = particle_h_W_m2K(d, slip, 998.0, 1e-3, 0.6, 7.0, name, nu_constant=3.5, nu_factor=1.2, Gr=Gr)
    np.testing.assert_allclose(got, want, rtol=1e-13)
    assert got[0] == 0.0 and np.all(got[1:] > 0)
