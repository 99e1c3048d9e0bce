"""The sparse back-end layer: meicp.factorize (SuperLU and MKL PARDISO), meicp._amg and the
large-face eigensolver of meicp._linalg.

Every back-end that can run here is held to the same checks: solve accuracy, the inertia against
dense eigenvalue counts, refactorisation on a fixed pattern. PARDISO comes with the optional
`fast` extra (pip install "meicp[fast]"); its tests skip, saying so, only when it is absent. The
SuperLU fallback is tested whatever is installed, by forcing it.
"""
import logging

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

import meicp
from meicp import _amg as amg
from meicp import _linalg as linalg
from meicp import factorize as fz
from meicp import scenes
from meicp.assembly import bonds, lattice, stiffness_matrix
from meicp.factorize._backends.pardiso import PARDISO_MIN, PardisoFactor

PARDISO = pytest.param("pardiso", marks=pytest.mark.skipif(
    not PardisoFactor.available(),
    reason="MKL PARDISO (the optional `fast` extra) is not installed"))
BACKENDS = ["superlu", PARDISO]


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def random_symmetric_sparse(n, rng, density=0.05, shift=0.0):
    """A sparse symmetric matrix with a full diagonal, indefinite unless shifted."""
    R = sp.random(n, n, density=density, random_state=rng, format="csr")
    S = (R + R.T) * 0.5 + sp.diags_array(rng.uniform(-1.0, 1.0, n) + shift)
    return sp.csr_matrix(S)


def dense_inertia(S):
    ev = np.linalg.eigvalsh(S.toarray())
    tiny = 1e-10 * np.abs(ev).max()
    return int((ev > tiny).sum()), int((ev < -tiny).sum()), int((np.abs(ev) <= tiny).sum())


@pytest.mark.parametrize("backend", BACKENDS)
def test_solves_are_accurate_spd_and_indefinite(backend, rng):
    for kind, shift in (("spd", 6.0), ("symmetric", 0.0)):
        S = random_symmetric_sparse(300, rng, shift=shift)
        f = fz.factorize(S, kind, backend=backend)
        assert f.backend == backend
        b = rng.standard_normal(300)
        x = f.solve(b)
        assert np.abs(S @ x - b).max() <= 1e-11 * np.abs(S).max() * np.abs(x).max()
        B = rng.standard_normal((300, 3))                          # several right-hand sides
        assert np.allclose(S @ f.solve(B), B, atol=1e-10)
        assert np.allclose(S @ (f.operator() @ b), b, atol=1e-10)


@pytest.mark.parametrize("backend", BACKENDS)
def test_inertia_matches_dense_eigenvalue_counts(backend, rng):
    for seed in range(8):
        r = np.random.default_rng(seed)
        S = random_symmetric_sparse(int(r.integers(20, 200)), r, shift=float(r.uniform(-1, 1)))
        f = fz.factorize(S, "symmetric", backend=backend)
        assert f.inertia == dense_inertia(S)
    # a shifted lattice pencil: the count of eigenvalues of (A, B) above σ (Sylvester)
    p = scenes.build("lattice", nx=16, ny=8).problem()
    ev = np.linalg.eigvalsh(p.A.toarray() / p.B.diagonal()[0])
    sigma = float(ev[-7] + ev[-6]) / 2                                # 6 eigenvalues above σ
    f = fz.factorize((p.A - sigma * p.B).tocsr(), "symmetric", backend=backend)
    assert f.inertia[0] == 6 and f.inertia[2] == 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_refactorization_on_the_same_pattern(backend, rng):
    S = random_symmetric_sparse(200, rng, shift=0.5)
    f = fz.factorize(S, "symmetric", backend=backend)
    S2 = S.copy()
    S2.data = S2.data * rng.uniform(0.5, 2.0, S2.data.size)      # same pattern, new values
    S2 = sp.csr_matrix((S2 + S2.T) * 0.5)
    b = rng.standard_normal(200)
    f.refactorize(S2)
    assert np.allclose(S2 @ f.solve(b), b, atol=1e-10)
    assert f.inertia == dense_inertia(S2)
    S3 = S + sp.eye(200, k=100) + sp.eye(200, k=-100)               # a new pattern: refused
    with pytest.raises(ValueError, match="same sparsity pattern"):
        f.refactorize(S3)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_diagonal_with_unstored_zeros(backend, rng):
    """PARDISO needs every diagonal entry stored: zeros the matrix does not store are added (and
    kept through a refactorisation)."""
    S = random_symmetric_sparse(120, rng, shift=0.0).tolil()
    S.setdiag(0.0)
    S[np.arange(0, 120, 2), np.arange(0, 120, 2)] = 3.0           # half the diagonal stored
    S = sp.csr_matrix(S)
    S.eliminate_zeros()
    assert np.count_nonzero(S.diagonal()) == 60 and S.nnz < 120 * 120
    f = fz.factorize(S, "symmetric", backend=backend)
    b = rng.standard_normal(120)
    assert np.allclose(S @ f.solve(b), b, atol=1e-9)
    assert f.inertia in (None, dense_inertia(S))        # None: pivots off the diagonal / perturbed
    S2 = S.copy()
    S2.data *= 2.0
    f.refactorize(S2)
    assert np.allclose(S2 @ f.solve(b), b, atol=1e-9)


def test_pardiso_spd_mode_refuses_an_indefinite_matrix(rng):
    if not PardisoFactor.available():
        pytest.skip("MKL PARDISO (the optional `fast` extra) is not installed")
    S = random_symmetric_sparse(100, rng, shift=0.0)
    with pytest.raises(fz.SingularMatrix, match="not positive definite"):
        fz.factorize(S, "spd", backend="pardiso")


def test_superlu_is_forced_by_the_environment_and_the_fallback_says_so_once(monkeypatch, caplog):
    monkeypatch.setenv(fz.ENV, "superlu")
    assert fz.choose(10 ** 6) == "superlu"
    monkeypatch.delenv(fz.ENV)
    assert fz.choose(PARDISO_MIN - 1) == "superlu"               # small: SuperLU regardless
    monkeypatch.setattr(PardisoFactor, "available", classmethod(lambda cls: False))
    monkeypatch.setattr(fz._core, "_said_missing", set())
    with caplog.at_level(logging.WARNING, logger="meicp"):
        assert fz.choose(PARDISO_MIN) == "superlu"
        assert fz.choose(10 ** 6) == "superlu"
    notes = [r for r in caplog.records if "PARDISO is not installed" in r.message]
    assert len(notes) == 1 and "meicp[fast]" in notes[0].message
    with pytest.raises(meicp.BackendUnavailable, match="not installed"):
        fz.choose(100, "pardiso")
    with pytest.raises(meicp.InputError, match="unknown factorisation back-end"):
        fz.choose(100, "umfpack")


@pytest.mark.parametrize("backend", BACKENDS)
def test_solve_is_the_same_on_every_backend(backend, monkeypatch):
    """spg with face polish on a lattice large enough for PARDISO (and the Krylov face path)."""
    import meicp._polish as polish_module
    monkeypatch.setenv(fz.ENV, backend)
    monkeypatch.setattr(polish_module, "FACE_KRYLOV_MIN", 0)
    p = scenes.build("lattice", nx=60, ny=30).problem()
    sol = meicp.solve(p, method="spg")
    assert sol.success and sol.residual <= 1e-14
    monkeypatch.setenv(fz.ENV, "superlu")
    monkeypatch.setattr(polish_module, "FACE_KRYLOV_MIN", 10 ** 9)
    ref = meicp.solve(p, method="spg")
    assert sol.lam == pytest.approx(ref.lam, rel=1e-10)


def test_rigid_body_modes_are_the_null_space_of_a_free_lattice():
    pts = lattice(7, 5) + np.random.default_rng(0).uniform(-0.1, 0.1, (35, 2))
    K = stiffness_matrix(pts, bonds(pts, 1.5), 1.0)
    modes = amg.rigid_body_modes(pts, np.arange(70))
    assert modes.shape == (70, 3) and np.linalg.matrix_rank(modes) == 3
    assert np.abs(K @ modes).max() <= 1e-12 * abs(K).max() * np.abs(modes).max()
    # on kept dofs with signs: the same vectors, restricted and flipped
    kept, sign = np.arange(0, 70, 3), np.where(np.arange(0, 70, 3) % 2, -1.0, 1.0)
    assert np.array_equal(amg.rigid_body_modes(pts, kept, sign), modes[kept] * sign[:, None])


@pytest.fixture
def one_blas_thread():
    """As meicp.solve runs (small dense products on many threads were 10-100× slower here)."""
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def test_amg_lobpcg_agrees_with_shift_invert_on_a_lattice(monkeypatch, one_blas_thread):
    p = scenes.build("lattice", nx=40, ny=20).problem()
    lam_si, x_si, info_si = linalg.largest_eigpair(p.A, p.B)
    assert info_si.how == "shift-invert eigsh"
    found = amg.lowest_eigpair(-p.A, p.B, p.near_null_space, rtol=1e-12)
    assert found is not None
    mu, x, info = found
    assert -mu == pytest.approx(lam_si, rel=1e-9) and abs(x @ x_si) == pytest.approx(1.0, abs=1e-6)
    assert info.residual <= 1e-12 and info.iterations < 100
    monkeypatch.setattr(linalg, "AMG_MIN", 0)        # largest_eigpair takes it given modes
    lam, _, how = linalg.largest_eigpair(p.A, p.B, near_null=p.near_null_space)
    assert how.how == "AMG-preconditioned LOBPCG" and lam == pytest.approx(lam_si, rel=1e-9)
    # not a stiffness (a nonpositive diagonal): no AMG, the caller factorises
    assert amg.lowest_eigpair(p.A, p.B, p.near_null_space) is None


@pytest.mark.parametrize("lumped", [True, False])
@pytest.mark.parametrize("backend", BACKENDS)
def test_face_eigensolver_pins_instead_of_extracting(backend, lumped, monkeypatch, rng):
    """A face solved on the full pattern with its other dofs pinned has the eigenpairs of the
    extracted face pencil (dense reference), and a second face refactorises the same pattern;
    with a lumped (diagonal) B and with a consistent one (B = M + εK, A's pattern)."""
    monkeypatch.setenv(fz.ENV, backend)
    q = scenes.build("lattice", nx=12, ny=6).problem()
    B = q.B if lumped else sp.csr_matrix(q.B - 0.05 * q.A)
    p = meicp.MEiCP(q.A, B, q.free)
    faces = linalg.FaceEigensolver(p.A, p.B)
    for drop in (p.comp_idx[::2], p.comp_idx[1::3]):
        keep = np.ones(p.n, dtype=bool)
        keep[drop] = False
        J = np.flatnonzero(keep)
        ev, V = sla.eigh(p.A[J][:, J].toarray(), p.B[J][:, J].toarray())
        x0 = np.zeros(p.n)
        x0[J] = V[:, -3] + 1e-3 * rng.standard_normal(J.size)     # near the third from the top
        lam, x = faces.pairs(keep, x0, 0.0)[0]
        assert lam == pytest.approx(ev[-3], rel=1e-12)
        assert np.all(x[~keep] == 0.0)
        r = p.A @ x - lam * (p.B @ x)
        assert np.abs(r[keep]).max() <= 1e-14 * (p.norm_A + abs(lam) * p.norm_B)
    assert faces.factorizations == 2


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_nearly_singular_shift_is_refactorised_with_less_perturbation(backend, rng):
    """A shift next to an eigenvalue: PARDISO perturbs a pivot at its default 1e-8 and may
    factorise again at 1e-13 (meicp._linalg.eigpairs_near keeps the better eigenpairs);
    SuperLU perturbs nothing and says so."""
    S = random_symmetric_sparse(200, rng, shift=0.0)
    vals, vecs = np.linalg.eigh(S.toarray())
    M = sp.csr_matrix(S - (vals[100] + 1e-12 * abs(vals).max()) * sp.identity(200))
    f = fz.factorize(M, "symmetric", backend=backend)
    if backend == "superlu":
        assert not f.perturbed and not f.refactor_less_perturbed()
        return
    assert f.perturbed and f.inertia is None          # one pivot, at this shift
    assert f.refactor_less_perturbed() and not f.refactor_less_perturbed()
    b = rng.standard_normal(200)
    x = f.solve(b)                                      # backward stable still
    assert np.linalg.norm(M @ x - b) <= 1e-10 * np.linalg.norm(M.toarray(), 2) * np.linalg.norm(x)


@pytest.mark.parametrize("backend", BACKENDS)
def test_shift_invert_face_pairs_reach_round_off_on_either_back_end(backend):
    """RANDQEICP_0.70_400's polish under a time limit (where PARDISO is chosen for its
    prediction) ended at a residual of 5e-12 from one perturbed pivot; it ends at 1e-15 as
    with SuperLU once the face is factorised again with less perturbation."""
    from meicp import peer
    problem = peer.load("RANDQEICP_0.70_400").problem
    with fz.forced(backend):
        sol = meicp.solve(problem, method="spg", time_limit=300.0)
    assert sol.success and sol.residual <= 1e-14
