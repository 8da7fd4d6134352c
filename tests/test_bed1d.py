"""Reduced 1D packed bed (reduced.bed1d): Ergun, Schumann, ledgers, convergence, lumped limit, ice bed.

The verification list: pressure drop of a non-melting bed against Ergun per layer (and the
independent ``fluids`` library); heat exchange against Schumann's analytic solution with measured order;
mass and energy ledgers to 1e-8; grid and step convergence of the wax layer's melting time; a one-cell
bed against the lumped particle (toolkit kernels); the ordering of the ice-bed melting rates (§4.3.2).
"""

import functools
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from fluids.packed_bed import Ergun
from scipy.integrate import quad
from scipy.special import i0e

from cdmelt.reduced.bed1d import build_setup, model, run_scene, run_setup, write_results
from cdmelt.reduced.bed1d.grid import cells_per_layer, make_grid, bed_geometry
from cdmelt.reduced.bed1d.liquid import (DROPLET_DIAMETER_MIN_M, droplet_diameter_nb, liquid_speed_nb,
                                  viscosity_nb, viscosity_table)
from cdmelt.reduced.bed1d.solids import LAW_BAND_K, SolidLaw, solid_rates_nb
from cdmelt.reduced.lumped import LAW_ISOTHERMAL, LAW_NONISOTHERMAL, LumpedSetup, integrate
from cdmelt.toolkit import melting
from cdmelt.toolkit.correlations import DRAG_PAIR_ID, NUSSELT_ID, droplet_diameter_m, ergun_pressure_gradient_Pa_m
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.materials import wax_liquid_viscosity_Pa_s
from cdmelt.toolkit.scene import load_scene, scene_from_dict

CASES = Path(__file__).resolve().parent.parent / "validation" / "cases"
WAX = CASES / "wax_bed.toml"
ICE = CASES / "ice_bed_floating.toml"
# Table 5.1 air
RHO_G, CP_G, K_G, MU_G = 1.2, 1000.0, 0.0262, 1.85e-5


def wax_dict():
    return tomllib.loads(WAX.read_text())


@functools.lru_cache(maxsize=None)
def wax_run(n_cells, rtol=model.DEFAULT_RTOL, overrides=()):
    scene = load_scene(WAX, list(overrides))
    return run_setup(build_setup(scene, n_cells=n_cells, rtol=rtol), scene)


def melt_duration(result):
    return result.metrics["melting_duration_s:layer1_wax"]


# --------------------------------------------------------------------------- grid and closures


def test_cells_follow_the_layers():
    # wax bed 0.15 / 0.06 / 0.35 m: 120 cells share as 32.14 / 12.86 / 75.0 -> 32 / 13 / 75
    assert cells_per_layer([0.15, 0.06, 0.35], 120).tolist() == [32, 13, 75]
    assert cells_per_layer([0.15, 0.06, 0.35], 56).tolist() == [15, 6, 35]
    assert cells_per_layer([1.0, 1e-6], 3).tolist() == [2, 1]       # every layer gets a cell
    with pytest.raises(ConfigError, match="bed_cells"):
        cells_per_layer([0.1, 0.1, 0.1], 2)
    grid = make_grid(bed_geometry(load_scene(WAX)), 56)
    np.testing.assert_allclose(grid.dz_m, 0.01, rtol=1e-12)     # 0.56 m / 56, interfaces on faces
    assert grid.z_faces_m[15] == pytest.approx(0.15) and grid.z_faces_m[21] == pytest.approx(0.21)
    # thesis removes liquid below 0.03 m: cell centres 0.005, 0.015, 0.025 -> the outlet is face 3
    assert grid.liquid_outlet_face(0.03) == 3
    assert grid.liquid_outlet_face(0.0) == 0


def test_ice_bed_is_spread_over_the_channel():
    # 231 spheres of 26.2 mm: 231 pi 0.0262^3/6 = 231 * 9.4168e-6 = 2.17528e-3 m3 in 0.3 x 0.152 x 0.1 = 4.56e-3 m3
    bed = bed_geometry(load_scene(ICE))
    assert bed.area_m2 == pytest.approx(0.152 * 0.1)
    assert bed.height_m == pytest.approx(0.3)
    assert bed.layers[0].void_fraction == pytest.approx(1 - 2.17528e-3 / 4.56e-3, rel=1e-5)
    setup = build_setup(load_scene(ICE), n_cells=10)
    assert setup.M0.sum() == pytest.approx(2.0, rel=1e-3)        # §4.3.1: 2.0 kg of ice
    assert not setup.liquid                                      # the melt joins the water


def test_droplet_viscosity_and_film_speed_closures():
    for a in (0.0, 1e-7, 1e-4, 0.03):
        assert droplet_diameter_nb(a, 2.7e-5, DROPLET_DIAMETER_MIN_M) == pytest.approx(
            float(droplet_diameter_m(a, 2.7e-5, DROPLET_DIAMETER_MIN_M)), rel=1e-14)
    # the Arrhenius law of Table 5.1 is linear in 1/T: the table reproduces it to round-off
    x0, dx, ln_mu = viscosity_table("wax_liquid", 250.0, 450.0)
    for T in (300.0, 320.15, 347.15, 363.15):
        assert viscosity_nb(T, x0, dx, ln_mu) == pytest.approx(float(wax_liquid_viscosity_Pa_s(T)), rel=1e-12)
    # Hand calculation, no gas (v_g = 0, rho_g = 0, K_gs = 0), alpha_l = 0.02 in 17 mm glass (alpha_s = 0.675):
    # (rho_l g) = a1 w + a2 w^2 with the Ergun pair K_ls w / alpha_l,
    # a1 = 150 alpha_s^2 mu / (alpha_l^2 d^2) = 150*0.455625*3e-3/(4e-4*2.89e-4) = 1.77363e6 kg/(m^3 s) per m/s,
    # a2 = 1.75 alpha_s rho_l / (alpha_l d) = 1.75*0.675*770/(0.02*0.017) = 2.67518e6,
    # w = (-a1 + sqrt(a1^2 + 4 a2 * 770*9.81)) / (2 a2) = 4.2320e-3 m/s; the viscous film speed alone,
    # rho_l g / a1 = 4.2589e-3, is 0.6 % faster; the gas viscous drag (rho_g = 0) adds 1e-6 of a1.
    w, flooded = liquid_speed_nb(0.02, 0.675, 0.305, 0.0, 770.0, 3e-3, 0.017, 0.01, 0.0, MU_G, 9.81,
                                 DRAG_PAIR_ID["gidaspow"], 0.0)
    a1, a2 = 150 * 0.675**2 * 3e-3 / (0.02**2 * 0.017**2), 1.75 * 0.675 * 770 / (0.02 * 0.017)
    assert not flooded
    assert w == pytest.approx((-a1 + math.sqrt(a1**2 + 4 * a2 * 770 * 9.81)) / (2 * a2), rel=1e-5)
    assert w == pytest.approx(4.2320e-3, rel=1e-4)
    # with the gas of the wax bed (v_g = 0.6/0.305, K_gs = 147 gives its 951 Pa/m through the glass) the
    # driving force per liquid fraction drops from (770 - 1.2) 9.81 = 7542 by Pi_gs = K_gs v_g/alpha_g = 950
    # and by the droplet drag (K_gl/alpha_l) v_g (1 + alpha_l/alpha_g) with K_gl/alpha_l =
    # 150*0.02*1.85e-5/(0.305*0.01^2) + 1.75*1.2*v_g/0.01 = 1.82 + 413.1 (the slip is v_g + w, w << v_g)
    v_g = 0.6 / 0.305
    w_gas, flooded = liquid_speed_nb(0.02, 0.675, 0.305, v_g, 770.0, 3e-3, 0.017, 0.01, RHO_G, MU_G, 9.81,
                                     DRAG_PAIR_ID["gidaspow"], 147.0)
    F = 768.8 * 9.81 - 147.0 * v_g / 0.305 - (1.82 + 1.75 * 1.2 * v_g / 0.01) * v_g * (1 + 0.02 / 0.305)
    assert not flooded
    assert w_gas == pytest.approx((-a1 + math.sqrt(a1**2 + 4 * a2 * F)) / (2 * a2), rel=2e-3)
    assert liquid_speed_nb(0.02, 0.675, 0.305, v_g, 770.0, 3e-3, 0.017, 0.01, RHO_G, MU_G, 9.81,
                           DRAG_PAIR_ID["gidaspow"], 1e4) == (0.0, True)


@pytest.mark.parametrize("law", [LAW_ISOTHERMAL, LAW_NONISOTHERMAL])
def test_melt_rates_are_the_small_step_limit_of_the_toolkit_kernels(law):
    """The bed's rate laws are dt -> 0 of toolkit.melting's steps, for one particle on its law."""
    rho, cp, L, d0, h, T_g, dt = 900.0, 2500.0, 166000.0, 0.011, 90.0, 363.15, 1e-5
    m0 = float(melting.sphere_mass_kg(rho, d0))
    if law == LAW_ISOTHERMAL:
        T_s = T_l = T = 320.15
        m, T_new, q, m_melt, H_melt = melting.isothermal_step_nb(0.7 * m0, T, rho, cp, L, T_s, h, T_g, dt)
        M = 0.7 * m0
    else:
        T_s, T_l, T = 320.15, 347.15, 330.0
        M = m0 * (1 - (T - T_s) / (T_l - T_s)) ** 3                # on Eq. 42
        m, T_new, acc, q, m_melt, H_melt = melting.nonisothermal_step_nb(
            M, T, 0.0, d0, rho, cp, L, T_s, T_l, h, T_g, dt, melting.NONISO_CONSISTENT)
    d = float(melting.sphere_diameter_m(rho, M))
    mat = SolidLaw(law, cp, L, T_s, T_l, 0.95, LAW_BAND_K)
    Q, m_dot, H_out, L_out = solid_rates_nb(mat, M, M * cp * (T - 298.15), T, d, 1.0, m0, h, 0.0, 0.0, T_g)
    assert Q == pytest.approx(q / dt, rel=1e-4)
    assert m_dot == pytest.approx(m_melt / dt, rel=1e-4)
    assert H_out + L_out == pytest.approx(H_melt / dt, rel=1e-4)


# --------------------------------------------------------------------------- Ergun


def test_non_melting_pressure_drop_is_the_sum_of_ergun_per_layer():
    """Hand calculation, air 0.6 m/s, eps 0.325 (Table 5.1):
    glass 17 mm: 150*1.85e-5*0.675^2*0.6/(0.325^3*0.017^2) = 76.53 and
    1.75*1.2*0.675*0.36/(0.325^3*0.017) = 874.5 -> 951.0 Pa/m; wax 11 mm: 182.8 + 1351.5 = 1534.3 Pa/m.
    Bed: 951.0*0.50 + 1534.3*0.06 = 567.6 Pa; probe at 0.05 m: 951.0*0.45 + 92.06 = 520.0 Pa = 5.20 mbar."""
    data = wax_dict()
    data["bed"]["layers"][1]["solid"] = "glass"           # nothing melts
    data["numerics"]["t_end_s"] = 20.0
    r = run_scene(scene_from_dict(data), n_cells=56)
    glass = float(ergun_pressure_gradient_Pa_m(0.6, 0.325, 0.017, RHO_G, MU_G))
    assert glass == pytest.approx(951.0, rel=1e-3)
    assert Ergun(dp=0.017, voidage=0.325, vs=0.6, rho=RHO_G, mu=MU_G, L=1.0) == pytest.approx(glass, rel=1e-12)
    np.testing.assert_allclose(r.timeseries["dp_bed_Pa"], glass * 0.56, rtol=1e-6)
    np.testing.assert_allclose(r.timeseries["p_probe_Pa"], glass * (0.56 - 0.05), rtol=1e-6)
    # the wax bed before it melts, on a grid whose cells do not split the layers evenly
    wax_grad = float(ergun_pressure_gradient_Pa_m(0.6, 0.325, 0.011, RHO_G, MU_G))
    assert wax_grad == pytest.approx(1534.3, rel=1e-3)
    setup = build_setup(load_scene(WAX), n_cells=120)
    system = model.BedSystem(setup)
    _, diag = system.evaluate(model.initial_state(setup))
    dp = float((diag[:, model.D_PI] * setup.grid.dz_m).sum())
    assert dp == pytest.approx(glass * 0.50 + wax_grad * 0.06, rel=1e-6)
    assert dp == pytest.approx(567.6, rel=1e-3)


# --------------------------------------------------------------------------- Schumann


def schumann_J(x, y):
    """J(x, y) = 1 - e^-y int_0^x e^-s I0(2 sqrt(y s)) ds, written with i0e for large arguments."""
    if x <= 0.0:
        return 1.0
    f = lambda s: i0e(2.0 * math.sqrt(y * s)) * math.exp(-(math.sqrt(y) - math.sqrt(s)) ** 2)  # noqa: E731
    return 1.0 - quad(f, 0.0, x, limit=200, epsabs=1e-13, epsrel=1e-12)[0]


def test_schumann_function_identities():
    # J(x, 0) = e^-x; J(0, y) = 1; J(x, y) + J(y, x) = 1 + e^-(x+y) I0(2 sqrt(x y))
    assert schumann_J(1.3, 0.0) == pytest.approx(math.exp(-1.3), rel=1e-12)
    assert schumann_J(0.0, 4.0) == 1.0
    for x, y in ((0.5, 2.0), (3.0, 7.0), (40.0, 35.0)):
        both = schumann_J(x, y) + schumann_J(y, x)
        assert both == pytest.approx(1 + i0e(2 * math.sqrt(x * y)) * math.exp(2 * math.sqrt(x * y) - x - y),
                                     abs=1e-10)


@functools.lru_cache(maxsize=None)
def schumann_error(n_cells):
    """Largest error of the solid temperature against Schumann's solution, in units of the inlet step."""
    data = wax_dict()
    data["bed"]["layers"] = [{"solid": "glass", "height_m": 0.15, "void_fraction": 0.325}]
    data["physics"].update(nusselt="constant", nusselt_constant=20.0)
    data["numerics"].update(t_end_s=400.0, output_interval_s=100.0)
    scene = scene_from_dict(data)
    T0, T1 = 318.15, 363.15
    setup = build_setup(scene, n_cells=n_cells, rtol=1e-8, T_gas_initial_K=np.full(n_cells, T0))
    r = run_setup(setup, scene)
    eps, d = 0.325, 0.017
    h, a, G = 20.0 * K_G / d, 6 * (1 - eps) / d, RHO_G * 0.6
    z = setup.grid.z_centres_m
    err = 0.0
    for k, t in enumerate(r.profiles["t_s"]):
        if t == 0.0:
            continue
        xi = h * a * z / (G * CP_G)
        tau = h * a * (t - z * eps * RHO_G / G) / ((1 - eps) * 2500.0 * 840.0)   # retarded time
        theta_s = np.array([1.0 - schumann_J(ta, x) for ta, x in zip(tau, xi)])
        theta = (r.profiles["T_solid_K"][k] - T0) / (T1 - T0)
        err = max(err, float(np.abs(theta - theta_s).max()))
    return err


def test_heat_exchange_matches_schumann_at_first_order():
    """Glass bed, constant h, step in inlet temperature: upwind cells converge at order 1.

    xi = h a z/(G c_p): h = 20*0.0262/0.017 = 30.8 W/m2K, a = 6*0.675/0.017 = 238.2 1/m, G c_p = 720 W/m2K,
    so the 0.15 m layer is 1.53 transfer units long; tau reaches h a t/((1-eps) rho_s c_s) = 2.07 at 400 s.
    """
    grids = np.array([25, 50, 100, 200])
    errors = np.array([schumann_error(int(n)) for n in grids])
    order = -np.polyfit(np.log(grids), np.log(errors), 1)[0]
    assert errors[-1] < 3e-3
    assert order == pytest.approx(1.0, abs=0.15)


# --------------------------------------------------------------------------- ledgers


def test_conservation_matrix_columns_conserve_mass_and_energy():
    for path, n in ((WAX, 20), (ICE, 8)):
        setup = build_setup(load_scene(path), n_cells=n)
        D, b = model.conservation_matrix(setup)
        cells = np.arange(n)
        energy = np.zeros(setup.n_states)
        mass = np.zeros(setup.n_states)
        for slot in (model.EG, model.HS) + ((model.EL,) if setup.liquid else ()):
            energy[model.state_index(setup, cells, slot)] = 1.0
        for k, sign in ((model.A_FE_IN, -1), (model.A_FE_OUT, 1), (model.A_LE_OUT, 1), (model.A_LAT, 1),
                        (model.A_REF, 1)):
            energy[model.accumulator_index(setup, k)] = sign
        mass[model.state_index(setup, cells, model.MS)] = 1.0 - setup.rho_f / setup.rho_s
        if setup.liquid:
            mass[model.state_index(setup, cells, model.ML)] = 1.0 - setup.rho_f / setup.rho_l
        for k, sign in ((model.A_FM_IN, -1), (model.A_FM_OUT, 1), (model.A_LM_OUT, 1)):
            mass[model.accumulator_index(setup, k)] = sign
        assert np.abs(energy @ D).max() < 1e-15
        assert np.abs(mass @ D).max() < 1e-15 and abs(mass @ b) < 1e-15


def test_ledgers_close_to_round_off():
    """Mass and energy of gas, solids, liquid, latent heat, in and out close to 1e-8 (here: round-off)."""
    wax = wax_run(40)
    ice = run_scene(load_scene(ICE), n_cells=30)
    for r in (wax, ice):
        assert r.ledger["mass_closure_error"] < 1e-8
        assert r.ledger["energy_closure_error"] < 1e-8
        assert np.all(r.timeseries["energy_closure_error"] < 1e-8)
    # the wax melted and drained: latent heat in the ledger is L times the melted mass
    melted = wax.setup.M0[wax.setup.law != 0].sum() - wax.timeseries["solid_wax_kg"][-1]
    removal_remnant = 0.05 * wax.setup.M0[wax.setup.law != 0].sum()         # handed over without latent heat
    assert wax.ledger["latent_J"] == pytest.approx(166000.0 * (melted - removal_remnant), rel=1e-3)
    assert wax.ledger["liquid_mass_out_kg"] + wax.ledger["liquid_mass_kg"] == pytest.approx(melted, rel=1e-9)


# --------------------------------------------------------------------------- convergence


def test_grid_convergence_of_the_melting_time_is_first_order():
    """Cells of 20, 10, 5 mm (56 k cells split the 15:6:35 layers evenly): differences halve."""
    t = [melt_duration(wax_run(n, 1e-6)) for n in (28, 56, 112, 224)]
    diffs = np.abs(np.diff(t))
    assert diffs[2] < diffs[1] < diffs[0]
    assert diffs[1] / diffs[2] == pytest.approx(2.0, abs=0.4)
    assert diffs[2] / t[-1] < 5e-3          # first order: the 5 mm grid is about diffs[2] from the limit


@pytest.mark.slow
def test_grid_convergence_continues_on_finer_grids():
    """2.5 mm cells (448): the difference halves again; Richardson puts the limit within 1 % of 112 cells."""
    t = [melt_duration(wax_run(n, 1e-6)) for n in (112, 224, 448)]
    d1, d2 = t[0] - t[1], t[1] - t[2]
    assert d1 / d2 == pytest.approx(2.0, abs=0.4)
    limit = t[2] - d2
    assert abs(t[0] - limit) / limit < 1e-2


def test_step_convergence_of_the_melting_time():
    reference = wax_run(56, 1e-8)
    errors = {rtol: abs(melt_duration(wax_run(56, rtol)) - melt_duration(reference)) / melt_duration(reference)
              for rtol in (1e-4, 1e-6)}
    assert errors[model.DEFAULT_RTOL] < 2e-3
    assert errors[1e-6] < errors[1e-4] / 10
    assert abs(reference.metrics["half_melted_s:layer1_wax"]
               - wax_run(56, 1e-6).metrics["half_melted_s:layer1_wax"]) < 1e-2


def test_melting_band_changes_the_melting_time_by_less_than_1e_3():
    """Melting sets in over LAW_BAND_K below the law (solids.py); a band ten times narrower changes the
    wax layer's melting time by less than its grid error."""
    scene = load_scene(WAX)
    base = melt_duration(wax_run(56, 1e-6))
    narrow = melt_duration(run_setup(build_setup(scene, n_cells=56, rtol=1e-6, law_band_K=LAW_BAND_K / 10), scene))
    assert abs(narrow - base) / base < 1e-3


# --------------------------------------------------------------------------- the lumped limit


def lumped_twin(setup, law, T_solidus, T_liquidus, latent, T0, cp_fluid, rho_fluid, k_fluid, mu_fluid):
    """cdmelt.reduced.lumped on the particle of a one-cell bed: its N particles as one parcel in a
    well-mixed cell through which the bed's flow passes (cell_conductance = G A c_p)."""
    rho_s = float(setup.rho_s[0])
    d0 = float((6 * setup.M0[0] / (setup.count[0] * rho_s * math.pi)) ** (1 / 3))
    return LumpedSetup(
        density_kg_m3=rho_s, cp_J_kgK=float(setup.cp_s[0]), latent_J_kg=latent, T_solidus_K=T_solidus,
        T_liquidus_K=T_liquidus, law=law, diameter_m=d0, T_initial_K=T0, fluid_density_kg_m3=rho_fluid,
        fluid_cp_J_kgK=cp_fluid, fluid_conductivity_W_mK=k_fluid, fluid_viscosity_Pa_s=mu_fluid,
        slip_m_s=setup.U_m_s, schedule_t_s=np.array([0.0]), schedule_T_K=np.array([setup.T_inlet_K]),
        nusselt_id=NUSSELT_ID["wakao_kaguei"], removal_beta=0.95, parcel_factor=float(setup.count[0]),
        dt_s=2e-4, t_end_s=setup.t_end_s, output_interval_s=1.0,
        cell_conductance_W_K=rho_fluid * setup.U_m_s * setup.grid.area_m2 * cp_fluid)


def compare_with_lumped(bed, twin, rel):
    lumped = integrate(twin)
    t_bed = next(v for k, v in bed.events.items() if k.startswith("layer_melted"))
    assert t_bed == pytest.approx(lumped.t_removed_s, rel=rel)
    m0 = bed.setup.M0[0]
    solid = next(v for k, v in bed.timeseries.items() if k.startswith("solid_"))
    for t in np.linspace(0.2, 0.9, 5) * lumped.t_removed_s:
        m_bed = np.interp(t, bed.timeseries["t_s"], solid)
        m_lumped = np.interp(t, lumped.columns["t_s"], lumped.columns["mass_kg"])
        assert abs(m_bed - m_lumped) < rel * m0


def test_one_cell_wax_bed_is_the_lumped_parcel():
    """The gas in the cell holds 1e-4 of the solid's heat capacity: the cell is the lumped model's mixed
    cell (cell_conductance = G A c_p) around a parcel of the cell's particles. The bed's melt then still
    takes heat from the gas (Eq. 52) before it drains; with that exchange made negligible (droplets of
    metres: a reference volume of 1e6 m3 in Eq. 51) the two agree to 1e-4, with it to 1 %."""
    data = wax_dict()
    data["bed"]["layers"] = [{"solid": "wax", "height_m": 0.02, "void_fraction": 0.325}]
    data["bed"]["liquid_outlet_height_m"] = 0.0
    data["bed"]["pressure_probe_height_m"] = 0.0
    data["numerics"].update(t_end_s=1500.0, output_interval_s=2.0)
    scene = scene_from_dict(data)
    bed = run_scene(scene, n_cells=1, rtol=1e-7)
    twin = lumped_twin(bed.setup, "nonisothermal", 320.15, 347.15, 166000.0, 318.15, CP_G, RHO_G, K_G, MU_G)
    compare_with_lumped(bed, twin, 1e-2)
    no_droplet_heat = run_setup(build_setup(scene, n_cells=1, rtol=1e-7, V_ref=np.array([1e6])), scene)
    compare_with_lumped(no_droplet_heat, twin, 1e-4)


def test_one_cell_ice_bed_is_the_lumped_parcel():
    """Two-phase: 30 spheres in the water channel. The bed's melt joins the water in the cell at T_m, which
    the lumped cell leaves out: 0.26 kg in 13 s, 20 g/s into 1.51 kg/s, lowers the cell's excess over T_m
    by 1.3 % (0.7 % on the melting time)."""
    scene = load_scene(ICE, ["solids.0.count=30", 'physics.nusselt="wakao_kaguei"', "numerics.t_end_s=300",
                             "numerics.output_interval_s=0.5"])
    bed = run_scene(scene, n_cells=1, rtol=1e-7)
    compare_with_lumped(bed, lumped_twin(bed.setup, "isothermal", 273.15, 273.15, 334000.0, 253.15,
                                         4180.0, 995.67, 0.62, 800.82e-6), 1e-2)


# --------------------------------------------------------------------------- the wax bed run


def test_wax_bed_events_holdup_and_results_folder(tmp_path):
    r = wax_run(120)
    e = r.metrics
    assert e["melt_onset_s:layer1_wax"] < e["liquid_at_outlet_s"] < e["half_melted_s:layer1_wax"] \
        < e["layer_melted_s:layer1_wax"] < r.sim_time_s
    ts = r.timeseries
    assert list(ts)[0] == "t_s"
    wax_mass = r.setup.M0[r.setup.law != 0].sum()
    # liquid is never negative beyond the integrator's absolute tolerance (summed over the cells)
    atol = r.setup.rtol * model.state_scales(r.setup)[model.state_index(r.setup, np.arange(120), model.ML)]
    assert ts["liquid_in_bed_kg"].min() >= -atol.sum()
    assert ts["liquid_out_kg"][-1] > 0.9 * wax_mass
    # the liquid's resistance: none before the melt, a small positive rise while it is held up
    dry = ts["liquid_in_bed_kg"] < 1e-9
    assert dry[0] and np.all(np.abs(ts["holdup_pressure_rise_Pa"][dry]) < 1e-6)
    assert 0.0 < e["holdup_pressure_rise_max_Pa"] < 0.2 * ts["p_probe_Pa"][0]
    out = write_results(r, tmp_path / "wax")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "bed1d" and summary["scene"]["scene"]["name"] == "wax_bed"
    assert summary["sim_time_s"] == 1500.0 and summary["wall_time_s"] > 0.0
    assert summary["ledger_errors"]["energy"] < 1e-8
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t_s" and "p_probe_mbar" in header and "solid_wax_kg" in header
    rows = (out / "profiles.csv").read_text().splitlines()
    assert rows[0] == "t_s,z_m,quantity,value"
    assert len(rows) - 1 == len(r.profiles["t_s"]) * r.setup.n_cells * 11


def test_refuses_what_it_cannot_model():
    with pytest.raises(ConfigError, match="would join the fluid"):
        build_setup(load_scene(WAX, ['physics.liquid_phase="off"']), n_cells=20)
    with pytest.raises(ConfigError, match="instantaneous"):
        build_setup(load_scene(ICE, ["physics.latent_heat=false"]), n_cells=20)


# --------------------------------------------------------------------------- ice bed, §4.3


def ice_sweep():
    sweep = tomllib.loads((CASES / "sweeps" / "ice_bed_floating_conditions.toml").read_text())
    return {s["label"]: s["overrides"] for s in sweep["set"]}


@functools.lru_cache(maxsize=None)
def ice_run(label):
    return run_scene(load_scene(ICE, ice_sweep()[label]), n_cells=40)


def test_ice_bed_melts_faster_with_higher_velocity_and_temperature():
    """§4.3.2: higher inlet velocity and higher inlet temperature melt the bed faster (five distinct cases)."""
    half = {label: ice_run(label).metrics["half_melted_s:layer0_ice"] for label in ice_sweep()}
    assert half["v0.01_T303.15"] > half["v0.05_T303.15"] > half["v0.1_T303.15"]
    assert half["v0.1_T283.15"] > half["v0.1_T293.15"] > half["v0.1_T303.15"]
    for label in half:
        r = ice_run(label)
        mass = r.timeseries["solid_ice_kg"]
        assert mass[0] == pytest.approx(2.0, rel=1e-3)              # 920 kg/m3 * 2.17528e-3 m3 = 2.0013 kg
        assert np.all(np.diff(mass) <= r.setup.rtol * mass[0])      # never grows beyond the tolerance
