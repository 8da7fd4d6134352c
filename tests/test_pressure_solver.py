"""Iterative solves of a fluid step's pressure corrections and volume fractions (`fluids.sequence_solve`).

Each system of a sequence is solved to |b - A x| <= 1e-12 |b|, so it meets the direct solution to that
times the condition number; on these grids the measured difference is below 1e-12 of max |x| and the
tests allow 1e-9.
"""
import numpy as np
import pytest

from cdmelt.fullmodel import driver
from cdmelt.fullmodel.fluids.pressure import solve_correction_faces
from cdmelt.fullmodel.fluids.sequence_solve import SequenceSolver
from cdmelt.fullmodel.fluids.solver import SolverSettings
from cdmelt.fullmodel.fluids.volume_fraction import solve_volume_fraction
from cdmelt.fullmodel.grid import Grid, Patch, cylinder_mask
from cdmelt.toolkit.errors import ConfigError

from test_fullmodel_three_fluid import parcel

AGREE = 1e-9  # relative to max |x| of the direct solution


def grid(shape, lengths_m, *, outlet: bool, cylinder: bool) -> Grid:
    patches = {"z-": Patch("inlet", velocity_m_s=0.6), "z+": Patch("outlet")} if outlet else {}
    g = Grid(shape, lengths_m, patches=patches)
    if cylinder:
        g.solid_mask = cylinder_mask(g, min(lengths_m[:2]))
    return g


def face_coefficients(g: Grid, seed: int, spread: float = 1.0) -> list[np.ndarray]:
    """Positive C [m^3/(s Pa)] on the open faces (zero elsewhere), varying by up to ``spread`` + 0.2 fold."""
    rng = np.random.default_rng(seed)
    return [np.where(g.face_open(a), 1e-6 * (0.2 + spread * rng.random(g.face_shape(a))), 0.0) for a in range(3)]


GRIDS = {
    "box with outlet": grid((6, 5, 8), (0.18, 0.15, 0.24), outlet=True, cylinder=False),
    "cylinder with outlet": grid((10, 10, 21), (0.3, 0.3, 0.63), outlet=True, cylinder=True),
    "cylinder, no pressure patch": grid((9, 9, 12), (0.27, 0.27, 0.36), outlet=False, cylinder=True),
}


@pytest.mark.parametrize("method", ["reused_lu", "amg"])
@pytest.mark.parametrize("name", list(GRIDS))
def test_a_sequence_of_pressure_corrections_meets_the_direct_solution(name, method):
    """Five systems as a step's outer iterations pose them (the face coefficients drifting by up to 10 %
    from the first, one interior cell cut off from all its neighbours): each solution meets SuperLU's,
    the cut-off, masked and reference cells hold p' = 0."""
    g = GRIDS[name]
    C0 = face_coefficients(g, seed=1)
    rng = np.random.default_rng(2)
    cut = tuple(s // 2 for s in g.shape)
    solver = SequenceSolver(method, symmetric=True, what="pressure correction")
    for k in range(5):
        C = [c * (1.0 + 0.1 * k / 4 * rng.random(c.shape)) for c in C0]
        for a in range(3):  # the cell `cut` has no face coefficient: it holds p' = 0
            lo = list(cut)
            C[a][tuple(lo)] = 0.0
            lo[a] += 1
            C[a][tuple(lo)] = 0.0
        residual = np.where(g.fluid, rng.standard_normal(g.shape) * 1e-6, 0.0)
        direct = solve_correction_faces(g, C, residual)
        new = solve_correction_faces(g, C, residual, solver=solver)
        assert new[cut] == 0.0 and np.all(new[g.solid_mask] == 0.0)
        if not g.has_pressure_patch():
            assert new.flat[np.flatnonzero(g.fluid)[0]] == 0.0  # the reference cell
        assert np.max(np.abs(new - direct)) <= AGREE * np.max(np.abs(direct))
    # the preconditioners served several systems each (reused_lu: refreshed once after a solve of more
    # than REFRESH_ITERATIONS; measured 2 builds for reused_lu, 1 for amg)
    assert solver.builds <= 2


def test_a_matrix_far_from_the_kept_preconditioner_rebuilds_it():
    """Face coefficients changed a hundredfold at random: the Krylov solve preconditioned by the first
    system's factors does not get there in its iteration limit, the factors are rebuilt, and the solution
    meets SuperLU's."""
    g = GRIDS["cylinder with outlet"]
    solver = SequenceSolver("reused_lu", symmetric=True, what="pressure correction", maxiter=5)
    residual = np.where(g.fluid, np.random.default_rng(3).standard_normal(g.shape), 0.0)
    solve_correction_faces(g, face_coefficients(g, seed=1), residual, solver=solver)
    C = face_coefficients(g, seed=4, spread=100.0)
    direct = solve_correction_faces(g, C, residual)
    new = solve_correction_faces(g, C, residual, solver=solver)
    assert solver.builds == 2
    assert np.max(np.abs(new - direct)) <= AGREE * np.max(np.abs(direct))


@pytest.mark.parametrize("method", ["reused_lu", "jacobi"])
def test_a_sequence_of_volume_fractions_meets_the_direct_solution(method):
    """The liquid fraction of a cylinder draining at up to 2 cm/s with a melt source, three systems of
    drifting velocities, the outlet cells emptied: BiCGSTAB preconditioned by the first system's factors
    ('reused_lu', one factorisation) or by each system's own diagonal ('jacobi', one per system) meets
    SuperLU's fractions."""
    g = GRIDS["cylinder with outlet"]
    rng = np.random.default_rng(5)
    alpha_old = np.where(g.fluid, 0.05 * rng.random(g.shape), 0.0)
    source = np.where(g.fluid, 1e-3 * rng.random(g.shape), 0.0)
    rate = np.zeros(g.shape)
    rate[:, :, 0] = np.inf
    base = [0.02 * (rng.random(g.face_shape(a)) - 0.5 - (a == 2)) * g.face_open(a) for a in range(3)]
    solver = SequenceSolver(method, symmetric=False, what="volume fraction")
    for k in range(3):
        vel = [v * (1.0 + 0.05 * k * rng.random(v.shape)) for v in base]
        kw = dict(alpha_old=alpha_old, vel=vel, S_vol_1_s=source, removal_rate_1_s=rate,
                  inflow_alpha=lambda axis, hi: 0.0, dt=1.0)
        direct = solve_volume_fraction(g, **kw)
        new = solve_volume_fraction(g, **kw, solver=solver)
        assert np.all(new[:, :, 0] == 0.0)
        assert np.max(np.abs(new - direct)) <= AGREE * np.max(np.abs(direct))
    assert solver.builds == (1 if method == "reused_lu" else 3) and solver.direct_fallbacks == 0


def test_bad_solver_names_are_refused():
    with pytest.raises(ConfigError, match="pressure_method"):
        SolverSettings(pressure_method="cg")
    with pytest.raises(ConfigError, match="fraction_method"):
        SolverSettings(fraction_method="amg")  # BiCGSTAB or direct only: the matrix is not symmetric
    with pytest.raises(ConfigError, match="symmetric"):
        SequenceSolver("amg", symmetric=False, what="volume fraction")
    with pytest.raises(ConfigError, match="fluid_pressure_solver"):
        parcel(1.0, "numerics.fluid_pressure_solver=multigrid")


@pytest.mark.parametrize("pressure_solver, fraction_solver, energy_solver", [
    ("reused_lu", "reused_lu", "direct"), ("amg", "reused_lu", "direct"), ("amg", "jacobi", "scaled_bicgstab")])
def test_the_melting_parcel_runs_as_with_the_direct_solvers(pressure_solver, fraction_solver, energy_solver):
    """The melting wax parcel (three fluids) over 3 s with the pressure corrections, the liquid fraction and
    the enthalpies by the named solvers: the same outer iterations, and the state of the direct
    solvers' run to the fluid tolerance's scale (velocities 1e-10 m/s, pressure 1e-9 Pa, temperatures and
    liquid fraction 1e-10 relative; measured: gas 4e-16 m/s, liquid 1.2e-12 m/s, pressure 9e-16 Pa)."""
    runs = []
    for opts in ([], [f"numerics.fluid_pressure_solver={pressure_solver}",
                      f"numerics.fluid_fraction_solver={fraction_solver}",
                      f"numerics.fluid_energy_solver={energy_solver}"]):
        run = driver.FullRun(parcel(1.0, "solids.wax.T_initial_K=321", *opts), packing_cache=None)
        iterations = []
        for _ in range(3):
            run.step()
            iterations.append(run.last["outer_iterations"])
        runs.append((run, iterations))
    (a_run, a_its), (b_run, b_its) = runs
    assert b_run.s.solver.settings.pressure_method == pressure_solver
    assert b_run.s.solver.settings.fraction_method == fraction_solver
    assert b_run.s.solver.settings.energy_method == energy_solver
    assert b_its == a_its
    a, b = a_run.s.state, b_run.s.state
    assert b.fields[1].alpha.max() > 1e-4
    for q in range(2):
        for ax in range(3):
            np.testing.assert_allclose(b.fields[q].vel_m_s[ax], a.fields[q].vel_m_s[ax], rtol=0, atol=1e-10)
        np.testing.assert_allclose(b.temperature_K(q), a.temperature_K(q), rtol=1e-10)
    np.testing.assert_allclose(b.fields[1].alpha, a.fields[1].alpha, rtol=1e-10, atol=1e-16)
    np.testing.assert_allclose(b.p_Pa, a.p_Pa, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b_run.particles.T_K, a_run.particles.T_K, rtol=1e-10)


def test_a_system_the_krylov_solves_miss_is_solved_directly():
    """With no Krylov iterations allowed neither the kept nor a fresh preconditioner gets there: the system
    is solved directly, and the solution is SuperLU's."""
    g = GRIDS["cylinder, no pressure patch"]
    solver = SequenceSolver("reused_lu", symmetric=True, what="pressure correction", maxiter=0)
    C = face_coefficients(g, seed=6)
    residual = np.where(g.fluid, np.random.default_rng(7).standard_normal(g.shape), 0.0)
    new = solve_correction_faces(g, C, residual, solver=solver)
    assert solver.direct_fallbacks == 1 and solver.builds == 2
    np.testing.assert_allclose(new, solve_correction_faces(g, C, residual), rtol=1e-12, atol=1e-14 * np.max(np.abs(new)))


def test_a_system_without_a_jacobi_preconditioner_is_solved_directly():
    """A zero on the diagonal leaves 'jacobi' no preconditioner: the system goes to the direct solve."""
    import scipy.sparse as sp
    A = sp.csr_matrix(np.array([[0.0, 2.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.5, 4.0]]))
    b = np.array([2.0, 3.0, 1.0])
    solver = SequenceSolver("jacobi", symmetric=False, what="volume fraction")
    x = solver.solve(A, b)
    assert solver.direct_fallbacks == 1
    np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-14)
