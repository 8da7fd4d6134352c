"""Softening under load and liquid-solid heat: the toolkit laws, the 1D bed with them, and bad input."""

import math
from pathlib import Path

import numpy as np
import pytest

from cdmelt.reduced.bed1d import build_setup, model, run_setup
from cdmelt.toolkit import liquid_solid_heat as lsh
from cdmelt.toolkit import softening as sf
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.materials import T_REF_K
from cdmelt.toolkit.scene import load_scene

WAX = Path(__file__).resolve().parents[1] / "validation" / "cases" / "wax_bed.toml"
SOFT = ["physics.softening=true", "solids.wax.softening={load_exponent=0.0}"]


# --------------------------------------------------------------------------- toolkit laws


def test_shrinkage_law_by_hand():
    # half-way from onset to liquidus, at twice the reference load, m = 1: s = s_max / 2 * 2
    s = sf.layer_shrinkage_nb(335.0, 2.0e4, 0.675, 325.0, 345.0, 0.2, 1.0e4, 1.0, 0.05)
    assert s == pytest.approx(0.2, rel=1e-15)
    # the cap: voidage 0.325 layer stops at eps_min = 0.1, s_cap = 1 - 0.675/0.9 = 0.25
    s = sf.layer_shrinkage_nb(345.0, 1.0e4, 0.675, 325.0, 345.0, 0.6, 1.0e4, 0.0, 0.1)
    assert s == pytest.approx(0.25, rel=1e-14)
    assert sf.compacted_void_fraction_nb(0.675, s) == pytest.approx(0.1, rel=1e-13)
    assert sf.shrinkage_nb(325.0, 1e4, 325.0, 345.0, 0.6, 1e4, 1.0) == 0.0          # at the onset
    assert sf.shrinkage_nb(400.0, 1e4, 325.0, 345.0, 0.6, 1e4, 1.0) == pytest.approx(0.6)   # above: theta = 1
    # load power: m = 0.5 at 4x the reference load doubles it
    assert sf.shrinkage_nb(345.0, 4e4, 325.0, 345.0, 0.1, 1e4, 0.5) == pytest.approx(0.2, rel=1e-14)


def test_flattened_diameter_is_the_spheroids_surface_volume_diameter():
    assert sf.flattened_diameter_m(0.011, 0.0) == 0.011
    # an oblate spheroid of axis ratio c/a = (1 - s)^(3/2); its surface by quadrature of the surface of revolution
    d, s = 0.011, 0.3
    a, c = 0.5 * d / math.sqrt(1 - s), 0.5 * d * (1 - s)
    t = np.linspace(0.0, math.pi, 200001)
    r = a * np.sin(t)
    ds = np.hypot(a * np.cos(t), c * np.sin(t))
    surface = np.trapezoid(2 * math.pi * r * ds, t)
    assert sf.flattened_diameter_m(d, s) == pytest.approx(6 * (math.pi * d**3 / 6) / surface, rel=1e-8)
    assert 4 / 3 * math.pi * a * a * c == pytest.approx(math.pi * d**3 / 6, rel=1e-14)   # its volume is kept


def test_onda_wetted_fraction_by_hand_and_film_coefficient():
    L, a_t, mu, rho, sig, sig_c = 0.05, 250.0, 3e-3, 770.0, 0.027, 0.020
    Re, Fr, We = L / (a_t * mu), L**2 * a_t / (rho**2 * 9.81), L**2 / (rho * sig * a_t)
    x = 1.45 * (sig_c / sig) ** 0.75 * Re**0.1 * Fr**-0.05 * We**0.2
    assert lsh.wetted_fraction_nb(L, a_t, mu, rho, sig, sig_c, 9.81) == pytest.approx(1 - math.exp(-x), rel=1e-14)
    assert lsh.wetted_fraction_nb(0.0, a_t, mu, rho, sig, sig_c, 9.81) == 0.0
    # Ranz-Marshall in the liquid: Nu = 2 + 0.6 Re^0.5 Pr^(1/3)
    w, d, k, cp = 1e-3, 0.011, 0.12, 3100.0
    Nu = 2 + 0.6 * (rho * w * d / mu) ** 0.5 * (cp * mu / k) ** (1 / 3)
    assert lsh.film_h_W_m2K_nb(w, d, rho, mu, k, cp) == pytest.approx(Nu * k / d, rel=1e-12)
    assert lsh.onda_validity(L, a_t, mu, rho, sig, sig_c) == []
    assert "Re_l" in lsh.onda_validity(1e-4, a_t, mu, rho, sig, sig_c)[0]


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("overrides, match", [
    (["physics.softening=true", "solids.wax.softening={onset_K=350.0}"],
     r"solids\[1\]\.softening\.onset_K = 350\.0 must be below the liquidus 347\.15 K; allowed \(0, 347\.15\)"),
    (["physics.softening=true", "solids.wax.softening={max_shrinkage=-0.1}"],
     r"solids\[1\]\.softening\.max_shrinkage = -0\.1 is out of range; allowed \[0\.0, 0\.9\]"),
    (["physics.softening=true", "solids.wax.softening={min_void_fraction=0.0}"],
     r"solids\[1\]\.softening\.min_void_fraction = 0\.0 is out of range; allowed \(0\.0, 0\.6\]"),
    (["physics.softening=true"], r"physics\.softening = true needs a \[solids\.softening\] table"),
    (["solids.glass.softening={}"], r"solids\[0\]\.softening: class 'glass' \(glass\) does not melt"),
    (["physics.contact_conduction=true", "solids.wax.material=\"msw\""],
     r"solids\[1\]\.conductivity_W_mK: physics\.contact_conduction = true needs a conductivity for class 'wax'.*"
     r"allowed \(0\.0, 500\.0\]"),
    (["solids.wax.conductivity_W_mK=-1.0"], r"solids\[1\]\.conductivity_W_mK = -1\.0 is out of range"),
])
def test_bad_input_is_refused_naming_key_and_range(overrides, match):
    with pytest.raises(ConfigError, match=match):
        load_scene(WAX, overrides)


def test_softening_law_refuses_onset_at_the_liquidus():
    with pytest.raises(ConfigError, match=r"k\.onset_K = 347\.15 must be below the liquidus"):
        sf.check_law(sf.SofteningLaw(347.15, 347.15, 0.3, 1e4, 1.0, 0.1), "k")


# --------------------------------------------------------------------------- 1D bed


def test_switches_off_reproduce_the_thesis_bed_bit_for_bit():
    """A softening table without the switch changes nothing; neither do the new keys at their defaults."""
    base = run_setup(build_setup(load_scene(WAX), n_cells=20))
    table = run_setup(build_setup(load_scene(WAX, ["solids.wax.softening={max_shrinkage=0.6}"]), n_cells=20))
    for k, v in base.timeseries.items():
        assert np.array_equal(v, table.timeseries[k]), k


@pytest.fixture(scope="module")
def softened():
    scene = load_scene(WAX, SOFT + ["physics.liquid_solid_heat=true", "numerics.t_end_s=900.0"])
    setup = build_setup(scene, n_cells=40)
    return setup, run_setup(setup, scene)


def test_softening_cell_under_a_known_load_shrinks_as_its_law_says(softened):
    """Put the wax at a temperature on its melting law and read the cells' shrinkage, load and voidage."""
    setup, _ = softened
    system = model.BedSystem(setup)
    y = model.initial_state(setup)
    wax = np.flatnonzero(setup.law != 0)
    T = 330.0                                                   # on Eq. 42: M = M0 (1 - theta)^3
    M = setup.M0[wax] * (1 - (T - 320.15) / (347.15 - 320.15)) ** 3
    y[model.state_index(setup, wax, model.MS)] = M
    y[model.state_index(setup, wax, model.HS)] = M * setup.cp_s[wax] * (T - T_REF_K)
    _, diag = system.evaluate(y)
    g, A = setup.gravity_m_s2, setup.grid.area_m2
    dP = diag[:, model.D_PI] * setup.grid.dz_m                 # the gas's frictional drop per cell
    weight = y[model.state_index(setup, np.arange(setup.n_cells), model.MS)] * g / A
    law = setup.softening_law[wax[0]]
    for i in wax:
        load = (weight[i + 1:] - dP[i + 1:]).sum() + 0.5 * weight[i]
        assert diag[i, model.D_LOAD] == pytest.approx(load, rel=1e-12)
        s = min(law[2] * (T - law[1]) / (347.15 - law[1]) * (load / law[3]) ** law[4],
                1 - 0.675 / (1 - law[5]))
        assert diag[i, model.D_SHR] == pytest.approx(s, rel=1e-12)
        assert diag[i, model.D_EPSP] == pytest.approx(1 - 0.675 / (1 - s), rel=1e-12)
    assert diag[wax, model.D_SHR].min() > 0.1                  # a real compaction, not a vacuous one
    # the gas's drop over a softened cell: Ergun at the compacted voidage over the packed height
    assert np.all(diag[wax, model.D_PI] > 0)


def test_voidage_change_conserves_solid_mass(softened):
    """At every output the softened cells hold their solid mass at the reported voidage and packed height."""
    setup, result = softened
    prof = result.profiles
    system = model.BedSystem(setup)
    wax = np.flatnonzero(setup.law != 0)
    checked = 0
    sol = model.integrate(setup, system=system, t_eval=prof["t_s"])
    for k in range(sol.t.size):
        y = np.ascontiguousarray(sol.y[:, k])
        _, diag = system.evaluate(y)
        M_s = y[model.state_index(setup, wax, model.MS)]
        s, eps = diag[wax, model.D_SHR], diag[wax, model.D_EPSP]
        on = (s > 0) & (M_s > 1e-9 * setup.M0[wax])
        height = (M_s / setup.M0[wax]) * (1 - s)                     # packed share of each cell
        solid = setup.rho_s[wax] * (1 - eps) * height * setup.grid.volume_m3[wax]
        assert np.allclose(solid[on], M_s[on], rtol=1e-12, atol=0)
        checked += int(on.sum())
    assert checked > 50
    assert result.ledger["mass_closure_error"] < 1e-12


def test_softening_gives_a_pressure_peak_above_the_unsoftened_bed(softened):
    _, soft = softened
    base = run_setup(build_setup(load_scene(WAX, ["physics.liquid_solid_heat=true", "numerics.t_end_s=900.0"]),
                                 n_cells=40))
    assert soft.metrics["p_probe_max_mbar"] > base.metrics["p_probe_max_mbar"] + 1.0
    assert soft.metrics["p_probe_base_mbar"] == base.metrics["p_probe_base_mbar"]    # cold bed: no softening


def test_liquid_solid_heat_closes_the_energy_ledger(softened):
    setup, result = softened
    assert setup.liquid_solid_heat and setup.n_processes == setup.n_cells + 1 + 9 * setup.n_cells
    q = result.timeseries["liquid_solid_heat_W"]
    exchanged = np.trapezoid(np.abs(q), result.timeseries["t_s"])
    assert exchanged > 1e3                                      # J: the process is really there
    assert result.ledger["energy_closure_error"] < 1e-8
    assert np.all(result.timeseries["energy_closure_error"] < 1e-8)
    # its column conserves energy: -1 on the liquid's enthalpy, +1 on the solid's
    D, _ = model.conservation_matrix(setup)
    cols = model.process_index(setup, np.arange(setup.n_cells), model.P_QLS)
    assert np.all(np.asarray(D[:, cols].sum(axis=0)).ravel() == 0.0)


def test_models_without_the_lifted_assumptions_refuse_them_by_name():
    from cdmelt.fullmodel import setup as full_setup
    from cdmelt.toolkit.errors import ModelNotAvailableError

    full = WAX.parent / "wax_bed_full.toml"
    parcel = ["scene.model=full", "geometry.shape=box", "geometry.size_m=[0.09,0.03,0.3]", "geometry.flow_axis=z",
              "grid.cell_size_m=0.03"]
    with pytest.raises(ModelNotAvailableError, match=r"physics\.softening = true: a parcel softens under the load"):
        full_setup.check_built(load_scene(WAX.parent / "wax_parcel.toml", parcel + SOFT), True)
    full_setup.check_built(load_scene(full, SOFT), True)     # packed beds soften (fullmodel.dem.softening)
    full_setup.check_built(load_scene(full, ["physics.contact_conduction=true", "physics.liquid_solid_heat=true",
                                             "physics.liquid_buoyancy=true"]), True)
    for key in ("liquid_solid_heat", "liquid_buoyancy"):
        with pytest.raises(ConfigError, match=rf"physics\.{key} = true needs the melt as its own phase"):
            full_setup.check_built(load_scene(full, [f"physics.{key}=true"]), False)
    with pytest.raises(ModelNotAvailableError, match=r"physics\.contact_conduction = true is not available in bed1d"):
        build_setup(load_scene(WAX, ["physics.contact_conduction=true"]), n_cells=20)
    with pytest.raises(ConfigError, match=r"physics\.liquid_solid_heat = true needs the melt as its own phase"):
        build_setup(load_scene(WAX.parent / "ice_bed_floating.toml", ["physics.liquid_solid_heat=true"]), n_cells=20)
