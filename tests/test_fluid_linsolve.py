"""Stencil matrices of the fluid step: the banded LU, the CSR form and the product agree with scipy's own."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cdmelt.fullmodel.fluids.linsolve import BANDED_MAX_HALF_BANDWIDTH, StencilMatrix, _numbering, assemble, solve


def random_stencil(shape, seed=0, keep_rows=None) -> StencilMatrix:
    """A non-symmetric, diagonally dominant 7-point stencil (an upwinded convection-diffusion operator)."""
    rng = np.random.default_rng(seed)
    links = []
    for a in range(3):
        s = list(shape)
        s[a] -= 1
        links.append((a, -rng.random(s), -rng.random(s)))
    return assemble(shape, 6.5 + rng.random(shape), links, keep_rows=keep_rows)


def reference_csr(A: StencilMatrix) -> sp.csr_matrix:
    """The same matrix entry by entry, from the definition (upper: +axis neighbour of rows [:-1])."""
    idx = np.arange(A.n).reshape(A.shape)
    M = sp.lil_matrix((A.n, A.n))
    M.setdiag(A.diag.ravel())
    for a, upper, lower in A.links:
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[a], hi[a] = slice(None, -1), slice(1, None)
        for i, j, v in zip(idx[tuple(lo)].ravel(), idx[tuple(hi)].ravel(), upper.ravel()):
            M[i, j] = v
        for i, j, v in zip(idx[tuple(hi)].ravel(), idx[tuple(lo)].ravel(), lower.ravel()):
            M[i, j] = v
    return M.tocsr()


@pytest.mark.parametrize("shape", [(9, 4, 3), (3, 4, 9), (4, 9, 1), (1, 1, 5), (2, 2, 2)])
def test_banded_solve_product_and_csr_match_the_entrywise_matrix(shape):
    A = random_stencil(shape)
    M = reference_csr(A)
    assert abs(A.tocsr() - M).max() == 0.0
    x = np.random.default_rng(1).random(A.n)
    np.testing.assert_allclose(A @ x, M @ x, rtol=1e-14, atol=1e-14)
    b = M @ x
    np.testing.assert_allclose(solve(A, b), spla.spsolve(M.tocsc(), b), rtol=1e-12)
    np.testing.assert_allclose(solve(A, b), x, rtol=1e-12)


def test_longest_axis_outermost_gives_the_narrow_band():
    # 3 x 4 x 9 numbered z-outermost: neighbours along x are 4 apart in the band, not 36 as in C order
    assert _numbering((3, 4, 9)).half_band == 12
    assert _numbering((9, 4, 3)).half_band == 12
    assert _numbering((1, 1, 5)).half_band == 1


def test_a_wide_band_goes_to_superlu_with_the_same_solution():
    shape = (9, 9, 9)  # half band 81 > BANDED_MAX_HALF_BANDWIDTH
    assert _numbering(shape).half_band > BANDED_MAX_HALF_BANDWIDTH
    A = random_stencil(shape, seed=3)
    x = np.random.default_rng(4).random(A.n)
    np.testing.assert_allclose(solve(A, A @ x), x, rtol=1e-12)
    np.testing.assert_allclose(solve(A, A @ x, method="bicgstab"), x, rtol=1e-8)


def test_kept_rows_and_an_added_diagonal():
    shape = (5, 3, 2)
    keep = np.ones(shape, bool)
    keep[2, 1, 0] = False  # an isolated row: only its diagonal remains
    A = random_stencil(shape, keep_rows=keep)
    row = A.tocsr()[np.ravel_multi_index((2, 1, 0), shape)]
    assert np.count_nonzero(row.toarray()) == 1
    v = np.arange(A.n, dtype=float)
    B = A.add_diagonal(v)
    np.testing.assert_array_equal(B.tocsr().diagonal(), A.diag.ravel() + v)
    off = (B.tocsr() - sp.diags(B.tocsr().diagonal())) - (A.tocsr() - sp.diags(A.tocsr().diagonal()))
    assert abs(off).max() == 0.0


def test_scaled_bicgstab_meets_the_direct_solution_on_a_phase_coupled_block():
    """Two phases of a 7-point stencil linked face by face by a drag-like coupling (the momentum
    predictor's block), rows scaled over 10 decades as fixed faces and floored phases make them: the
    Jacobi-scaled BiCGSTAB finds a known solution to 1e-12 (measured 9e-13 of |x| about 3; SuperLU on
    the unscaled rows: 3e-8)."""
    from cdmelt.fullmodel.fluids.coupled import block_matrix

    rng = np.random.default_rng(3)
    shape = (8, 7, 9)
    gas, liquid = random_stencil(shape, seed=1), random_stencil(shape, seed=2)
    K = rng.random(gas.n) * 50.0
    A = block_matrix([gas, liquid], {(0, 1): -K, (1, 0): -K})
    A = (sp.diags(10.0 ** rng.uniform(-4, 6, A.shape[0])) @ (A + sp.diags(np.concatenate([K, K])))).tocsr()
    exact = rng.standard_normal(A.shape[0])
    x = solve(A, A @ exact, method="scaled_bicgstab")
    assert np.abs(x - exact).max() < 1e-12 * np.abs(exact).max()


def test_scaled_bicgstab_falls_back_to_the_direct_solve_on_a_zero_diagonal():
    A = sp.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]]))
    np.testing.assert_allclose(solve(A, np.array([2.0, 3.0]), method="scaled_bicgstab"), [3.0, 2.0], rtol=1e-15)


@pytest.mark.parametrize("shape,n_phases", [((5, 4, 8), 2), ((4, 1, 6), 3)])
def test_the_block_matrix_is_scipys_bmat_entry_for_entry(shape, n_phases):
    """The pattern-filled block matrix holds the arrays (indptr, indices, data, to the bit) of scipy.sparse.bmat
    over the stencils' CSR and sp.diags of the links, in CSR and in CSC: the stencils' zero entries (rows of
    ``keep_rows`` False) kept, the links' zeros (fixed faces, dry cells; +0 and -0) dropped."""
    from cdmelt.fullmodel.fluids.coupled import block_matrix

    rng = np.random.default_rng(7)
    A = [random_stencil(shape, seed=q, keep_rows=rng.random(shape) > 0.3) for q in range(n_phases)]
    links = {}
    for q in range(n_phases):
        for r in range(n_phases):
            if q != r and (q, r) != (2, 0):
                v = -rng.random(A[0].n) * (rng.random(A[0].n) > 0.4)
                v[:2] = -0.0
                links[(q, r)] = v
    blocks = [[sp.diags(links[q, r]) if (q, r) in links else None for r in range(n_phases)] for q in range(n_phases)]
    for q in range(n_phases):
        blocks[q][q] = A[q].tocsr()
    reference = sp.bmat(blocks, format="csr")
    for fmt in ("csr", "csc"):
        B, ref = block_matrix(A, links, fmt), reference.asformat(fmt)
        assert B.format == fmt and np.count_nonzero(B.data == 0.0) > 0
        np.testing.assert_array_equal(B.indptr, ref.indptr)
        np.testing.assert_array_equal(B.indices, ref.indices)
        np.testing.assert_array_equal(B.data.view(np.int64), ref.data.view(np.int64))
    x = rng.standard_normal(reference.shape[0])
    np.testing.assert_array_equal(block_matrix([A[0].tocsr()] + A[1:], links) @ x, reference @ x)  # bmat fallback


def test_a_block_link_of_the_wrong_size_is_refused():
    from cdmelt.fullmodel.fluids.coupled import block_matrix

    A = [random_stencil((3, 2, 2), seed=q) for q in range(2)]
    with pytest.raises(ValueError, match="link"):
        block_matrix(A, {(0, 1): np.ones(A[0].n - 1)})
