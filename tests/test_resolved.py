"""Resolved particle (reduced.resolved): exact solutions, measured orders, the lumped limit, the ledger.

Reference solutions used here:

* Carslaw & Jaeger (Conduction of Heat in Solids, 2nd ed., 1959, §9.4; also
  Incropera & DeWitt, Eq. 5.50-5.51): a sphere at T_0 in a fluid at T_f with
  Bi = hR/k has theta = (T - T_f)/(T_0 - T_f) =
  sum C_n exp(-lambda_n^2 Fo) sin(lambda_n xi)/(lambda_n xi), with
  1 - lambda_n cot lambda_n = Bi and C_n = 4 (sin l - l cos l)/(2 l - sin 2l);
  its mean is sum C_n exp(-lambda_n^2 Fo) 3 (sin l - l cos l)/l^3.
* A sphere already at T_m melting with the melt shed and Nu = 2 (h = k_f/R):
  rho L dR/dt = -(k_f/R) dT, so t = rho L (R_0^2 - R_1^2) / (2 k_f dT)
  (REFERENCES.md, "Melting of a sphere").
* No exact solution exists for the one-phase Stefan problem of a sphere with a
  cold core (McCue, Wu & Hill 2008): its order is measured against 640 cells.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from cdmelt.reduced import lumped, resolved
from cdmelt.reduced.resolved import ResolvedSetup, integrate, reference_operators
from cdmelt.toolkit.convection import particle_h_W_m2K_nb
from cdmelt.toolkit.correlations import NUSSELT_ID
from cdmelt.toolkit.errors import ConfigError
from cdmelt.toolkit.materials import fluid, solid

ICE, WATER = solid("ice"), fluid("water_table_4_1")
WAX, AIR = solid("wax"), fluid("air_table_5_1")


def ice_sphere(**changes) -> lumped.LumpedSetup:
    """The 36 mm ice sphere of thesis §4.2.1: 257.15 K in 299.15 K water at 0.06 m/s (Table 4.1)."""
    base = lumped.LumpedSetup(
        density_kg_m3=ICE.density_kg_m3, cp_J_kgK=ICE.cp_J_kgK, latent_J_kg=ICE.latent_heat_J_kg,
        T_solidus_K=ICE.T_solidus_K, T_liquidus_K=ICE.T_liquidus_K, law="isothermal",
        diameter_m=0.036, T_initial_K=257.15,
        fluid_density_kg_m3=WATER.density_kg_m3, fluid_cp_J_kgK=WATER.cp_J_kgK,
        fluid_conductivity_W_mK=WATER.conductivity_W_mK, fluid_viscosity_Pa_s=WATER.viscosity_Pa_s,
        slip_m_s=0.06, schedule_t_s=np.array([0.0]), schedule_T_K=np.array([299.15]),
        nusselt_id=NUSSELT_ID["ranz_marshall"], t_end_s=2000.0, dt_s=1e-3, output_interval_s=1.0)
    return dataclasses.replace(base, **changes)


def wax_particle(**changes) -> lumped.LumpedSetup:
    """The 11 mm wax particle of thesis §5.3 (Table 5.2): 318.15 K in 363.15 K air at 0.6 m/s."""
    base = lumped.LumpedSetup(
        density_kg_m3=WAX.density_kg_m3, cp_J_kgK=WAX.cp_J_kgK, latent_J_kg=WAX.latent_heat_J_kg,
        T_solidus_K=WAX.T_solidus_K, T_liquidus_K=WAX.T_liquidus_K, law="nonisothermal",
        diameter_m=0.011, T_initial_K=318.15,
        fluid_density_kg_m3=AIR.density_kg_m3, fluid_cp_J_kgK=AIR.cp_J_kgK,
        fluid_conductivity_W_mK=AIR.conductivity_W_mK, fluid_viscosity_Pa_s=AIR.viscosity_Pa_s,
        slip_m_s=0.6, schedule_t_s=np.array([0.0]), schedule_T_K=np.array([363.15]),
        nusselt_id=NUSSELT_ID["ranz_marshall"], t_end_s=3000.0, dt_s=1e-3, output_interval_s=1.0)
    return dataclasses.replace(base, **changes)


def resolved_run(base, *, k=None, n_cells=40, dt_s=0.25, **changes):
    k = ICE.conductivity_W_mK if k is None else k
    return integrate(ResolvedSetup.from_lumped(base, conductivity_W_mK=k, n_cells=n_cells, dt_s=dt_s, **changes))


def h_W_m2K(setup, diameter_m):
    """h of the lumped model's own code, Nu k_f / d (the one both models must use)."""
    s = setup
    return particle_h_W_m2K_nb(diameter_m, s.slip_m_s, s.fluid_density_kg_m3, s.fluid_viscosity_Pa_s,
                               s.fluid_conductivity_W_mK,
                               s.fluid_cp_J_kgK * s.fluid_viscosity_Pa_s / s.fluid_conductivity_W_mK,
                               s.nusselt_id, s.nusselt_constant, s.nusselt_factor, 0.0)


def slope(h, err):
    return np.polyfit(np.log(h), np.log(err), 1)[0]


# --- Carslaw & Jaeger series -------------------------------------------------------------


def sphere_eigenvalues(Bi, n_terms):
    """Roots of lambda cos(lambda) = (1 - Bi) sin(lambda), i.e. 1 - lambda cot(lambda) = Bi."""
    f = lambda x: x * math.cos(x) - (1.0 - Bi) * math.sin(x)  # noqa: E731
    return np.array([brentq(f, max((n - 1) * math.pi, 1e-9), n * math.pi, xtol=1e-15)
                     for n in range(1, n_terms + 1)])


def sphere_theta(Bi, Fo, n_terms=400):
    """theta of the mean, the surface and the centre at Fourier number Fo."""
    lam = sphere_eigenvalues(Bi, n_terms)
    s, c = np.sin(lam), np.cos(lam)
    C = 4.0 * (s - lam * c) / (2.0 * lam - np.sin(2.0 * lam))
    decay = C * np.exp(-lam**2 * Fo)
    return {"mean": float(np.sum(decay * 3.0 * (s - lam * c) / lam**3)),
            "surface": float(np.sum(decay * s / lam)),
            "center": float(np.sum(decay))}


def test_series_starts_at_one_and_eigenvalue_satisfies_biot_relation():
    """Checks of the reference itself: theta_mean(Fo=0) = 1, and lambda_1 for Bi = 1 is pi/2."""
    assert sphere_theta(1.0, 0.0, n_terms=4000)["mean"] == pytest.approx(1.0, abs=1e-6)
    # Bi = 1: 1 - l cot l = 1  ->  cot l = 0  ->  l_1 = pi/2
    assert sphere_eigenvalues(1.0, 1)[0] == pytest.approx(math.pi / 2, rel=1e-14)


def test_reference_operators_conserve_energy_and_volume():
    """What the exact ledger rests on (sums over the P1 basis, which sums to one)."""
    n = 7
    ops = reference_operators(n)
    h = 1.0 / n
    ones = np.ones(n + 1)
    # sum of the lumped mass is the volume of the unit sphere; the centre node's mass
    # is 4 pi int_0^h xi^2 (1 - xi/h) dxi = 4 pi h^3 / 12 (hand integration)
    assert ops.mass.sum() == pytest.approx(4.0 * math.pi / 3.0, rel=1e-14)
    assert ops.mass[0] == pytest.approx(4.0 * math.pi * h**3 / 12.0, rel=1e-12)
    K = np.diag(ops.stiffness[1]) + np.diag(ops.stiffness[0], -1) + np.diag(ops.stiffness[2], 1)
    C = np.diag(ops.ale[1]) + np.diag(ops.ale[0], -1) + np.diag(ops.ale[2], 1)
    np.testing.assert_allclose(K @ ones, 0.0, atol=1e-12)          # no flux from a uniform field
    np.testing.assert_allclose(ones @ K, 0.0, atol=1e-12)          # conduction only moves heat
    e_surface = np.zeros(n + 1)
    e_surface[-1] = 4.0 * math.pi
    np.testing.assert_allclose(ones @ C, e_surface, atol=1e-12)    # only the surface enthalpy leaves
    np.testing.assert_allclose(C @ ones, 3.0 * ops.mass, rtol=1e-12)  # geometric conservation law


def _inert_sphere(n_cells, dt_s, Bi=1.0):
    """Sphere R = 1 cm, rho c = 1e6 J/(m3 K), k = 1 W/(m K): R^2/alpha = 100 s; h from a constant Nu."""
    R, k, T0, Tf = 0.01, 1.0, 300.0, 400.0
    k_f = 0.5
    setup = ResolvedSetup(
        density_kg_m3=1000.0, cp_J_kgK=1000.0, latent_J_kg=0.0, T_solidus_K=np.inf, T_liquidus_K=np.inf,
        law="inert", diameter_m=2 * R, T_initial_K=T0, fluid_density_kg_m3=1.0, fluid_cp_J_kgK=1.0,
        fluid_conductivity_W_mK=k_f, fluid_viscosity_Pa_s=1.0, slip_m_s=0.0,
        schedule_t_s=np.array([0.0]), schedule_T_K=np.array([Tf]), nusselt_id=-1,
        nusselt_constant=(Bi * k / R) * 2 * R / k_f, dt_s=dt_s, t_end_s=20.0, output_interval_s=10.0,
        conductivity_W_mK=k, n_cells=n_cells)
    r = integrate(setup)
    theta = {q: (r.columns[c] - Tf) / (T0 - Tf)
             for q, c in (("mean", "T_K"), ("surface", "T_surface_K"), ("center", "T_center_K"))}
    assert r.ledger_error < 1e-12
    return r.columns["t_s"], theta


def test_inert_sphere_matches_carslaw_jaeger_with_second_order_in_space():
    """Robin heating, no melting: the series is exact. Backward Euler's first-order time error is
    removed by Richardson extrapolation in dt (2 theta(dt/2) - theta(dt)), leaving the spatial error.

    Expected: order 2 for the mean and the surface (P1, smooth solution); the centre value
    converges at about 1.75 (a pointwise value at the r^2-singular origin), so only its
    accuracy is checked.
    """
    cells = [5, 10, 20, 40]
    errors = {"mean": [], "surface": []}
    for n in cells:
        t, coarse = _inert_sphere(n, 0.01)
        _, fine = _inert_sphere(n, 0.005)
        assert list(t) == [0.0, 10.0, 20.0]
        extrapolated = {q: 2.0 * fine[q] - coarse[q] for q in fine}
        for Fo, row in ((0.1, 1), (0.2, 2)):
            exact = sphere_theta(1.0, Fo)
            if n == 40:
                assert extrapolated["mean"][row] == pytest.approx(exact["mean"], abs=1e-4)
                assert extrapolated["surface"][row] == pytest.approx(exact["surface"], abs=1e-4)
                assert extrapolated["center"][row] == pytest.approx(exact["center"], abs=1e-3)
            if Fo == 0.2:
                for q in errors:
                    errors[q].append(abs(extrapolated[q][row] - exact[q]))
    for q, e in errors.items():
        p = slope(1.0 / np.array(cells), np.array(e))
        print(f"Carslaw-Jaeger sphere, Bi = 1, Fo = 0.2: {q} errors {np.array(e)}, order {p:.3f}")
        assert 1.8 <= p <= 2.2


def test_ice_surface_reaches_melting_point_when_the_series_says():
    """Before melting the resolved ice sphere IS the Robin problem: the surface reaches T_m
    at the Fo where the series surface theta equals (T_m - T_f)/(T_0 - T_f) = 26/42.

    Bi = hR/k = 8.19 with the Ranz-Marshall h of the 36 mm sphere. Richardson in dt again.
    """
    base = ice_sphere(t_end_s=1.5)
    R, k = 0.018, ICE.conductivity_W_mK
    Bi = h_W_m2K(base, 0.036) * R / k
    target = (ICE.T_solidus_K - 299.15) / (257.15 - 299.15)
    Fo = brentq(lambda F: sphere_theta(Bi, F)["surface"] - target, 1e-5, 0.1, xtol=1e-14)
    t_exact = Fo * R**2 * ICE.density_kg_m3 * ICE.cp_J_kgK / k
    t1 = resolved_run(base, n_cells=160, dt_s=0.01).t_solidus_s
    t2 = resolved_run(base, n_cells=160, dt_s=0.005).t_solidus_s
    print(f"ice surface at T_m: series {t_exact:.5f} s, resolved {t2:.5f} s (dt 5 ms), "
          f"extrapolated {2 * t2 - t1:.5f} s")
    assert 8.0 < Bi < 8.4
    assert 2 * t2 - t1 == pytest.approx(t_exact, rel=1e-3)


def test_stefan_sphere_spatial_order_against_fine_grid():
    """One-phase Stefan problem of the ice sphere (cold core, melt shed at the surface):
    melt time (beta = 0.95) and diameter at 60 s for 10..80 cells against 640 cells, same dt.

    Expected order 2: the moving front is the mesh boundary (the mesh is scaled with R), so
    it does not cut elements and does not limit the order.
    """
    base = ice_sphere()
    cells = [10, 20, 40, 80]
    runs = {n: resolved_run(base, n_cells=n, dt_s=0.25) for n in cells + [640]}

    def d60(r):
        return np.interp(60.0, r.columns["t_s"], r.columns["diameter_m"])

    ref = runs[640]
    e_melt = np.array([abs(runs[n].t_removed_s - ref.t_removed_s) for n in cells])
    e_d60 = np.array([abs(d60(runs[n]) - d60(ref)) for n in cells])
    p_melt, p_d60 = slope(1.0 / np.array(cells), e_melt), slope(1.0 / np.array(cells), e_d60)
    print(f"Stefan sphere: melt time errors {e_melt} s, order {p_melt:.3f}; d(60 s) errors {e_d60} m, "
          f"order {p_d60:.3f}; reference melt time {ref.t_removed_s:.4f} s")
    assert 1.8 <= p_melt <= 2.2
    assert 1.8 <= p_d60 <= 2.2


def test_stefan_sphere_is_first_order_in_time():
    """Backward Euler: successive differences of the melt time halve with dt (order 1)."""
    base = ice_sphere()
    times = [resolved_run(base, n_cells=20, dt_s=dt).t_removed_s for dt in (1.0, 0.5, 0.25, 0.125)]
    d = np.diff(times)
    orders = np.log2(d[:-1] / d[1:])
    print(f"melt times {times}, observed time orders {orders}")
    assert np.all((orders > 0.8) & (orders < 1.2))


def test_sphere_at_melting_point_follows_quasi_steady_law():
    """T_0 = T_m and Nu = 2: no conduction inside, so t = rho L (R_0^2 - R_1^2)/(2 k_f dT) exactly.

    Hand calculation: R_1 = 0.018 * 0.05^(1/3) = 6.6309e-3 m;
    t = 920 * 334000 * (0.018^2 - R_1^2) / (2 * 0.62 * 26) = 2668.94 s.
    The centre must stay at T_m on the shrinking mesh (geometric conservation).
    """
    base = ice_sphere(T_initial_K=ICE.T_solidus_K, nusselt_id=-1, nusselt_constant=2.0, t_end_s=5000.0)
    R0 = 0.018
    R1 = R0 * (1.0 - base.removal_beta) ** (1.0 / 3.0)
    dT = 299.15 - 273.15
    t_exact = ICE.density_kg_m3 * ICE.latent_heat_J_kg * (R0**2 - R1**2) / (2 * WATER.conductivity_W_mK * dT)
    assert t_exact == pytest.approx(2668.94, rel=1e-5)
    coarse = resolved_run(base, n_cells=10, dt_s=2.0)
    fine = resolved_run(base, n_cells=10, dt_s=1.0)
    assert (fine.t_removed_s - t_exact) == pytest.approx(0.5 * (coarse.t_removed_s - t_exact), rel=0.05)
    assert 2 * fine.t_removed_s - coarse.t_removed_s == pytest.approx(t_exact, rel=1e-5)
    assert np.max(np.abs(fine.columns["T_center_K"] - ICE.T_solidus_K)) < 1e-9
    assert fine.t_solidus_s == 0.0


@pytest.mark.parametrize("cell_conductance_W_K", [0.0, 4.0])
def test_small_biot_number_approaches_lumped(cell_conductance_W_K):
    """Bi = hR/(3k) = 0.01 (k ~ 580 W/m K): melt time within 1 % of the lumped model, and closer
    than at Bi = 0.1. With a fluid cell (G = 4 W/K, about the sphere's hA) both models see the
    same cell temperature G (T_in - T_c) = hA (T_c - T_p), which roughly doubles the melt time."""
    base = ice_sphere(cell_conductance_W_K=cell_conductance_W_K)
    t_lumped = lumped.integrate(base).t_removed_s
    hR = h_W_m2K(base, 0.036) * 0.018
    diffs = {}
    for Bi in (0.1, 0.01):
        r = resolved_run(base, k=hR / (3 * Bi), n_cells=10, dt_s=0.1)
        diffs[Bi] = abs(r.t_removed_s - t_lumped) / t_lumped
    print(f"G = {cell_conductance_W_K} W/K: lumped melt time {t_lumped:.3f} s; relative differences {diffs}")
    assert diffs[0.01] < 0.01
    assert diffs[0.01] < diffs[0.1]


@pytest.mark.parametrize("case", ["ice", "wax", "ice_parcel_in_cell", "wax_colder_schedule"])
def test_energy_ledger_closes_and_mass_is_conserved(case):
    """heat_in = (E_end - E_0) + melt enthalpy + handover to 1e-9, and melt + handover = initial mass."""
    if case == "ice":
        base, k = ice_sphere(), ICE.conductivity_W_mK
    elif case == "ice_parcel_in_cell":
        base, k = ice_sphere(parcel_factor=3.0, cell_conductance_W_K=10.0), ICE.conductivity_W_mK
    elif case == "wax":
        base, k = wax_particle(), WAX.conductivity_W_mK
    else:  # the gas drops below the liquidus for a while: shedding stops, Robin resumes
        base = wax_particle(schedule_t_s=np.array([0.0, 500.0, 501.0, 700.0, 701.0]),
                            schedule_T_K=np.array([363.15, 363.15, 330.0, 330.0, 363.15]))
        k = WAX.conductivity_W_mK
    r = resolved_run(base, k=k, n_cells=20, dt_s=1.0)
    m0 = base.parcel_factor * base.density_kg_m3 * math.pi * base.diameter_m**3 / 6.0
    assert not math.isnan(r.t_removed_s)
    assert r.ledger_error < 1e-9
    assert r.final("melt_mass_kg") + r.handover_mass_kg == pytest.approx(m0, rel=1e-12)
    assert r.final("beta") == pytest.approx(base.removal_beta, rel=1e-12)
    assert r.final("latent_J") == pytest.approx(r.final("melt_mass_kg") * base.latent_J_kg, rel=1e-12)


def test_thesis_ice_sphere_resolved_against_lumped():
    """Thesis §4.2.1 sphere. Bi = hR/(3k) = 2.7: the surface reaches T_m long before the mean
    would (lumped preheating t = rho c R/(3h) ln(42/26) = 5.7 s), which is physically certain."""
    base = ice_sphere()
    lump = lumped.integrate(base)
    res = resolved_run(base, n_cells=40, dt_s=0.1)
    Bi = h_W_m2K(base, 0.036) * 0.018 / (3 * ICE.conductivity_W_mK)
    t_pre_lumped = (ICE.density_kg_m3 * ICE.cp_J_kgK * 0.018 / (3 * h_W_m2K(base, 0.036))
                    * math.log((299.15 - 257.15) / (299.15 - 273.15)))
    print(f"\nthesis ice sphere (Bi = hR/3k = {Bi:.2f}):"
          f"\n  preheating to T_m: lumped {lump.t_solidus_s:.3f} s (formula {t_pre_lumped:.3f} s), "
          f"resolved surface {res.t_solidus_s:.3f} s, difference {lump.t_solidus_s - res.t_solidus_s:.3f} s"
          f"\n  melt time (beta = 0.95): lumped {lump.t_removed_s:.2f} s, resolved {res.t_removed_s:.2f} s, "
          f"difference {res.t_removed_s - lump.t_removed_s:+.2f} s "
          f"({(res.t_removed_s - lump.t_removed_s) / lump.t_removed_s:+.2%})")
    assert 2.6 < Bi < 2.8
    assert lump.t_solidus_s == pytest.approx(t_pre_lumped, abs=2e-3)
    assert res.t_solidus_s < 0.5 * lump.t_solidus_s
    assert res.ledger_error < 1e-9


def test_wax_sheds_only_liquid_and_differs_from_eq42():
    """Resolved wax: the diameter holds until the SURFACE reaches the liquidus, the surface never
    exceeds it, and the core is still mushy at removal. Eq. 42 (lumped) shrinks from the mean's
    solidus on; the difference is printed, not asserted."""
    base = wax_particle()
    lump = lumped.integrate(base)
    res = resolved_run(base, k=WAX.conductivity_W_mK, n_cells=40, dt_s=1.0)
    c = res.columns
    before = c["T_surface_K"] < WAX.T_liquidus_K - 1e-9
    assert np.all(c["diameter_m"][before] == base.diameter_m)
    assert np.max(c["T_surface_K"]) <= WAX.T_liquidus_K + 1e-9
    assert WAX.T_solidus_K < c["T_center_K"][-1] < WAX.T_liquidus_K
    t_shed = c["t_s"][np.argmax(~before)]
    print(f"\nwax particle: surface at T_s after {res.t_solidus_s:.2f} s (lumped mean {lump.t_solidus_s:.2f} s); "
          f"shedding from {t_shed:.0f} s; removed at {res.t_removed_s:.1f} s (lumped Eq. 42 "
          f"{lump.t_removed_s:.1f} s)")


def test_parcel_scales_extensive_outputs_only():
    one = resolved_run(ice_sphere(), n_cells=10, dt_s=1.0)
    three = resolved_run(ice_sphere(parcel_factor=3.0), n_cells=10, dt_s=1.0)
    for name in resolved.COLUMNS:
        factor = 3.0 if name in lumped.EXTENSIVE else 1.0
        np.testing.assert_allclose(three.columns[name], factor * one.columns[name], rtol=1e-13, atol=0)


@pytest.mark.parametrize("changes", [
    {"removal_beta": 1.0},
    {"n_cells": 1},
    {"conductivity_W_mK": 0.0},
    {"T_initial_K": 280.0},                                    # ice above its melting point
    {"law": "nonisothermal"},                                  # ice: T_liquidus = T_solidus
    {"law": "melting"},
])
def test_invalid_setup_raises_config_error(changes):
    setup = ResolvedSetup.from_lumped(ice_sphere(), conductivity_W_mK=ICE.conductivity_W_mK, dt_s=1.0)
    with pytest.raises(ConfigError):
        integrate(dataclasses.replace(setup, **changes))
