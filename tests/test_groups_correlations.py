"""Dimensionless groups and closure correlations: hand calculations, limits,
registries, numba twins and validity checks."""

import math

import numpy as np
import pytest

from cdmelt.toolkit import correlations as c
from cdmelt.toolkit import groups as g
from cdmelt.toolkit.errors import ConfigError, ModelNotAvailableError, ModelRangeError

# Thesis Table 4.1 water (299.15 K) and the 36 mm ice sphere at 0.06 m/s (§4.2.1).
RHO_W, CP_W, K_W, MU_W = 995.67, 4180.0, 0.62, 800.82e-6
D_ICE, U_ICE = 0.036, 0.06


# --------------------------------------------------------------------------- groups


def test_groups_hand_values():
    # Re = 995.67 * 0.06 * 0.036 / 800.82e-6 = 2.1506472 / 8.0082e-4 = 2685.56
    assert g.reynolds(RHO_W, U_ICE, D_ICE, MU_W) == pytest.approx(2685.56, rel=1e-5)
    # the speed enters by magnitude
    assert g.reynolds(RHO_W, -U_ICE, D_ICE, MU_W) == g.reynolds(RHO_W, U_ICE, D_ICE, MU_W)
    # Pr = 4180 * 800.82e-6 / 0.62 = 3.3474276 / 0.62 = 5.39908
    assert g.prandtl(CP_W, MU_W, K_W) == pytest.approx(5.39908, rel=1e-5)
    # h = Nu k / d = 56.5 * 0.62 / 0.036 = 973.06 W/(m^2 K)
    assert g.nusselt_to_h(56.5, K_W, D_ICE) == pytest.approx(973.0556, rel=1e-6)
    # Bi = h L / k = 100 * 0.03 / 1 = 3; lumped sphere uses R/3: 100 * 0.03 / (3 * 1) = 1
    assert g.biot(100.0, 0.03, 1.0) == pytest.approx(3.0)
    assert g.lumped_biot_sphere(100.0, 0.03, 1.0) == pytest.approx(1.0)
    # St = c_p dT / L = 4180 * 26 / 334000 = 108680 / 334000 = 0.325389
    assert g.stefan(CP_W, 26.0, 334000.0) == pytest.approx(0.325389, rel=1e-5)
    # Gr = g rho |drho| L^3 / mu^2 = 9.80665 * 1000 * 2 * 1e-3 / 1e-6 = 1.96133e7, sign-free
    assert g.grashof(1000.0, 2.0, 0.1, 1e-3) == pytest.approx(1.96133e7, rel=1e-6)
    assert g.grashof(1000.0, -2.0, 0.1, 1e-3) == g.grashof(1000.0, 2.0, 0.1, 1e-3)


def test_groups_vectorised_and_numba():
    speeds = np.linspace(0.0, 0.2, 7)
    re = g.reynolds(RHO_W, speeds, D_ICE, MU_W)
    assert re.shape == speeds.shape
    for s, r in zip(speeds, re):
        assert g.reynolds_nb(RHO_W, s, D_ICE, MU_W) == pytest.approx(r, rel=1e-14)
    assert g.nusselt_to_h_nb(56.5, K_W, D_ICE) == pytest.approx(g.nusselt_to_h(56.5, K_W, D_ICE))


# --------------------------------------------------------------------------- Nusselt laws


def test_nusselt_hand_values():
    # Ranz–Marshall, Re = 400, Pr = 8: 2 + 0.6 * 20 * 2 = 26
    assert c.ranz_marshall(400.0, 8.0) == pytest.approx(26.0, rel=1e-12)
    # Whitaker, Re = 64, Pr = 1: 2 + (0.4 * 8 + 0.06 * 16) * 1 = 6.16;
    # with mu_ratio = 16: 16^(1/4) = 2, so 2 + 4.16 * 2 = 10.32
    assert c.whitaker(64.0, 1.0) == pytest.approx(6.16, rel=1e-12)
    assert c.whitaker(64.0, 1.0, mu_ratio=16.0) == pytest.approx(10.32, rel=1e-12)
    # Melissari–Argyropoulos, Re = 400: Pr = 1 gives 2 + 0.47 * 20 = 11.4;
    # Pr = 10: 10^0.36 = 2.290868, so 2 + 0.47 * 20 * 2.290868 = 23.53416
    assert c.melissari_argyropoulos(400.0, 1.0) == pytest.approx(11.4, rel=1e-12)
    assert c.melissari_argyropoulos(400.0, 10.0) == pytest.approx(23.53416, rel=1e-6)
    # Wakao–Kaguei, Re = 1024 (1024^0.6 = 2^6 = 64), Pr = 8: 2 + 1.1 * 2 * 64 = 142.8
    assert c.wakao_kaguei(1024.0, 8.0) == pytest.approx(142.8, rel=1e-12)
    # mixed convection in still fluid = Churchill, Pr = 0.7, Gr = 1e7 / 0.7 (Ra = 1e7):
    # Ra^(1/4) = 56.2341; (0.469/0.7)^(9/16) = 0.67^0.5625 = 0.798316;
    # 1.798316^(4/9) = 1.297997; 2 + 0.589 * 56.2341 / 1.297997 = 2 + 25.5178 = 27.5178
    assert c.mixed_convection(0.0, 0.7, Gr=1e7 / 0.7) == pytest.approx(27.5178, rel=1e-5)
    # forced 26 - 2 = 24 (Re = 400, Pr = 8), natural part chosen to be 24 as well:
    # Nu = 2 + (24^3 + 24^3)^(1/3) = 2 + 24 * 2^(1/3) = 32.2382
    nat = (1.0 + (0.469 / 8.0) ** (9 / 16)) ** (4 / 9)   # Churchill's Pr factor at Pr = 8
    Ra = (24.0 * nat / 0.589) ** 4
    assert c.mixed_convection(400.0, 8.0, Gr=Ra / 8.0) == pytest.approx(32.2382, rel=1e-5)


def test_thesis_ice_sphere_spread():
    """REFERENCES.md: ~56 (RM), ~65 (Whitaker), ~46 (M–A) for the thesis's ice sphere."""
    Re = g.reynolds(RHO_W, U_ICE, D_ICE, MU_W)
    Pr = g.prandtl(CP_W, MU_W, K_W)
    assert Re == pytest.approx(2680, rel=0.01)
    assert Pr == pytest.approx(5.4, rel=0.01)
    # RM: 2 + 0.6 * 51.822 * 5.39908^(1/3) (= 1.75437) = 2 + 54.55 = 56.55
    assert c.ranz_marshall(Re, Pr) == pytest.approx(56, rel=0.03)
    # Whitaker at mu_ratio = 1 (the ~65 of REFERENCES.md):
    # 2 + (0.4 * 51.822 + 0.06 * 193.18) * 5.39908^0.4 = 2 + 32.32 * 1.9632 = 65.45
    assert c.whitaker(Re, Pr) == pytest.approx(65, rel=0.03)
    # M–A: 2 + 0.47 * 51.822 * 5.39908^0.36 (= 1.8339) = 2 + 44.67 = 46.69
    assert c.melissari_argyropoulos(Re, Pr) == pytest.approx(46, rel=0.03)


def test_whitaker_viscosity_ratio_of_melting_ice_is_out_of_range():
    CoolProp = pytest.importorskip("CoolProp.CoolProp")
    mu_surface = CoolProp.PropsSI("V", "T", 273.16, "P", 101325.0, "Water")   # ~1.79e-3 Pa s
    mu_ratio = MU_W / mu_surface                                             # ~0.447
    assert mu_ratio == pytest.approx(0.447, abs=0.01)
    Re = g.reynolds(RHO_W, U_ICE, D_ICE, MU_W)
    Pr = g.prandtl(CP_W, MU_W, K_W)
    # 0.447^(1/4) = 0.8177: 2 + 63.45 * 0.8177 = 53.9, below the mu_ratio = 1 value
    assert c.whitaker(Re, Pr, mu_ratio=mu_ratio) == pytest.approx(53.9, rel=0.01)
    warnings = c.check_validity("whitaker", Re, Pr, mu_ratio=mu_ratio)
    assert len(warnings) == 1 and "mu_ratio" in warnings[0]


def test_churchill_against_ht_library():
    ht = pytest.importorskip("ht.conv_free_immersed")
    # ht carries Churchill's turbulent factor {1 + 7.44e-8 Ra / [...]^(16/9)}^(1/12), which
    # differs from 1 by less than 7.44e-8 Ra / 12 < 1e-5 for these Ra = Gr Pr (700 to 960)
    for Pr, Gr in [(0.7, 1e3), (5.4, 150.0), (12.0, 80.0)]:
        assert c.mixed_convection(0.0, Pr, Gr=Gr) == pytest.approx(
            ht.Nu_sphere_Churchill(Pr, Gr), rel=1e-5)


def test_wakao_kaguei_against_ht_library():
    ht = pytest.importorskip("ht.conv_packed_bed")
    for Re, Pr in [(3.0, 0.7), (200.0, 5.4), (2500.0, 0.7)]:
        assert c.wakao_kaguei(Re, Pr) == pytest.approx(ht.Nu_Wakao_Kagei(Re, Pr), rel=1e-12)


RE_GRID = np.concatenate([[0.0], np.logspace(-6, 4.5, 60)])
PR_VALUES = [0.7, 5.4, 50.0]


@pytest.mark.parametrize("name", sorted(c.NUSSELT))
def test_nusselt_registry_properties(name):
    law = c.NUSSELT[name]
    for Pr in PR_VALUES:
        Nu = law(RE_GRID, Pr)
        assert np.all(np.isfinite(Nu)) and np.all(Nu >= 2.0)
        assert Nu[0] == pytest.approx(2.0, rel=1e-12)           # conduction limit
        assert law(1e-10, Pr) == pytest.approx(2.0, rel=1e-4)
        assert np.all(np.diff(Nu) > 0.0)                          # monotone in Re
    assert law(2000.0, 5.4) > law(2000.0, 0.7)                    # and in Pr


@pytest.mark.parametrize("name", sorted(c.NUSSELT))
def test_nusselt_numba_dispatcher_agrees(name):
    law, model_id = c.NUSSELT[name], c.NUSSELT_ID[name]
    for Pr in PR_VALUES:
        expected = law(RE_GRID, Pr)
        got = [c.nusselt_nb(model_id, float(Re), Pr) for Re in RE_GRID]
        np.testing.assert_allclose(got, expected, rtol=1e-13)


def test_nusselt_numba_twins_agree():
    for Re in (0.0, 3.0, 640.0, 2.7e4):
        for Pr in PR_VALUES:
            assert c.ranz_marshall_nb(Re, Pr) == pytest.approx(c.ranz_marshall(Re, Pr), rel=1e-14)
            assert c.wakao_kaguei_nb(Re, Pr) == pytest.approx(c.wakao_kaguei(Re, Pr), rel=1e-14)
            assert c.whitaker_nb(Re, Pr, 2.0) == pytest.approx(
                c.whitaker(Re, Pr, mu_ratio=2.0), rel=1e-14)
            assert c.mixed_convection_nb(Re, Pr, 1e6, 3.0) == pytest.approx(
                c.mixed_convection(Re, Pr, Gr=1e6), rel=1e-14)
            assert c.nusselt_nb(c.NUSSELT_ID["mixed_convection"], Re, Pr, 1e6) == pytest.approx(
                c.mixed_convection(Re, Pr, Gr=1e6), rel=1e-14)
    with pytest.raises(ConfigError):
        c.nusselt_nb(99, 10.0, 1.0)


def test_mixed_convection_limits():
    # Gr = 0 is Ranz–Marshall; natural convection only raises Nu; more Gr, more Nu
    Re = np.array([0.5, 10.0, 300.0])
    np.testing.assert_allclose(c.mixed_convection(Re, 5.4), c.ranz_marshall(Re, 5.4), rtol=1e-14)
    Gr = np.array([1e2, 1e4, 1e6, 1e8])
    Nu = c.mixed_convection(10.0, 5.4, Gr=Gr)
    assert np.all(np.diff(Nu) > 0) and np.all(Nu > c.ranz_marshall(10.0, 5.4))
    # n -> large: the larger of the two convective parts wins
    assert c.mixed_convection(10.0, 5.4, Gr=1e8, n=60.0) == pytest.approx(
        c.mixed_convection(0.0, 5.4, Gr=1e8), rel=1e-3)


# --------------------------------------------------------------------------- validity


def test_validity_ranges():
    assert c.validity("whitaker") == ((3.5, 7.6e4), (0.71, 380.0))
    assert c.validity("melissari_argyropoulos") == ((1e2, 5e4), (3e-3, 10.0))
    assert c.validity("wakao_kaguei")[0] == (3.0, 3000.0)
    assert c.validity("ranz_marshall")[0] == (0.0, 1000.0)
    with pytest.raises(ModelNotAvailableError):
        c.validity("nusselt_of_my_own")


@pytest.mark.parametrize("name", sorted(c.NUSSELT))
def test_check_validity_inside_is_silent_and_outside_warns(name):
    (re_lo, re_hi), (pr_lo, pr_hi) = c.validity(name)
    Re_in = math.sqrt(max(re_lo, 1.0) * re_hi)
    Pr_in = max(pr_lo, 1.0) if math.isinf(pr_hi) else math.sqrt(pr_lo * pr_hi)
    assert c.check_validity(name, Re_in, Pr_in) == []
    warnings = c.check_validity(name, np.array([Re_in, 10.0 * re_hi]), Pr_in)
    assert len(warnings) == 1 and "Re" in warnings[0] and "1 of 2" in warnings[0]
    with pytest.raises(ModelRangeError, match=name):
        c.check_validity(name, 10.0 * re_hi, Pr_in, strict=True)


def test_check_validity_thesis_point_and_extras():
    Re = g.reynolds(RHO_W, U_ICE, D_ICE, MU_W)          # 2686: beyond Ranz–Marshall's 1000
    Pr = g.prandtl(CP_W, MU_W, K_W)
    assert len(c.check_validity("ranz_marshall", Re, Pr)) == 1
    assert c.check_validity("whitaker", Re, Pr) == []
    assert c.check_validity("melissari_argyropoulos", Re, Pr) == []
    assert len(c.check_validity("melissari_argyropoulos", Re, 20.0)) == 1   # Pr > 10
    assert len(c.check_validity("mixed_convection", 10.0, 5.4, Gr=1e11)) == 1  # Ra > 1e11
    assert c.check_validity("mixed_convection", 10.0, 5.4, Gr=1e6) == []
    assert len(c.check_validity("whitaker", 100.0, 1.0, mu_ratio=np.nan)) == 1  # NaN is flagged
    with pytest.raises(ConfigError):
        c.check_validity("ranz_marshall", 10.0, 1.0, Gr=1e5)


# --------------------------------------------------------------------------- single-sphere drag


def test_morsi_alexander_stokes_and_table_rows():
    assert c.drag_coefficient_morsi_alexander(1e-3) == pytest.approx(24.0 / 1e-3, rel=1e-14)
    assert np.isinf(c.drag_coefficient_morsi_alexander(0.0))
    # Re = 200 (row 100-1000): 0.3644 + 98.33/200 - 2778/200^2 = 0.3644 + 0.49165 - 0.06945 = 0.7866
    assert c.drag_coefficient_morsi_alexander(200.0) == pytest.approx(0.7866, rel=1e-12)
    # Re = 2e4 (last row): 0.5191 - 1662.5/2e4 + 5416700/4e8 = 0.5191 - 0.083125 + 0.01354175
    assert c.drag_coefficient_morsi_alexander(2e4) == pytest.approx(0.44951675, rel=1e-12)


# (breakpoint, lower row at the breakpoint, upper row at the breakpoint), by hand from Table 3.2
MA_JUMPS = [
    (0.1, 24 / 0.1, 3.69 + 227.3 + 9.03),                                   # 240 | 240.02
    (1.0, 3.69 + 22.73 + 0.0903, 1.222 + 29.1667 - 3.8889),                 # 26.5103 | 26.4998
    (10.0, 1.222 + 2.91667 - 0.038889, 0.6167 + 4.65 - 1.1667),             # 4.09978 | 4.1000
    (100.0, 0.6167 + 0.465 - 0.011667, 0.3644 + 0.9833 - 0.2778),           # 1.07003 | 1.0699
    (1000.0, 0.3644 + 0.09833 - 0.002778, 0.357 + 0.14862 - 0.0475),        # 0.45995 | 0.45812
    (5000.0, 0.357 + 0.029724 - 0.0019, 0.46 - 0.0981092 + 0.023148),       # 0.38482 | 0.38504
    (1e4, 0.46 - 0.0490546 + 0.005787, 0.5191 - 0.16625 + 0.054167),        # 0.41673 | 0.40702
]


@pytest.mark.parametrize("Re_b, left, right", MA_JUMPS)
def test_morsi_alexander_breakpoint_jumps(Re_b, left, right):
    below = c.drag_coefficient_morsi_alexander(np.nextafter(Re_b, 0.0))
    assert below == pytest.approx(left, rel=1e-12)
    assert c.drag_coefficient_morsi_alexander(Re_b) == pytest.approx(right, rel=1e-12)
    # measured jumps: 0.4 % at Re = 1000 and -2.3 % at Re = 1e4, below 0.1 % elsewhere
    assert abs(right / left - 1.0) < 0.024


def test_morsi_alexander_follows_standard_drag_curve():
    Re = np.logspace(0.0, math.log10(800.0), 400)
    schiller_naumann = 24.0 / Re * (1.0 + 0.15 * Re**0.687)
    ratio = c.drag_coefficient_morsi_alexander(Re) / schiller_naumann
    # measured spread -4.0 % .. +1.9 %; the brief's bound is 15 %
    assert np.all(np.abs(ratio - 1.0) < 0.05)


def test_morsi_alexander_against_fluids_library():
    fluids = pytest.importorskip("fluids.drag")
    for Re in [0.05, 0.1, 0.5, 1.0, 3.0, 10.0, 55.0, 100.0, 640.0, 1000.0, 3e3, 5e3, 7e3, 1e4, 3e4]:
        assert c.drag_coefficient_morsi_alexander(Re) == pytest.approx(
            fluids.Morsi_Alexander(Re), rel=1e-12)


def test_morsi_alexander_numba_agrees():
    Re = np.concatenate([[0.0], np.logspace(-3, 5, 300), c._MA_RE_LOWER])
    expected = c.drag_coefficient_morsi_alexander(Re)
    got = np.array([c.drag_coefficient_morsi_alexander_nb(r) for r in Re])
    np.testing.assert_allclose(got, expected, rtol=1e-14)


def test_relaxation_time():
    # Stokes time: 920 * 0.036^2 / (18 * 800.82e-6) = 1.19232 / 0.01441476 = 82.7152 s
    tau_stokes = 920.0 * 0.036**2 / (18.0 * MU_W)
    assert tau_stokes == pytest.approx(82.7152, rel=1e-5)
    assert c.relaxation_time_s(920.0, 0.036, MU_W, 0.0, np.inf) == pytest.approx(tau_stokes)
    Re = np.array([0.0, 0.05, 200.0])
    Cd = c.drag_coefficient_morsi_alexander(Re)
    tau = c.relaxation_time_s(920.0, 0.036, MU_W, Re, Cd)
    # Re = 0.05: C_d Re = 24 -> Stokes; Re = 200: 24 / (0.7866 * 200) = 0.152555
    np.testing.assert_allclose(tau, tau_stokes * np.array([1.0, 1.0, 24.0 / (0.7866 * 200.0)]),
                               rtol=1e-12)
    for r, cd, t in zip(Re, Cd, tau):
        assert c.relaxation_time_s_nb(920.0, 0.036, MU_W, r, cd) == pytest.approx(t, rel=1e-14)


# --------------------------------------------------------------------------- pairwise drag


def test_wen_yu_drag_coefficient_hand_value():
    # alpha_q Re = 0.9 * 100 = 90; 90^0.687 = 22.0063; 24/90 * (1 + 0.15 * 22.0063) = 1.146954
    assert c.wen_yu_drag_coefficient(0.9, 100.0) == pytest.approx(1.146954, rel=1e-6)
    # alpha_q = 1 is Schiller–Naumann; at Re = 1000 it has fallen to 0.438, below MFiX's 0.44 cap
    assert c.wen_yu_drag_coefficient(1.0, 1000.0) == pytest.approx(0.438288, rel=1e-6)


def test_wen_yu_K_matches_eq48_with_eq49():
    # air on 1 mm particles: Re = 1.2 * 1e-3 * 1.5 / 1.8e-5 = 100
    a_p, a_q, rho, mu, d, v = 0.1, 0.9, 1.2, 1.8e-5, 1e-3, 1.5
    Re = rho * d * v / mu
    eq48 = 0.75 * c.wen_yu_drag_coefficient(a_q, Re) * a_p * a_q * rho * v / d * a_q**-2.65
    # 0.75 * 1.146954 * 0.1 * 0.9 * 1.2 * 1.5 / 1e-3 * 0.9^-2.65 (= 1.322092) = 184.238
    assert eq48 == pytest.approx(184.238, rel=1e-5)
    assert c.wen_yu_K(a_p, a_q, rho, mu, d, v) == pytest.approx(eq48, rel=1e-12)
    assert c.wen_yu_K(a_p, a_q, rho, mu, d, -v) == pytest.approx(eq48, rel=1e-12)
    # zero slip: the Stokes limit 18 mu alpha_p alpha_q^-2.65 / d^2, finite
    assert c.wen_yu_K(a_p, a_q, rho, mu, d, 0.0) == pytest.approx(
        18.0 * mu * a_p * a_q**-2.65 / d**2, rel=1e-12)


def test_ergun_K_hand_value():
    # 150 * 0.4^2 * 1e-3 / (0.6 * 0.01^2) = 0.024 / 6e-5 = 400;  1.75 * 0.4 * 1000 * 0.01 / 0.01 = 700
    assert c.ergun_K(0.4, 0.6, 1000.0, 1e-3, 0.01, 0.01) == pytest.approx(1100.0, rel=1e-12)


def test_gidaspow_branches_and_jump():
    args = (1.2, 1.8e-5, 1e-3, 1.5)
    for a_q in (0.3, 0.6, 0.8):
        assert c.gidaspow_K(1 - a_q, a_q, *args) == c.ergun_K(1 - a_q, a_q, *args)
    for a_q in (np.nextafter(0.8, 1.0), 0.9, 0.999):
        assert c.gidaspow_K(1 - a_q, a_q, *args) == c.wen_yu_K(1 - a_q, a_q, *args)
    # the thesis switch is discontinuous: here Ergun is 1.6x Wen–Yu at alpha_q = 0.8
    # Ergun: 150*0.04*1.8e-5/(0.8*1e-6) + 1.75*0.2*1.2*1.5/1e-3 = 135 + 630 = 765
    # Wen-Yu: Re = 100, alpha_q Re = 80, 80^0.687 = 20.2966, 0.8^-2.65 = 1.80643:
    #   18*1.8e-5*0.2*1.80643/1e-6 * (1 + 0.15*20.2966) = 117.057 * 4.04449 = 473.43
    below = c.gidaspow_K(0.2, 0.8, *args)
    above = c.gidaspow_K(0.2, np.nextafter(0.8, 1.0), *args)
    assert below == pytest.approx(765.0, rel=1e-12)
    assert above == pytest.approx(473.43, rel=1e-4)
    # vectorised across the switch
    a_q = np.array([0.7, 0.85])
    np.testing.assert_allclose(c.gidaspow_K(1 - a_q, a_q, *args),
                               [c.ergun_K(0.3, 0.7, *args), c.wen_yu_K(0.15, 0.85, *args)],
                               rtol=1e-14)


def test_gidaspow_blend():
    args = (1.2, 1.8e-5, 1e-3, 1.5)
    mean = 0.5 * (c.ergun_K(0.2, 0.8, *args) + c.wen_yu_K(0.2, 0.8, *args))
    assert c.gidaspow_blend_K(0.2, 0.8, *args) == pytest.approx(mean, rel=1e-12)
    # away from the switch it recovers the branches: phi(0.5) = arctan(-78.75)/pi + 0.5 = 0.00404
    for a_q in (0.5, 0.97):
        assert c.gidaspow_blend_K(1 - a_q, a_q, *args) == pytest.approx(
            c.gidaspow_K(1 - a_q, a_q, *args), rel=0.01)
    # continuous where Gidaspow jumps: a step of 1e-6 in alpha_q changes K by < 1e-3
    a_q = 0.8 + np.array([-5e-7, 5e-7])
    K = c.gidaspow_blend_K(0.2, a_q, *args)
    assert abs(K[1] / K[0] - 1.0) < 1e-3


PAIR_CASES = [  # alpha_p, alpha_q, rho_q, mu_q, d_p, slip: gas-solid, liquid-solid, gas-liquid
    (0.6, 0.4, 1.2, 1.8e-5, 5e-3, 0.3),
    (0.4, 0.3, 998.0, 1e-3, 0.036, 0.0),
    (0.05, 0.95, 0.4, 4e-5, 2e-3, 2.0),
    (0.2, 0.8, 1.2, 1.8e-5, 1e-3, 1.5),
]


@pytest.mark.parametrize("name", sorted(c.DRAG_PAIR))
def test_drag_pair_registry_properties_and_numba(name):
    law, model_id = c.DRAG_PAIR[name], c.DRAG_PAIR_ID[name]
    for a_p, a_q, rho, mu, d, v in PAIR_CASES:
        K = law(a_p, a_q, rho, mu, d, v)
        assert np.isfinite(K) and K > 0.0
        assert law(a_p, a_q, rho, mu, d, v + 0.5) > K                # more slip, more drag
        assert law(0.0, a_q, rho, mu, d, v) == 0.0                   # no p phase, no drag
        assert c.drag_pair_K_nb(model_id, a_p, a_q, rho, mu, d, v) == pytest.approx(K, rel=1e-13)
    with pytest.raises(ModelRangeError, match="alpha_q"):
        law(0.5, 0.0, 1.2, 1.8e-5, 1e-3, 1.0)
    with pytest.raises(ModelRangeError, match="alpha_p"):
        law(np.array([0.5, -0.01]), 0.5, 1.2, 1.8e-5, 1e-3, 1.0)


def test_gidaspow_numba_twins_on_grid():
    a_q = np.linspace(0.35, 1.0, 27)
    for v in (0.0, 0.05, 3.0):
        K = c.gidaspow_K(1 - a_q, a_q, 1.2, 1.8e-5, 4e-3, v)
        Kb = c.gidaspow_blend_K(1 - a_q, a_q, 1.2, 1.8e-5, 4e-3, v)
        for i, a in enumerate(a_q):
            assert c.gidaspow_K_nb(1 - a, a, 1.2, 1.8e-5, 4e-3, v) == pytest.approx(K[i], rel=1e-13)
            assert c.gidaspow_blend_K_nb(1 - a, a, 1.2, 1.8e-5, 4e-3, v) == pytest.approx(
                Kb[i], rel=1e-13)
    with pytest.raises(ConfigError):
        c.drag_pair_K_nb(99, 0.5, 0.5, 1.2, 1.8e-5, 1e-3, 1.0)


def test_denser_first():
    # slag (2600) vs gas (0.4): slag plays p; liquid vs solid: the denser one plays p
    assert c.denser_first(2600.0, 0.4)
    assert not c.denser_first(0.4, 2600.0)
    np.testing.assert_array_equal(c.denser_first([920.0, 995.67], [995.67, 920.0]), [False, True])


# --------------------------------------------------------------------------- Ergun bed


def test_ergun_pressure_gradient_hand_value():
    # U = 0.1, eps = 0.4, d = 0.01, water-like rho = 1000, mu = 1e-3:
    # 150 * 1e-3 * 0.36 * 0.1 / (0.064 * 1e-4) = 0.0054 / 6.4e-6 = 843.75
    # 1.75 * 1000 * 0.6 * 0.01 / (0.064 * 0.01) = 10.5 / 6.4e-4 = 16406.25     -> 17250 Pa/m
    assert c.ergun_pressure_gradient_Pa_m(0.1, 0.4, 0.01, 1000.0, 1e-3) == pytest.approx(17250.0)
    assert c.ergun_pressure_gradient_Pa_m(-0.1, 0.4, 0.01, 1000.0, 1e-3) == pytest.approx(-17250.0)
    with pytest.raises(ModelRangeError, match="eps"):
        c.ergun_pressure_gradient_Pa_m(0.1, 0.0, 0.01, 1000.0, 1e-3)


def test_ergun_pressure_gradient_equals_gidaspow_ergun_branch():
    """Fixed bed, fluid q with alpha_q = eps, solid p with alpha_p = 1 - eps at rest.

    Steady fluid momentum: -alpha_q dp/dx = K (u_q - u_p), interstitial u_q = U/eps, so
    -dp/dx = K U / eps^2. With Eq. 50,
      K U/eps^2 = 150 (1-eps)^2 mu U / (eps^3 d^2) + 1.75 (1-eps) rho (U/eps) U / (eps^2 d),
    term by term the Ergun equation: the relation is exact.
    """
    eps = np.linspace(0.3, 0.8, 11)[:, None]
    U = np.array([1e-4, 0.01, 0.3, 2.0])[None, :]
    for rho, mu, d in [(1.2, 1.8e-5, 3e-3), (995.67, 800.82e-6, 0.036)]:
        K = c.ergun_K(1.0 - eps, eps, rho, mu, d, U / eps)
        np.testing.assert_allclose(K * U / eps**2,
                                   c.ergun_pressure_gradient_Pa_m(U, eps, d, rho, mu), rtol=1e-13)


# --------------------------------------------------------------------------- droplets, gas–liquid heat


def test_droplet_diameter_area_and_heat():
    # alpha_l = 0.5 in a 1 cm^3 cell: d = (6 * 0.5 * 1e-6 / pi)^(1/3) = (9.5493e-7)^(1/3) = 9.8475e-3 m
    d = c.droplet_diameter_m(0.5, 1e-6, 1e-4)
    assert d == pytest.approx(9.8475e-3, rel=1e-4)
    # floor: an empty cell gets d_min, and zero interfacial area
    d0 = c.droplet_diameter_m(np.array([0.0, 1e-12]), 1e-6, 1e-4)
    np.testing.assert_array_equal(d0, [1e-4, 1e-4])
    np.testing.assert_array_equal(c.interfacial_area_density_1_m(0.0, d0[0]), 0.0)
    # A_i = 6 * 0.5 / 9.8475e-3 = 3 / 9.8475e-3 = 304.65 1/m; one droplet per cell: A_i V_cell = pi d^2
    A_i = c.interfacial_area_density_1_m(0.5, d)
    assert A_i == pytest.approx(304.65, rel=1e-4)
    assert A_i * 1e-6 == pytest.approx(math.pi * d**2, rel=1e-12)
    # Q_lg = 100 * 300 * (400 - 300) = 3e6 W/m^3, and Q_gl = -Q_lg
    assert c.gas_liquid_heat_W_m3(100.0, 300.0, 400.0, 300.0) == pytest.approx(3e6)
    assert c.gas_liquid_heat_W_m3(100.0, 300.0, 300.0, 400.0) == pytest.approx(-3e6)
    with pytest.raises(ModelRangeError, match="alpha_l"):
        c.droplet_diameter_m(1.2, 1e-6, 1e-4)


def test_droplet_diameter_numba_twin_agrees_and_floors():
    """Eq. 51 twin: same as the numpy version, and the 1 mm floor of the thesis UDF."""
    from cdmelt.toolkit.correlations import DROPLET_DIAMETER_MIN_M, droplet_diameter_m, droplet_diameter_nb

    for a in (0.0, 1e-9, 1e-4, 0.05, 0.3):
        assert droplet_diameter_nb(a, 2.7e-5, DROPLET_DIAMETER_MIN_M) == pytest.approx(
            float(droplet_diameter_m(a, 2.7e-5, DROPLET_DIAMETER_MIN_M)), rel=1e-14)
    assert droplet_diameter_nb(0.0, 2.7e-5, DROPLET_DIAMETER_MIN_M) == 1e-3
    # (6 * 0.3 * 2.7e-5 / pi)^(1/3) = (1.54699e-5)^(1/3) = 0.0249170 m
    assert droplet_diameter_nb(0.3, 2.7e-5, DROPLET_DIAMETER_MIN_M) == pytest.approx(0.0249170, rel=1e-5)


def test_particle_h_by_hand_and_its_switches():
    # 36 mm sphere in water at 0.06 m/s (thesis §4.2): rho 996.5, mu 8.7e-4, k 0.6, Pr 5.9 (round numbers for
    # the hand calculation). Re = 996.5 * 0.06 * 0.036 / 8.7e-4 = 2474.07; Ranz-Marshall Nu = 2 + 0.6 Re^0.5 Pr^(1/3)
    # = 2 + 0.6 * 49.7400 * 1.80697 = 55.9272; h = Nu k / d = 932.12 W/(m2 K).
    from cdmelt.toolkit.convection import NU_CONSTANT, particle_h_W_m2K_nb
    rm = c.NUSSELT_ID["ranz_marshall"]
    h = particle_h_W_m2K_nb(0.036, 0.06, 996.5, 8.7e-4, 0.6, 5.9, rm, 0.0, 1.0, 0.0)
    assert h == pytest.approx(932.12, rel=1e-5)
    assert particle_h_W_m2K_nb(0.036, 0.06, 996.5, 8.7e-4, 0.6, 5.9, rm, 0.0, 1.5, 0.0) == pytest.approx(1.5 * h)
    assert particle_h_W_m2K_nb(0.036, 0.06, 996.5, 8.7e-4, 0.6, 5.9, NU_CONSTANT, 2.0, 1.0, 0.0) == \
        pytest.approx(2.0 * 0.6 / 0.036)
    assert particle_h_W_m2K_nb(0.0, 0.06, 996.5, 8.7e-4, 0.6, 5.9, rm, 0.0, 1.0, 0.0) == 0.0
