"""Melting in the full model (fullmodel.melt): the same toolkit laws as the lumped model, an exact
energy account on the fluid's reference, and a hand-over at removal without a source spike."""

from pathlib import Path

import numpy as np
import pytest

from cdmelt.fullmodel.dem import Particles
from cdmelt.fullmodel.melt import HandOver, MeltState, melt_fluid_step, particle_energy_J
from cdmelt.fullmodel.setup import fluid_phase, solid_laws
from cdmelt.reduced.lumped import integrate
from cdmelt.reduced.single import lumped_setup
from cdmelt.toolkit import melting
from cdmelt.toolkit.convection import particle_h_W_m2K_nb
from cdmelt.toolkit.scene import load_scene

CASES = Path(__file__).resolve().parents[1] / "validation" / "cases"


def _ice(dt_s=0.05):
    scene = load_scene(CASES / "single_ice_sphere.toml", [f"numerics.dt_s={dt_s}"])
    return scene, fluid_phase(scene), solid_laws(scene, fluid_phase(scene))


def _one_particle(d_m, rho, T_K, cls=0, n_p=1.0):
    p = Particles()
    p.add(np.zeros((1, 3)), d_m, rho, cls, n_p=n_p, T_K=T_K)
    return p


def test_melt_offset_of_ice_in_water_by_hand():
    # c0 = L + (cp_ice - cp_water)(T_m - T_ref) = 334000 + (2100 - 4180)(273.15 - 298.15) = 386000 J/kg
    _, _, laws = _ice()
    assert laws.melt_offset_J_kg[0] == pytest.approx(386000.0, rel=1e-12)
    assert laws.law[0] == 1


def test_one_sub_step_per_call_reproduces_the_lumped_model():
    """Stepping melt_fluid_step with the lumped model's h(d) each step gives the lumped run exactly."""
    scene, phase, laws = _ice(dt_s=0.05)
    setup = lumped_setup(scene, scene.solids[0])
    ref = integrate(setup)
    p = _one_particle(0.036, laws.density_kg_m3[0], 257.15)
    ms_state, hand = MeltState.for_particles(p, laws), HandOver()
    t, heat = 0.0, 0.0
    while len(p):
        s = setup
        h = particle_h_W_m2K_nb(p.d_m[0], s.slip_m_s, s.fluid_density_kg_m3, s.fluid_viscosity_Pa_s,
                                s.fluid_conductivity_W_mK, s.fluid_cp_J_kgK * s.fluid_viscosity_Pa_s /
                                s.fluid_conductivity_W_mK, s.nusselt_id, s.nusselt_constant, s.nusselt_factor, 0.0)
        step = melt_fluid_step(p, ms_state, laws, [h], [299.15], 1, setup.dt_s, melting.NONISO_CONSISTENT,
                               0.95, hand)
        t += setup.dt_s
        heat += step.heat_J.sum()
        if step.removed[0]:
            p.permute(np.zeros(0, np.int64))
    assert t == pytest.approx(ref.t_removed_s, rel=1e-12)
    assert heat == pytest.approx(ref.final("heat_in_J"), rel=1e-12)
    assert hand.mass_kg[0] == pytest.approx(ref.handover_mass_kg, rel=1e-12)


@pytest.mark.parametrize("scene_file", ["single_ice_sphere.toml", "wax_parcel.toml"])
def test_energy_account_closes_on_the_fluid_reference(scene_file):
    """heat from the fluid = change of particle energy + melt energy + hand-over energy (fluid reference)."""
    scene = load_scene(CASES / scene_file)
    phase = fluid_phase(scene)
    laws = solid_laws(scene, phase)
    s = scene.solids[0]
    p = Particles()
    p.add(np.zeros((3, 3)), [s.diameter_m, 0.7 * s.diameter_m, 0.4 * s.diameter_m], laws.density_kg_m3[0], 0,
          n_p=[1.0, 8.0, 1.0], T_K=s.T_initial_K)
    st, hand = MeltState.for_particles(p, laws), HandOver()
    T_f = laws.T_liquidus_K[0] + 25.0
    E0 = particle_energy_J(p, st, laws).sum()
    heat = melt_E = 0.0
    for _ in range(3000):
        if not len(p):
            break
        step = melt_fluid_step(p, st, laws, np.full(len(p), 2000.0), np.full(len(p), T_f), 20, 0.01,
                               melting.NONISO_CONSISTENT, 0.95, hand)
        heat += step.heat_J.sum()
        melt_E += step.melt_energy_J.sum()
        p.permute(np.flatnonzero(~step.removed))
    assert len(hand.mass_kg) >= 1
    balance = particle_energy_J(p, st, laws).sum() - E0 + melt_E + hand.energy_J.sum()
    assert abs(heat - balance) <= 1e-12 * abs(heat)


def test_ice_melt_enters_the_fluid_as_water_at_the_melting_point():
    # melt energy per kg = cp_water (T_m - T_ref) = 4180 (273.15 - 298.15) = -104500 J/kg
    _, _, laws = _ice()
    p = _one_particle(0.02, laws.density_kg_m3[0], 273.15)
    st = MeltState.for_particles(p, laws)
    step = melt_fluid_step(p, st, laws, [500.0], [300.0], 10, 0.01, 1, 0.95, HandOver())
    assert step.melt_mass_kg[0] > 0
    assert step.melt_energy_J[0] / step.melt_mass_kg[0] == pytest.approx(-104500.0, rel=1e-9)


def _released_per_step(mode):
    """Mass the fluid gets per fluid step (melt + hand-over) for one ice sphere melted to removal."""
    _, _, laws = _ice()
    p = _one_particle(0.01, laws.density_kg_m3[0], 273.15)
    st, hand = MeltState.for_particles(p, laws), HandOver()
    out, removal = [], None
    for k in range(10000):
        m = 0.0
        if len(p):
            step = melt_fluid_step(p, st, laws, [300.0], [300.0], 10, 0.01, 1, 0.95, hand)
            m += step.melt_mass_kg.sum()
            if step.removed[0]:
                removal = k
            p.permute(np.flatnonzero(~step.removed))
        m += hand.release(0.1, mode)[2].sum()
        out.append(m)
        if not len(p) and not len(hand.mass_kg):
            break
    return np.array(out), removal, laws.density_kg_m3[0] * np.pi * 0.01 ** 3 / 6


def test_relaxed_hand_over_has_no_spike_and_conserves_mass():
    per_step, removal, m0 = _released_per_step("relaxed")
    assert per_step.sum() == pytest.approx(m0, rel=1e-12)
    assert len(per_step) > removal + 2  # spread over several steps
    # from the removal on, the source runs at most at the last melting rate: never above the steps before
    assert per_step[removal:].max() <= per_step[removal - 1] * (1 + 1e-9)


def test_instant_hand_over_is_a_spike():
    per_step, removal, m0 = _released_per_step("instant")
    assert per_step.sum() == pytest.approx(m0, rel=1e-12)
    assert len(per_step) == removal + 1
    # 5 % of the mass in one step against a melting rate of well under 1 % of it per step
    assert per_step[removal] > 5 * per_step[removal - 1]


def _wax(n_p=1.0):
    scene = load_scene(CASES / "wax_three_particles.toml", ["physics.fluid_coupling=prescribed", "numerics.dt_s=0.01"])
    from cdmelt.toolkit.materials import solid
    liquid_cp = solid("wax").cp_liquid_J_kgK
    phase = fluid_phase(scene)
    laws = solid_laws(scene, type(phase)("liquid", 770.0, 1e-3, liquid_cp, 0.12))
    return scene, laws


def test_wax_particle_enthalpy_law_reproduces_the_lumped_model():
    """The non-isothermal law (§3.3.2) with the diameter recorded at the solidus, stepped by the full
    model's melt step with the lumped model's h(d), gives the lumped run of the same 11 mm particle."""
    scene, laws = _wax()
    assert laws.law[0] == 2
    setup = lumped_setup(scene, scene.solids[0])
    ref = integrate(setup)
    p = _one_particle(0.011, laws.density_kg_m3[0], 318.15)
    st, hand = MeltState.for_particles(p, laws), HandOver()
    t = heat = 0.0
    s = setup
    while len(p):
        h = particle_h_W_m2K_nb(p.d_m[0], s.slip_m_s, s.fluid_density_kg_m3, s.fluid_viscosity_Pa_s,
                                s.fluid_conductivity_W_mK, s.fluid_cp_J_kgK * s.fluid_viscosity_Pa_s /
                                s.fluid_conductivity_W_mK, s.nusselt_id, s.nusselt_constant, s.nusselt_factor, 0.0)
        step = melt_fluid_step(p, st, laws, [h], [363.15], 1, s.dt_s, melting.NONISO_CONSISTENT, 0.95, hand)
        t += s.dt_s
        heat += step.heat_J.sum()
        if step.removed[0]:
            p.permute(np.zeros(0, np.int64))
    assert st.d_solidus_m[0] < 0.011 + 1e-15 and st.reached[0]
    assert t == pytest.approx(ref.t_removed_s, rel=1e-12)
    # the same per-step heats summed in another order: round-off bound n_steps * eps (n ~ 4e4 here)
    n_steps = t / s.dt_s
    assert heat == pytest.approx(ref.final("heat_in_J"), rel=n_steps * np.finfo(float).eps)


def test_parcel_heat_and_melt_are_the_constituent_s_times_n_p():
    """Coarse graining (§5.3): a parcel of N_p = 3 in the same fluid as one particle takes exactly 3 times
    its heat and melt, and its constituent keeps the particle's diameter and temperature history."""
    _, laws = _wax()
    one, three = _one_particle(0.011, laws.density_kg_m3[0], 318.15), _one_particle(0.011, laws.density_kg_m3[0],
                                                                                      318.15, n_p=3.0)
    states = [(MeltState.for_particles(q, laws), HandOver()) for q in (one, three)]
    totals = np.zeros((2, 2))
    for _ in range(150):  # 150 fluid steps of 100 x 1 ms: heating through the solidus into melting
        for k, (q, (st, hand)) in enumerate(zip((one, three), states)):
            step = melt_fluid_step(q, st, laws, [25.0], [363.15], 100, 1e-3, melting.NONISO_CONSISTENT, 0.95, hand)
            totals[k] += step.heat_J.sum(), step.melt_mass_kg.sum()
    assert totals[0, 1] > 0
    np.testing.assert_allclose(totals[1], 3.0 * totals[0], rtol=1e-13)
    assert three.d_m[0] == one.d_m[0] and three.T_K[0] == one.T_K[0]
    assert three.mass_kg[0] == pytest.approx(3.0 * one.mass_kg[0], rel=1e-14)
