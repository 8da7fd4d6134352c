"""The compiled loops of the fluid step give the numpy forms' results bit for bit (random inputs, grid
shapes with one-cell axes, faces at rest, NaN where a loop must keep numpy's comparison semantics)."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cdmelt.fullmodel.fluids import linsolve, pressure
from cdmelt.fullmodel.fluids import volume_fraction as vf
from cdmelt.fullmodel.fluids.gas import NasaThermo
from cdmelt.fullmodel.fluids.momentum import to_faces
from cdmelt.fullmodel.fluids.solver import _all_within
from cdmelt.fullmodel.grid import sl

SHAPES = [(8, 4, 3), (1, 1, 40), (2, 3, 1)]


def _pad(c, axis):
    return np.concatenate([c[sl(axis, slice(0, 1))], c, c[sl(axis, slice(-1, None))]], axis=axis)


def _donor_is_lo_np(c, u, axis):
    pad = _pad(c, axis)
    lo, hi = pad[sl(axis, slice(None, -1))], pad[sl(axis, slice(1, None))]
    return (u > 0) | ((u == 0) & (lo >= hi))


def _donor_faces_np(c, take_lo, axis):
    pad = _pad(c, axis)
    return np.where(take_lo, pad[sl(axis, slice(None, -1))], pad[sl(axis, slice(1, None))])


def _face_velocity(rng, shape, axis):
    fs = list(shape)
    fs[axis] += 1
    u = rng.normal(size=fs)
    u[rng.uniform(size=fs) < 0.3] = 0.0
    u.flat[0] = np.nan
    return u


@pytest.mark.parametrize("shape", SHAPES)
def test_donor_side_and_face_values(shape):
    rng = np.random.default_rng(1)
    c = rng.integers(0, 3, shape).astype(float)  # ties, so faces at rest compare equal sides
    for a in range(3):
        u = _face_velocity(rng, shape, a)
        lo = vf.donor_is_lo(c, u, a)
        assert lo.dtype == np.bool_ and np.array_equal(lo, _donor_is_lo_np(c, u, a))
        assert np.array_equal(vf.donor_faces(c, lo, a), _donor_faces_np(c, lo, a))


@pytest.mark.parametrize("shape", SHAPES)
def test_upwind_and_primary_face_fractions(shape):
    rng = np.random.default_rng(2)
    alpha = rng.uniform(size=shape)
    void = rng.uniform(0.3, 1.0, shape)
    void[rng.uniform(size=shape) < 0.2] = 0.0
    share = np.clip(alpha / np.where(void > 0, void, 1.0), 0.0, 1.0) * (void > 0)
    vel = [_face_velocity(rng, shape, a) for a in range(3)]

    def inflow(a, hi):
        return 0.3 if hi else 0.7 * (a == 2)

    for a, got in enumerate(vf.upwind_face_alpha(None, alpha, vel, inflow)):
        u = vel[a]
        zero = np.zeros_like(alpha[sl(a, slice(0, 1))])
        want = np.where(u > 0, np.concatenate([zero, alpha], axis=a), np.concatenate([alpha, zero], axis=a))
        first, last = sl(a, slice(0, 1)), sl(a, slice(-1, None))
        want[first] = np.where(u[first] > 0, inflow(a, False), alpha[first])
        want[last] = np.where(u[last] < 0, inflow(a, True), alpha[last])
        assert np.array_equal(got, want)
    for a in range(3):
        u = vel[a]
        want = to_faces(void, a) * _donor_faces_np(share, _donor_is_lo_np(share, u, a), a)
        for end, entering in ((sl(a, slice(0, 1)), u[sl(a, slice(0, 1))] > 0),
                              (sl(a, slice(-1, None)), u[sl(a, slice(-1, None))] < 0)):
            want[end] = np.where(entering, void[end], want[end])
        assert np.array_equal(vf.donor_share_faces(void, share, u, a), want, equal_nan=True)


@pytest.mark.parametrize("shape", SHAPES)
def test_pressure_diagonal_sums_faces_in_numpy_order(shape):
    rng = np.random.default_rng(3)
    C = []
    for a in range(3):
        fs = list(shape)
        fs[a] += 1
        C.append(rng.uniform(0, 1, fs) * 10.0 ** rng.uniform(-8, 8, fs))
    want = np.zeros(shape)
    for a in range(3):
        Ci = C[a][sl(a, slice(1, -1))]
        want[sl(a, slice(None, -1))] += Ci
        want[sl(a, slice(1, None))] += Ci
        want[sl(a, slice(0, 1))] += C[a][sl(a, slice(0, 1))]
        want[sl(a, slice(-1, None))] += C[a][sl(a, slice(-1, None))]
    assert np.array_equal(pressure._face_sums_nb(*C), want)


def test_nasa_polynomials_and_temperature_match_numpy():
    th = NasaThermo()
    rng = np.random.default_rng(4)
    ns = len(th.species)
    for shape in [(40, 1, 1), (5, 4, 3), (2,), ()]:
        T = np.asarray(rng.uniform(250, 3500, shape))
        a = np.where(T > th.T_mid_K, th._high.T.reshape((7, ns) + (1,) * T.ndim),
                     th._low.T.reshape((7, ns) + (1,) * T.ndim))
        h = a[0] + T * (a[1] / 2 + T * (a[2] / 3 + T * (a[3] / 4 + T * a[4] / 5))) + a[5] / T
        cp = a[0] + T * (a[1] + T * (a[2] + T * (a[3] + T * a[4])))
        got_h, got_cp = th._poly(T)
        assert np.array_equal(got_h, h) and np.array_equal(got_cp, cp)
    for shape in [(40, 1, 1), (5, 4, 3)]:
        Y = np.moveaxis(rng.dirichlet(np.ones(ns), size=shape), -1, 0).copy()
        T_true = rng.uniform(300, 2500, shape)
        h = th.enthalpy_J_kg(T_true, Y)
        for guess in (rng.uniform(300, 2500), T_true * rng.uniform(0.5, 1.5, shape)):
            got = th.temperature_K(h, Y, guess)
            assert np.allclose(got, T_true, rtol=1e-10)
            assert np.array_equal(got, _temperature_np(th, h, Y, guess))


def _temperature_np(th, h_target, Y, T_guess):
    """`NasaThermo.temperature_K` by its numpy iteration (all cells in step), whatever the input's shape."""
    lo, hi = th.T_range_K
    T = np.clip(np.broadcast_to(np.asarray(T_guess, float), h_target.shape), lo, hi)
    return th._finish_newton(*th._bracketed_newton_np(h_target, T, th._weights(Y, T.ndim)))


def test_superlu_call_matches_spsolve():
    rng = np.random.default_rng(5)
    for n in (10, 82, 300):
        A = sp.csc_matrix(sp.random(n, n, density=0.05, random_state=n, format="csc") + 3 * sp.identity(n))
        b = rng.normal(size=n)
        b_kept = b.copy()
        assert np.array_equal(linsolve._spsolve(A, b), spla.spsolve(A, b))
        assert np.array_equal(b, b_kept)


def test_all_within_is_finite_and_bounded():
    x = np.array([0.0, -3.0, 2.0])
    assert _all_within(x, 3.0) and not _all_within(x, 2.5)
    assert not _all_within(np.array([1.0, np.nan]), np.inf)
    assert not _all_within(np.array([np.inf]), np.inf)
    assert _all_within(np.array([1, 2]), 2.0)  # not float64: the numpy form


def test_largest_summed_flux_matches_numpy():
    from cdmelt.fullmodel.fluids.solver import FluidSolver

    class Field:
        def __init__(self, vel):
            self.vel_m_s = vel

    rng = np.random.default_rng(6)
    for n_phases in (1, 2, 3):
        fa = [[rng.uniform(size=(9, 4, 3)) for _ in range(3)] for _ in range(n_phases)]
        fields = [Field([rng.normal(size=(9, 4, 3)) for _ in range(3)]) for _ in range(n_phases)]
        for a in range(3):
            want = float(np.max(sum(np.abs(fq[a] * f.vel_m_s[a]) for fq, f in zip(fa, fields))))
            assert FluidSolver._largest_summed_flux(fa, fields, a) == want
    fields[0].vel_m_s[1][2, 1, 0] = np.nan
    assert np.isnan(FluidSolver._largest_summed_flux(fa, fields, 1))
