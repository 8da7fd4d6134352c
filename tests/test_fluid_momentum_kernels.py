"""The compiled momentum assembly and continuity residual give bitwise the numpy forms' results.

The numpy forms of the links (`links_numpy` below) and of the system's tail (`assemble_component`'s
path for fields that are not float64 grid arrays) are the references; fields carry NaN-free random
values with signed zeros, on grids with walls, inlets, outlets, symmetry planes and masked cells.
"""
import types

import numpy as np
import pytest

from cdmelt.fullmodel.fluids import momentum
from cdmelt.fullmodel.fluids.momentum import to_faces
from cdmelt.fullmodel.fluids.volume_fraction import continuity_residual_m3_s
from cdmelt.fullmodel.grid import Grid, Patch, sl

CASES = [
    ((4, 3, 5), {"z-": Patch("inlet", velocity_m_s=0.2), "z+": Patch("outlet", p_Pa=10.0, backflow="total_pressure")},
     True),
    ((6, 1, 4), {"x-": Patch("inlet", velocity_m_s=-0.1), "x+": Patch("outlet"), "y-": Patch("symmetry")}, False),
    ((1, 1, 7), {"z+": Patch("outlet")}, False),
]


def links_numpy(grid, d, geo, mu_alpha, mass_flux):
    """(a_nb_sum, a_P, links) of the d-momentum in numpy, the reference of `momentum._links_nb`."""
    S = grid.face_shape(d)
    active, wd, solid_face = ~geo.fixed, geo.wd, geo.solid_face
    a_nb_sum, a_P, links = np.zeros(S), np.zeros(S), []

    def link(a, coef_lo_row, coef_hi_row):
        lo_rows, hi_rows = sl(a, slice(None, -1)), sl(a, slice(1, None))
        c_hi = coef_hi_row * active[lo_rows]
        c_lo = coef_lo_row * active[hi_rows]
        a_nb_sum[lo_rows] += c_hi
        a_nb_sum[hi_rows] += c_lo
        links.append((a, -c_hi, -c_lo))

    mu_alpha_d = to_faces(mu_alpha, d)
    for a in range(3):
        area = geo.area[a]
        if a == d:
            Fc = 0.5 * (mass_flux[d][sl(d, slice(None, -1))] + mass_flux[d][sl(d, slice(1, None))])
            D = mu_alpha * area / grid.h[d]
            link(a, D + np.maximum(Fc, 0.0), D + np.maximum(-Fc, 0.0))
            continue
        if S[a] > 1:
            Fad = to_faces(mass_flux[a], d)[sl(a, slice(1, -1))] * wd[sl(a, slice(None, -1))]
            m_lo, m_hi = mu_alpha_d[sl(a, slice(None, -1))], mu_alpha_d[sl(a, slice(1, None))]
            one_solid = solid_face[sl(a, slice(None, -1))] ^ solid_face[sl(a, slice(1, None))]
            mu_edge = np.where(one_solid, np.maximum(m_lo, m_hi), 0.5 * (m_lo + m_hi))
            D = mu_edge * area * wd[sl(a, slice(None, -1))] / grid.h[a] * np.where(one_solid, 2.0, 1.0)
            link(a, D + np.maximum(Fad, 0.0), D + np.maximum(-Fad, 0.0))
        for hi, end in ((False, slice(0, 1)), (True, slice(-1, None))):
            patch, rows = grid.patch(a, hi), sl(a, end)
            if patch.kind in ("wall", "inlet"):
                a_P[rows] += 2.0 * mu_alpha_d[rows] * area * wd[rows] / grid.h[a]
            if patch.kind == "inlet":
                F_b = to_faces(mass_flux[a], d)[rows]
                a_P[rows] += np.maximum(-F_b if hi else F_b, 0.0) * wd[rows]
    return a_nb_sum, a_P, links


def random_inputs(rng, grid, d):
    shape, S = grid.shape, grid.face_shape(d)
    alpha = rng.random(shape)
    alpha.flat[0] = -0.0
    mass_flux = [rng.normal(size=grid.face_shape(a)) for a in range(3)]
    mass_flux[d].flat[0], mass_flux[d].flat[-1] = 0.0, -0.0
    mu = rng.random(shape)
    mu.flat[-1] = 0.0
    coupling = types.SimpleNamespace(K_kg_m3s=rng.random(shape), S_mass_kg_m3s=rng.random(shape),
                                     v_p_m_s=[rng.normal(size=shape) for _ in range(3)],
                                     S_momentum_N_m3=[rng.normal(size=shape) for _ in range(3)])
    return dict(rho=1000.0, alpha=alpha, alpha_old=rng.random(shape), mu_eff=mu, mass_flux=mass_flux,
                u_old=rng.normal(size=S), u_prev=rng.normal(size=S), p=rng.normal(size=shape), coupling=coupling,
                dt=0.1, relax=0.7, gravity_m_s2=(0.0, 0.0, -9.81))


def assemble(grid, d, kw):
    """`momentum.assemble_component` of the keyword inputs of `random_inputs` (and a variant's additions)."""
    fields = momentum.PhaseFields(*(kw.get(k) for k in momentum.PhaseFields._fields))
    step = momentum.StepControls(*(kw[k] for k in ("dt", "relax", "gravity_m_s2")), kw.get("consistent", True),
                                 kw.get("alpha_floor", 0.0))
    faces = momentum.FaceTerms(*(kw.get(k) for k in momentum.FaceTerms._fields))
    return momentum.assemble_component(grid, d, fields, kw["p"], kw["coupling"], step, faces)


def same(x, y) -> bool:
    x, y = np.asarray(x), np.asarray(y)
    return x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()


@pytest.mark.parametrize("case", range(len(CASES)))
def test_links_kernel_is_bitwise_the_numpy_form(case):
    shape, patches, masked = CASES[case]
    rng = np.random.default_rng(case)
    grid = Grid(shape, (0.3, 0.2, 0.5), patches=patches, solid_mask=(rng.random(shape) < 0.2) if masked else None)
    for d in range(3):
        kw = random_inputs(rng, grid, d)
        geo = momentum.component_geometry(grid, d)
        mu_alpha = kw["mu_eff"] * kw["alpha"]
        ref_sum, ref_P, ref_links = links_numpy(grid, d, geo, mu_alpha, kw["mass_flux"])
        a_nb_sum, a_P, *ul = momentum._links_nb(d, geo.kernel, mu_alpha, to_faces(mu_alpha, d), *kw["mass_flux"])
        assert same(a_nb_sum, ref_sum) and same(a_P, ref_P)
        for a, upper, lower in ref_links:
            assert same(ul[2 * a], upper) and same(ul[2 * a + 1], lower)


@pytest.mark.parametrize("variant", ["plain", "simple_extra_diag", "gas_face_terms"])
def test_system_kernel_is_bitwise_the_numpy_form(variant, monkeypatch):
    rng = np.random.default_rng(11)
    shape, patches, _ = CASES[0]
    grid = Grid(shape, (0.3, 0.2, 0.5), patches=patches, solid_mask=rng.random(shape) < 0.2)
    for d in range(3):
        kw = random_inputs(rng, grid, d)
        S = grid.face_shape(d)
        if variant == "simple_extra_diag":
            kw.update(extra_diag=rng.random(S), alpha_floor=1e-3, drag_weight=rng.random(shape), consistent=False)
        if variant == "gas_face_terms":
            kw.update(rho=rng.random(S) + 1.0, rho_old=rng.random(S) + 1.0, alpha_face=rng.random(S),
                      particle_K_face=rng.random(S))
        compiled = assemble(grid, d, kw)
        with monkeypatch.context() as m:
            m.setattr(momentum, "_is_grid_field", lambda x: False)  # the numpy form
            reference = assemble(grid, d, kw)
        for name in ("b", "d_coef", "denom", "weight", "fixed"):
            assert same(getattr(compiled, name), getattr(reference, name)), name
        assert same(compiled.A.diag, reference.A.diag)
        assert [a for a, _, _ in compiled.A.links] == [a for a, _, _ in reference.A.links]
        for (_, u1, l1), (_, u2, l2) in zip(compiled.A.links, reference.A.links):
            assert same(u1, u2) and same(l1, l2)


def test_continuity_residual_kernel_is_bitwise_the_numpy_form():
    rng = np.random.default_rng(5)
    for shape in [(4, 3, 5), (1, 1, 6), (5, 2, 1)]:
        grid = Grid(shape, (0.3, 0.2, 0.5), solid_mask=rng.random(shape) < 0.3)
        alpha, alpha_old, S_vol = rng.random(shape), rng.random(shape), rng.normal(size=shape)
        face_alpha = [rng.random(grid.face_shape(a)) for a in range(3)]
        vel = [rng.normal(size=grid.face_shape(a)) for a in range(3)]
        vel[0].flat[:3] = [-0.0, 0.0, -0.0]
        got = continuity_residual_m3_s(grid, alpha=alpha, alpha_old=alpha_old, face_alpha=face_alpha, vel=vel,
                                       S_vol_1_s=S_vol, dt=0.1)
        V = grid.cell_volume_m3
        div = sum(np.diff(face_alpha[a] * grid.face_area_m2(a) * vel[a], axis=a) for a in range(3))
        assert same(got, np.where(grid.fluid, (alpha - alpha_old) * V / 0.1 + div - S_vol * V, 0.0))
