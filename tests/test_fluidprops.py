"""CoolProp water and air: thesis tables, valid ranges, tables and their interpolation."""

import numpy as np
import pytest

from cdmelt.toolkit.errors import ConfigError, ModelRangeError
from cdmelt.toolkit.fluidprops import (
    FLUIDS,
    T_REF_K,
    FluidState,
    PropertyTable,
    coolprop_state,
    coolprop_valid_range_K,
    interp_uniform,
    interp_uniform_nb,
)

R_J_molK = 8.314462618  # CODATA 2018 molar gas constant
M_AIR_kg_mol = 28.9586e-3  # molar mass of air in Lemmon et al. (2000), the EOS CoolProp uses

# Thesis Table 4.1, water column (labelled 299.15 K).
TABLE_4_1_WATER = dict(
    density_kg_m3=995.67, cp_J_kgK=4180.0, conductivity_W_mK=0.62, viscosity_Pa_s=800.82e-6
)
# Thesis Table 5.1, air column (the scene's air enters at 363.15 K).
TABLE_5_1_AIR = dict(density_kg_m3=1.2, cp_J_kgK=1000.0, conductivity_W_mK=0.0262, viscosity_Pa_s=1.85e-5)


def relative_differences(state, table):
    return {name: getattr(state, name) / value - 1.0 for name, value in table.items()}


def test_table_4_1_water_is_303_K_water():
    # REFERENCES.md: the Table 4.1 viscosity is that of ~303 K water although the column says 299.15 K.
    diff = relative_differences(coolprop_state("Water", 303.15), TABLE_4_1_WATER)
    print("CoolProp water at 303.15 K vs Table 4.1:", {k: f"{v:+.2%}" for k, v in diff.items()})
    assert abs(diff["viscosity_Pa_s"]) < 0.02
    assert abs(diff["density_kg_m3"]) < 0.002
    assert abs(diff["cp_J_kgK"]) < 0.005
    assert abs(diff["conductivity_W_mK"]) < 0.015


def test_water_viscosity_at_the_table_label_temperature_is_8_to_9_percent_higher():
    # The fact to show: at the labelled 299.15 K water is ~870e-6 Pa s, not 800.82e-6.
    mu_Pa_s = coolprop_state("Water", 299.15).viscosity_Pa_s
    print(f"CoolProp water viscosity at 299.15 K: {mu_Pa_s:.4e} Pa s")
    assert mu_Pa_s == pytest.approx(870e-6, rel=0.005)
    assert 0.08 < mu_Pa_s / TABLE_4_1_WATER["viscosity_Pa_s"] - 1.0 < 0.09


def test_table_5_1_air_is_room_temperature_air_not_363_K_air():
    # At 298.15 K CoolProp air matches Table 5.1 within 2 %: the table is room-temperature air.
    room = relative_differences(coolprop_state("Air", 298.15), TABLE_5_1_AIR)
    hot = relative_differences(coolprop_state("Air", 363.15), TABLE_5_1_AIR)
    print("CoolProp air vs Table 5.1 at 298.15 K:", {k: f"{v:+.1%}" for k, v in room.items()})
    print("CoolProp air vs Table 5.1 at 363.15 K:", {k: f"{v:+.1%}" for k, v in hot.items()})
    assert all(abs(v) < 0.02 for v in room.values()), room
    # At the 363.15 K inlet: density 19 % below the table, k and mu 15-18 % above it, c_p within 1.5 %.
    assert -0.21 < hot["density_kg_m3"] < -0.17
    assert 0.15 < hot["conductivity_W_mK"] < 0.20
    assert 0.13 < hot["viscosity_Pa_s"] < 0.18
    assert abs(hot["cp_J_kgK"]) < 0.015


@pytest.mark.parametrize("T_K", [363.15, 1000.0])
def test_air_density_is_the_ideal_gas_at_1_atm(T_K):
    # Hand calculation: rho = p M / (R T); 363.15 K -> 101325 * 0.0289586 / (8.314463 * 363.15) = 0.97178
    rho_ideal = 101325.0 * M_AIR_kg_mol / (R_J_molK * T_K)
    assert coolprop_state("Air", T_K).density_kg_m3 == pytest.approx(rho_ideal, rel=1e-3)


def test_water_range_is_triple_point_to_boiling_point():
    T_min_K, T_max_K = coolprop_valid_range_K("Water", 101325.0)
    assert T_min_K == pytest.approx(273.16, abs=1e-9)
    assert T_max_K == pytest.approx(373.124, abs=1e-3)  # normal boiling point on IAPWS-95
    # Steam tables: T_sat(0.2 MPa) = 120.21 C = 393.36 K.
    assert coolprop_valid_range_K("Water", 2e5)[1] == pytest.approx(393.36, abs=0.01)


def test_water_below_triple_point_raises_with_the_range():
    with pytest.raises(ModelRangeError) as info:
        coolprop_state("Water", 273.15)
    message = str(info.value)
    for fragment in ("Water", "273.15", "273.16", "373.124"):
        assert fragment in message


def test_water_below_triple_point_clamps_to_the_273_16_K_state():
    clamped = coolprop_state("Water", 260.0, below_range="clamp")
    assert clamped == coolprop_state("Water", 273.16)
    assert clamped.T_K == pytest.approx(273.16)
    assert clamped.density_kg_m3 == pytest.approx(999.84, abs=0.01)  # IAPWS-95 near the triple point


@pytest.mark.parametrize("below_range", ["error", "clamp"])
def test_above_the_range_always_raises(below_range):
    with pytest.raises(ModelRangeError, match="373.124"):
        coolprop_state("Water", 380.0, below_range=below_range)
    with pytest.raises(ModelRangeError, match="2000"):
        coolprop_state("Air", 2100.0, below_range=below_range)


def test_air_below_its_dew_point_raises_or_clamps():
    T_dew_K = coolprop_valid_range_K("Air", 101325.0)[0]
    assert 78.0 < T_dew_K < 82.0  # air condenses near 79-82 K at 1 atm
    with pytest.raises(ModelRangeError, match="Air"):
        coolprop_state("Air", 70.0)
    assert coolprop_state("Air", 70.0, below_range="clamp").T_K == pytest.approx(T_dew_K)


def test_water_pressure_outside_the_liquid_range_raises():
    with pytest.raises(ModelRangeError, match="pressure"):
        coolprop_valid_range_K("Water", 500.0)  # below the triple-point pressure 611.655 Pa
    with pytest.raises(ModelRangeError, match="pressure"):
        coolprop_valid_range_K("Water", 3e7)  # supercritical


def test_bad_arguments_are_config_errors():
    with pytest.raises(ConfigError, match="Ice"):
        coolprop_state("Ice", 260.0)
    with pytest.raises(ConfigError, match="below_range"):
        coolprop_state("Water", 300.0, below_range="extrapolate")


@pytest.fixture(scope="module", params=FLUIDS)
def fine_table(request):
    ranges = {"Water": (273.16, 373.0), "Air": (200.0, 2000.0)}
    T_min_K, T_max_K = ranges[request.param]
    return request.param, PropertyTable.from_coolprop(request.param, T_min_K, T_max_K, n_points=801)


def test_table_interpolation_matches_coolprop_within_1e_4(fine_table):
    fluid, table = fine_table
    # Midpoints between grid nodes carry the largest linear-interpolation error.
    T_mid_K = table.T0_K + (np.arange(table.values.shape[1] - 1) + 0.5) * table.dT_K
    interpolated = table.eval(T_mid_K)
    direct = [coolprop_state(fluid, T) for T in T_mid_K]
    for name in ("density_kg_m3", "cp_J_kgK", "conductivity_W_mK", "viscosity_Pa_s"):
        exact = np.array([getattr(s, name) for s in direct])
        assert np.max(np.abs(interpolated[name] / exact - 1.0)) < 1e-4, name


def test_table_enthalpy_is_zero_at_T_ref_and_integrates_cp(fine_table):
    # Thesis Eq. 4: h = integral of c_p dT from T_ref; dh/dT = c_p at constant p.
    _, table = fine_table
    h = table.row("enthalpy_J_kg")
    cp = table.row("cp_J_kgK")
    if table.T0_K <= T_REF_K <= table.T_max_K:
        assert abs(table.eval(T_REF_K)["enthalpy_J_kg"]) < 1e-3 * cp[0]
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (cp[1:] + cp[:-1]) * table.dT_K)])
    span = h[-1] - h[0]
    assert np.max(np.abs((h - h[0]) - integral)) < 1e-5 * span


def test_table_state_and_range():
    table = PropertyTable.from_coolprop("Water", 280.0, 320.0, n_points=161)
    state = table.state(303.15)
    assert isinstance(state, FluidState)
    assert state.viscosity_Pa_s == pytest.approx(coolprop_state("Water", 303.15).viscosity_Pa_s, rel=1e-4)
    assert table.eval(320.0)["cp_J_kgK"] == pytest.approx(table.row("cp_J_kgK")[-1])
    with pytest.raises(ModelRangeError, match="279.9"):
        table.eval([300.0, 279.9])
    with pytest.raises(ModelRangeError):
        PropertyTable.from_coolprop("Water", 270.0, 320.0)  # below the triple point, no clamp
    clamped = PropertyTable.from_coolprop("Water", 273.15, 300.0, n_points=109, below_range="clamp")
    assert clamped.row("viscosity_Pa_s")[0] == pytest.approx(coolprop_state("Water", 273.16).viscosity_Pa_s)


def test_numba_interpolation_equals_numpy_interpolation():
    rng = np.random.default_rng(7)
    T0_K, dT_K = 250.0, 0.7
    values = rng.normal(size=50)
    T_max_K = T0_K + 49 * dT_K
    T_K = np.concatenate([rng.uniform(T0_K, T_max_K, 200), [T0_K, T_max_K, T0_K + 3 * dT_K]])
    grid_K = T0_K + dT_K * np.arange(50)
    ours = interp_uniform(T0_K, dT_K, values, T_K)
    nb = np.array([interp_uniform_nb(T0_K, dT_K, values, T) for T in T_K])
    np.testing.assert_allclose(ours, np.interp(T_K, grid_K, values), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(nb, ours, rtol=1e-14, atol=1e-14)
    for T_bad in (T0_K - 0.01, T_max_K + 0.01, np.nan):
        with pytest.raises(ModelRangeError):
            interp_uniform_nb(T0_K, dT_K, values, T_bad)
        with pytest.raises(ModelRangeError):
            interp_uniform(T0_K, dT_K, values, T_bad)
