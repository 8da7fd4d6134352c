"""Numba Table 6.2 kinetics and the per-cell Rodas3 integrator against Cantera's reactors."""

import itertools

import cantera as ct
import numpy as np
import pytest

from cdmelt.toolkit.chemistry import gas, mechanism_path
from cdmelt.toolkit.errors import ConfigError, SolverDivergedError
from cdmelt.toolkit.gas_kinetics import (
    RAMP_CONCENTRATION_KMOL_M3,
    STATUS_OK,
    STATUS_TEMPERATURE_RANGE,
    ChemistrySettings,
    _extent_jacobian_nb,
    _extent_rates_nb,
    _rodas3_step_nb,
    element_mass_matrix,
    kinetics_data,
    mass_production_nb,
    rates_of_progress_nb,
    react_cells,
    rodas_work_nb,
)
from cdmelt.toolkit.gas_thermo import (
    SPECIES,
    mixture_enthalpy_J_kg_nb,
    temperature_from_enthalpy_nb,
)

ATM = ct.one_atm
# Closed adiabatic cells: (T0 [K], mole fractions, end time [s]).
CELLS = {
    "co_o2_h2o_rich": (1200.0, "CO:0.3, O2:0.1, H2O:0.2, N2:0.4", 0.5),
    "h2_flame": (1000.0, "H2:0.3, O2:0.15, N2:0.55", 0.05),
    "tar_rich": (1400.0, "C6H6:0.05, H2O:0.3, O2:0.05, CO2:0.1, CO:0.1, N2:0.4", 2.0),
    "loses_all_o2": (1500.0, "CO:0.4, O2:0.05, H2O:0.1, H2:0.1, CH4:0.05, N2:0.3", 1.0),
}


def cantera_reactor(T0, X):
    solution = ct.Solution(str(mechanism_path()))
    solution.TPX = T0, ATM, X
    reactor = ct.IdealGasConstPressureReactor(solution, clone=False)
    network = ct.ReactorNet([reactor])
    network.rtol, network.atol = 1e-10, 1e-20
    return solution, reactor, network


def advance_in_stages(network, t_end):
    """Advance through 40 log-spaced times (one CVODE call to t_end fails at the O2 kink)."""
    for t in np.geomspace(1e-6 * t_end, t_end, 40):
        network.advance(t)


def random_cells(n, seed):
    """Mixtures of all 8 species (skewed towards a few major ones) at 300-2500 K."""
    rng = np.random.default_rng(seed)
    Y = rng.random((n, len(SPECIES))) ** 3
    return Y / Y.sum(axis=1, keepdims=True), rng.uniform(300.0, 2500.0, n)


def test_rates_match_cantera_where_no_reactant_is_near_exhaustion():
    kin, g = kinetics_data(), gas()
    Y, T = random_cells(60, seed=1)
    p = np.random.default_rng(2).uniform(5e4, 5e5, 60)
    worst = 0.0
    for i in range(60):
        g.TPY = T[i], p[i], Y[i]
        assert g.concentrations.min() > RAMP_CONCENTRATION_KMOL_M3
        q = np.empty(g.n_reactions)
        rates_of_progress_nb(kin, T[i], Y[i], p[i], q)
        worst = max(worst, np.max(np.abs(q / g.net_rates_of_progress - 1.0)))
    assert worst < 1e-12, worst


def test_extent_jacobian_matches_central_differences():
    kin = kinetics_data()
    Y, T = random_cells(5, seed=4)
    for i in range(5):
        h = mixture_enthalpy_J_kg_nb(kin.thermo, T[i], Y[i])
        g0, J, work = np.empty(8), np.empty((8, 8)), np.empty((4, 8))
        _extent_jacobian_nb(kin, T[i], Y[i], ATM, g0, J, work)
        J_fd = np.empty((8, 8))
        eps = 1e-9
        for s in range(8):
            rates = []
            for sign in (1.0, -1.0):
                Yp = Y[i] + sign * eps * kin.stoich_kg_kmol[:, s]
                Tp, _ = temperature_from_enthalpy_nb(kin.thermo, h, Yp, T[i])
                out = np.empty(8)
                _extent_rates_nb(kin, Tp, Yp, ATM, out)
                rates.append(out)
            J_fd[:, s] = (rates[0] - rates[1]) / (2.0 * eps)
        assert np.max(np.abs(J - J_fd)) < 1e-6 * np.max(np.abs(J)), i


def test_rodas3_step_has_order_three():
    """Fixed steps on the water-gas shift (smooth) against Cantera at rtol 1e-12: error ratio 2^3."""
    T0, X, t_end = 1300.0, "CO:0.3, H2O:0.2, H2:0.05, CO2:0.1, N2:0.35", 5.0
    solution, reactor, network = cantera_reactor(T0, X)
    Y0 = solution.Y.copy()
    network.rtol, network.atol = 1e-12, 1e-20
    network.advance(t_end)
    kin = kinetics_data()
    h = mixture_enthalpy_J_kg_nb(kin.thermo, T0, Y0)
    errors = []
    for n in (4, 8, 16, 32):
        Y, T, dt = Y0.copy(), T0, t_end / n
        w = rodas_work_nb(8, 8)
        for _ in range(n):
            _extent_jacobian_nb(kin, T, Y, ATM, w.g0, w.J, w.species_scratch)
            assert _rodas3_step_nb(kin, Y, T, ATM, h, dt, w) == 0
            Y = w.Y_new.copy()
            T, _ = temperature_from_enthalpy_nb(kin.thermo, h, Y, T)
        errors.append(np.max(np.abs(Y - reactor.phase.Y)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 2.7) & (orders < 3.3)), orders


@pytest.mark.parametrize("name", list(CELLS))
def test_closed_adiabatic_cell_follows_cantera(name):
    """Along 40 output times (each a react_cells call) every Y within 1e-4 and T within 1 K."""
    T0, X, t_end = CELLS[name]
    solution, reactor, network = cantera_reactor(T0, X)
    Y, T, first = solution.Y.copy(), T0, None
    times = np.concatenate([[0.0], np.geomspace(1e-6 * t_end, t_end, 40)])
    err_Y = err_T = 0.0
    for t_a, t_b in itertools.pairwise(times):
        network.advance(t_b)
        res = react_cells(Y, T, ATM, t_b - t_a, first_substep_s=first)
        Y, T, first = res.Y[0], res.T_K[0], res.last_substep_s
        err_Y = max(err_Y, np.max(np.abs(Y - reactor.phase.Y)))
        err_T = max(err_T, abs(T - reactor.phase.T))
    assert err_Y < 1e-4 and err_T < 1.0, (err_Y, err_T)
    assert abs(T - T0) > 50.0  # the cell did react


def test_cell_loses_all_its_o2_in_one_step():
    T0, X, t_end = CELLS["loses_all_o2"]
    solution, reactor, network = cantera_reactor(T0, X)
    Y0 = solution.Y.copy()
    advance_in_stages(network, t_end)
    res = react_cells(Y0, T0, ATM, t_end)
    o2 = SPECIES.index("O2")
    assert Y0[o2] > 0.05 and res.Y[0, o2] < 1e-9 and res.Y.min() >= 0.0
    assert np.max(np.abs(res.Y[0] - reactor.phase.Y)) < 1e-4 and abs(res.T_K[0] - reactor.phase.T) < 1.0


def test_step_far_longer_than_reaction_time_is_finite_bounded_and_conservative():
    """dt = 1e4 s (reactions take ms): finite, 0 <= Y <= 1, elements and enthalpy kept to round-off.


    """
    kin, E = kinetics_data(), element_mass_matrix()
    Y, T = random_cells(120, seed=3)
    for dt in (1e-3, 1e4):
        res = react_cells(Y, T, ATM, dt, raise_on_failure=False)
        assert np.all(np.isfinite(res.Y)) and np.all(np.isfinite(res.T_K))
        assert res.Y.min() >= 0.0 and res.Y.max() <= 1.0
        assert np.all(res.status == STATUS_OK)
        # each sub-step rounds Y + W nu xi once: drift at most 2 ulp of 1 per sub-step (measured <= 1)
        drift = np.max(np.abs(res.Y @ E.T - Y @ E.T), axis=1)
        assert np.all(drift <= 2.0 * np.finfo(float).eps * res.substeps), np.max(drift / res.substeps)
        h0 = np.array([mixture_enthalpy_J_kg_nb(kin.thermo, T[i], Y[i]) for i in range(len(T))])
        h1 = np.array([mixture_enthalpy_J_kg_nb(kin.thermo, res.T_K[i], res.Y[i]) for i in range(len(T))])
        scale = np.maximum(np.abs(h0), 1e6)
        assert np.max(np.abs(h1 - h0) / scale) < 1e-12
        assert np.all(np.abs(res.Y.sum(axis=1) - 1.0) <= 2.0 * np.finfo(float).eps * res.substeps)


def test_long_step_reaches_cantera_long_time_state():
    T0, X, _ = CELLS["tar_rich"]
    solution, reactor, network = cantera_reactor(T0, X)
    Y0 = solution.Y.copy()
    advance_in_stages(network, 1e3)
    res = react_cells(Y0, T0, ATM, 1e3)
    assert np.max(np.abs(res.Y[0] - reactor.phase.Y)) < 1e-4 and abs(res.T_K[0] - reactor.phase.T) < 1.0


def test_failed_cell_is_named_and_threads_give_the_same_answer():
    """Stoichiometric H2/O2 from 2500 K would pass 6000 K (no dissociation in Table 6.2): cell 7 stops."""
    Y, T = random_cells(12, seed=3)
    hot = np.zeros(8)
    hot[SPECIES.index("H2")], hot[SPECIES.index("O2")] = 1.0 / 9.0, 8.0 / 9.0
    Y[7], T[7] = hot, 2500.0
    res = react_cells(Y, T, ATM, 1e-3, raise_on_failure=False, n_threads=1)
    assert list(np.flatnonzero(res.status != STATUS_OK)) == [7] and res.status[7] == STATUS_TEMPERATURE_RANGE
    assert np.all(np.isfinite(res.Y)) and 2500.0 < res.T_K[7] <= 6000.0
    with pytest.raises(SolverDivergedError, match="chemistry failed in cell 7: temperature"):
        react_cells(Y, T, ATM, 1e-3)
    res2 = react_cells(Y, T, ATM, 1e-3, raise_on_failure=False, n_threads=3)
    assert np.array_equal(res.Y, res2.Y) and np.array_equal(res.substeps, res2.substeps)


def test_bad_input_is_refused_naming_key_value_and_range():
    Y = np.zeros(8)
    Y[SPECIES.index("N2")] = 1.0
    with pytest.raises(ConfigError, match="'Ar'"):
        react_cells({"Ar": 1.0}, 1000.0, ATM, 1e-3)
    with pytest.raises(ConfigError, match=r"sums to 0.5"):
        react_cells(0.5 * Y, 1000.0, ATM, 1e-3)
    with pytest.raises(ConfigError, match=r"T_K = 150.0 K, must be in \[200.0, 6000.0\]"):
        react_cells(Y, 150.0, ATM, 1e-3)
    with pytest.raises(ConfigError, match=r"T_K = 6500.0 K"):
        react_cells(Y, 6500.0, ATM, 1e-3)
    with pytest.raises(ConfigError, match="dt_s = -1"):
        react_cells(Y, 1000.0, ATM, -1.0)
    with pytest.raises(ConfigError, match="rtol = 2"):
        react_cells(Y, 1000.0, ATM, 1e-3, ChemistrySettings(rtol=2.0))


def mass_fractions(**named):
    Y = np.zeros(len(SPECIES))
    for s, v in named.items():
        Y[SPECIES.index(s)] = v
    return Y


def test_steam_cracking_stops_when_the_steam_is_gone():
    """Table 6.2's cracking is order 0 in H2O: Cantera runs it on without steam (H2O and CO2 negative);
    here it stops when the steam is used up, having cracked one benzene per 5 H2O."""
    dry = mass_fractions(C6H6=0.1, N2=0.9)
    res = react_cells(dry, 1500.0, ATM, 100.0)
    assert np.array_equal(res.Y[0], dry) and res.T_K[0] == 1500.0
    _, reactor, network = cantera_reactor(1500.0, "C6H6:1, N2:25")
    network.advance(1.0)
    assert reactor.phase.Y[SPECIES.index("H2O")] < -1e-3  # the mechanism as Cantera runs it
    wet = mass_fractions(C6H6=0.1, H2O=0.01, N2=0.89)
    res = react_cells(wet, 1500.0, ATM, 100.0)
    W = kinetics_data().thermo.molar_mass_kg_kmol
    cracked_kmol = (wet - res.Y[0])[SPECIES.index("C6H6")] / W[SPECIES.index("C6H6")]
    steam_kmol = wet[SPECIES.index("H2O")] / W[SPECIES.index("H2O")]
    assert res.Y.min() >= 0.0 and res.Y[0, SPECIES.index("H2O")] < 1e-15
    assert abs(cracked_kmol / (steam_kmol / 5.0) - 1.0) < 1e-3


def test_mass_production_matches_cantera():
    kin, g = kinetics_data(), gas()
    Y, T = random_cells(10, seed=9)
    for i in range(10):
        g.TPY = T[i], ATM, Y[i]
        omega = np.empty(8)
        rho = mass_production_nb(kin, T[i], Y[i], ATM, omega)
        reference = g.net_production_rates * g.molecular_weights
        assert abs(rho / g.density - 1.0) < 1e-13
        assert np.max(np.abs(omega - reference)) < 1e-11 * np.max(np.abs(reference))


def test_pure_species_pairs_and_sparse_mixtures_at_high_pressure_all_succeed():
    """Every pure species, every 50/50 pair and sparse random mixtures at 800-2500 K, 0.1-30 bar, 10 ms:
    no failure, no negative fraction (traces that run out within a sub-step are used up exactly)."""
    rng = np.random.default_rng(5)
    rows = list(np.eye(8))
    for i, j in itertools.combinations(range(8), 2):
        rows.append(0.5 * (np.eye(8)[i] + np.eye(8)[j]))
    for _ in range(30):
        y = rng.random(8) * (rng.random(8) < 0.5)
        if y.sum() > 0.0:
            rows.append(y / y.sum())
    Y = np.array(rows)
    for T in (800.0, 1500.0, 2500.0):
        for p in (1e4, 3e6):
            res = react_cells(Y, T, p, 1e-2, raise_on_failure=False)
            assert np.all(res.status == STATUS_OK), (T, p, np.flatnonzero(res.status))
            assert np.all(np.isfinite(res.Y)) and res.Y.min() >= 0.0
