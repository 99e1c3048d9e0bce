"""The lean path of solve() (meicp._lean, meicp._kernels) returns the Solution the ordinary path
returns: the same λ, x, residual, certificate, status and method, and a message of the same form,
on the problems the other tests solve; what it does not take goes the ordinary way."""
from contextlib import contextmanager

import numpy as np
import pytest

import meicp
from meicp import _compiled, _lean, instances, peer, scenes
from meicp.instances import random_symmetric

pytest.importorskip("numba", reason="the lean path's kernels need numba (meicp[fast])")


@contextmanager
def ordinary_path():
    """solve() as before this path: no lean path and spg's numpy loop."""
    kernels, lean = _compiled._state["kernels"], _lean.LEAN
    _compiled._state["kernels"], _lean.LEAN = None, {}
    try:
        yield
    finally:
        _compiled._state["kernels"], _lean.LEAN = kernels, lean


def problems():
    out = []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        for n in (12, 20, 40, 64, 150):
            out.append(instances.symmetric(rng, n, n // 4))
        out.append(random_symmetric(30, rng, 0.0, "identity"))
        out.append(random_symmetric(25, rng, 0.3, "diag"))
        out.append(random_symmetric(20, rng, 0.5, "spd"))
        out.append(instances.symmetric(rng, 15, 15))            # all free: method "eig"
    out.append(peer.load("RANDEICP_-1_1_50").problem)
    out.append(peer.load("RANDEICP_-10_10_50").problem)
    out += [scenes.build(name).problem() for name in ("seed-quad4", "seed-16")]
    return out


def same(a, b):
    assert a.method == b.method and a.status == b.status and a.success == b.success
    assert a.certified == b.certified and a.upper_bound == pytest.approx(b.upper_bound, rel=1e-12)
    assert a.lam == pytest.approx(b.lam, rel=1e-13, abs=1e-13)
    assert np.abs(a.x - b.x).max() <= 1e-11
    assert abs(a.residual - b.residual) <= 1e-15
    assert a.nit == b.nit
    assert np.abs(a.w - b.w).max() <= 1e-11 * max(1.0, np.abs(b.w).max())
    same_stats(a.stats, b.stats)
    # the message says the same things (its residual printed from each one's own)
    said = a.message.replace(f"{a.residual:.2e}", "#"), b.message.replace(f"{b.residual:.2e}", "#")
    assert said[0] == said[1]


def same_stats(a, b):
    """Every field of Stats: the counts exactly, the estimates of λ's accuracy to round-off."""
    for name in ("reused_setup", "factorizations", "face_solves", "lam_trusted",
                 "equilibration"):
        assert getattr(a, name) == getattr(b, name), name
    for name in ("setup_seconds", "condition", "lam_error_bound"):
        va, vb = getattr(a, name), getattr(b, name)
        assert (np.isnan(va) and np.isnan(vb)) or va == pytest.approx(vb, rel=1e-6), name
    assert len(a.starts) == len(b.starts)
    for (lam_a, res_a), (lam_b, res_b) in zip(a.starts, b.starts):
        if res_b == np.inf:
            # a start dropped at the coarse tolerance stops at an unconverged iterate, where
            # the compiled and the numpy sums' round-off has grown; it is dropped by both
            assert res_a == np.inf and lam_a == pytest.approx(lam_b, rel=1e-8)
        else:
            assert lam_a == pytest.approx(lam_b, rel=1e-13, abs=1e-13)
            assert abs(res_a - res_b) <= 1e-15


def test_the_lean_path_gives_the_ordinary_solution():
    assert _compiled.load() is not None
    for p in problems():
        with ordinary_path():
            before = meicp.solve(p)
        lean = meicp.solve(p)
        same(lean, before)


def test_the_lean_path_is_taken_and_its_answer_is_judged():
    assert _compiled.load() is not None
    p = instances.symmetric(np.random.default_rng(7), 30, 5)
    calls = []
    spg_lean = _lean.LEAN[meicp.registry.get("spg").run]
    lean = {**_lean.LEAN, meicp.registry.get("spg").run:
            lambda call, x0: calls.append(1) or spg_lean(call, x0)}
    saved, _lean.LEAN = _lean.LEAN, lean
    try:
        sol = meicp.solve(p)
    finally:
        _lean.LEAN = saved
    assert calls and sol.success
    assert meicp.residual(p, sol.lam, sol.x) == pytest.approx(sol.residual, abs=1e-16)
    w = sol.lam * (p.B @ sol.x) - p.A @ sol.x
    assert np.allclose(sol.w, w, atol=1e-13)


def test_a_certificate_from_the_lean_path_is_the_ordinary_one():
    # all but two dofs free: the top eigenvector lies in the cone and one Cholesky proves it
    rng = np.random.default_rng(11)
    for _ in range(5):
        p = instances.symmetric(rng, 24, 22)
        with ordinary_path():
            before = meicp.solve(p)
        same(meicp.solve(p), before)


@pytest.mark.parametrize("kwargs", [dict(x0="ones"), dict(start_set=False), dict(maxiter=7),
                                    dict(tol=1e-13), dict(time_limit=60.0)])
def test_the_lean_path_follows_solves_arguments(kwargs):
    p = instances.symmetric(np.random.default_rng(3), 40, 8)
    if kwargs.get("x0") == "ones":
        kwargs = dict(x0=np.ones(p.n))
    with ordinary_path():
        before = meicp.solve(p, method="spg", **kwargs)
    same(meicp.solve(p, method="spg", **kwargs), before)


def test_what_the_lean_path_does_not_take_goes_the_ordinary_way():
    p = instances.symmetric(np.random.default_rng(4), 30, 4)
    call_args = [dict(time_limit=0.5), dict(starts=3, seed=1), dict(verbose=True),
                 dict(memory=5), dict(polish=False)]
    for kwargs in call_args:
        with ordinary_path():
            before = meicp.solve(p, method="spg", **kwargs)
        after = meicp.solve(p, method="spg", **kwargs)
        assert after.lam == pytest.approx(before.lam, rel=1e-12) and after.status == before.status


def test_import_meicp_then_one_solve_does_not_load_numba():
    import subprocess
    import sys
    code = ("import sys, numpy as np, meicp; from meicp import instances; "
            "meicp.solve(instances.symmetric(np.random.default_rng(0), 20, 2)); "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**__import__("os").environ, "MEICP_COMPILED": ""}, check=True)
    assert out.stdout.strip() == "False"


def test_the_kernels_checks_are_the_ordinary_ones():
    from meicp._formulations import spg
    K = _compiled.load()
    rng = np.random.default_rng(9)
    for k in range(200):
        n = int(rng.integers(1, 12))
        A = rng.standard_normal((n, n)) * (10.0 ** rng.integers(-3, 3, n) if k % 2 else 1.0)
        B = np.eye(n) if k % 3 == 0 else np.diag(rng.uniform(0.01, 2.0, n) ** (k % 5))
        p = meicp.MEiCP((A + A.T) / 2, B)
        identity, spreads = K.dense_checks(np.ascontiguousarray(p.A), p.B, 10.0)
        assert identity == _compiled.is_identity(p.B)
        assert spreads == (spg.diagonal_scaling(p) is not None)
    for M in (np.eye(4), np.diag([1.0, 1.0, 2.0]), np.ones((2, 2))):
        assert K.dense_checks(M, M, 10.0)[0] == _compiled.is_identity(M)


def test_the_kernels_eigensolves_of_an_identity_B_are_the_pencils_bits():
    """B = I: the kernels skip dsygvx's and dsygvd's Cholesky factorisation and reduction
    (exact for I) and call dsyevx and dsyevd themselves, with the same bits as scipy's
    eigh(A, I) and eigvalsh(A, I), which the ordinary path calls."""
    import scipy.linalg as sla
    K = _compiled.load()
    rng = np.random.default_rng(12)
    for k in range(60):
        n = int(rng.integers(1, 90))
        S = rng.standard_normal((n, n)) * (10.0 ** rng.integers(-3, 3) if k % 2 else 1.0)
        A, eye = np.ascontiguousarray(S + S.T), np.eye(n)
        il = int(rng.integers(0, n))
        iu = min(n - 1, il + int(rng.integers(0, 6)))
        ok, vals, vecs = K.eigen_pairs(K.lapack_addresses(), A, eye, True, il + 1, iu + 1)
        ref_vals, ref_vecs = sla.eigh(A, eye, subset_by_index=[il, iu])
        assert ok and np.array_equal(vals, ref_vals) and np.array_equal(vecs, ref_vecs)
        ok, every = K.eigen_values(K.lapack_addresses(), A, eye, True)
        assert ok and np.array_equal(every, sla.eigvalsh(A, eye))


def test_the_batchs_spd_check_is_the_ordinary_one():
    from meicp._linalg import is_spd
    rng = np.random.default_rng(10)
    for k in range(300):
        n = int(rng.integers(1, 25))
        S = rng.standard_normal((n, n))
        M = S @ S.T
        if k % 3 == 1:                     # indefinite, or barely definite
            M -= np.linalg.eigvalsh(M).min() * rng.uniform(0.5, 1.5) * np.eye(n)
        if k % 3 == 2:                     # singular
            M[0], M[:, 0] = 0.0, 0.0
        assert _lean.is_spd_dense(M) == is_spd(M)


def test_the_kernels_accuracy_is_pythons():
    """meicp._kernels.lam_accuracy (λ's condition estimate, forward-error bound, rigour, trust)
    equals meicp._accuracy.accuracy on dense problems with B = I, diagonal and full, at pairs
    that are solutions, that are not, and where nothing is estimated."""
    from meicp._accuracy import TRUST, accuracy
    K = _compiled.load()
    rng = np.random.default_rng(12)
    cases = []
    for n in (3, 12, 30, 60):
        for kind in ("identity", "diag", "spd"):
            p = random_symmetric(n, rng, 0.3, kind)
            sol = meicp.solve(p, method="spg")
            cases += [(p, sol.lam, sol.x), (p, sol.lam + 0.1, sol.x + 0.01 * rng.random(n))]
    p = cases[0][0]
    cases += [(p, 1.0, np.zeros(p.n)), (p, np.nan, np.ones(p.n)), (p, 0.0, np.ones(p.n))]
    for p, lam, x in cases:
        A, B, identity, free_mask, _, comp, _ = _lean.dense_form(p)
        got = K.lam_accuracy(K.lapack_addresses(), A, B, identity, free_mask, comp, p.norm_A,
                             p.norm_B, float(lam), x, TRUST)
        want = accuracy(p, lam, x)
        if want.trusted is None:
            assert got[0] == 0.0 and np.isnan(got[1]) and np.isnan(got[2])
            continue
        assert got[0] == 1.0 and bool(got[3]) == want.rigorous
        assert bool(got[4]) == want.trusted
        for value, expected in ((got[1], want.condition), (got[2], want.bound)):
            assert value == expected or value == pytest.approx(expected, rel=1e-12)


def test_the_kernels_checks_of_a_batch_are_the_properties():
    """meicp._lean.prime by the kernel (meicp._kernels.dense_properties) fills a problem's norms,
    symmetry, B's definiteness, its first row-measure spread and its dense form's checks with
    exactly what the properties and functions compute themselves (B's definiteness also where
    the kernel proves it from its Cholesky factor without the eigensolve)."""
    from meicp._equilibrate import ROW_SPREAD, _measure
    from meicp._formulations import spg
    assert _compiled.load() is not None
    rng = np.random.default_rng(13)
    for k in range(300):
        n = int(rng.integers(2, 30))
        A = rng.standard_normal((n, n)) * 10.0 ** rng.integers(-6, 6)
        if k % 2:
            A = (A + A.T) / 2
        if k % 7 == 3:                     # rows of very different size: equilibrated
            d = 10.0 ** rng.integers(-4, 4, n)
            A = d[:, None] * A * d[None, :]
        S = rng.standard_normal((n, n))
        G = S @ S.T * 10.0 ** rng.integers(-8, 8)
        # barely definite: λ_min from 1e-16 to 1e-3 of the largest entry, around the margin of
        # meicp._kernels.PROOF_MARGIN and the threshold n·eps of meicp._linalg.is_spd
        barely = G - np.linalg.eigvalsh(G).min() * np.eye(n) + np.abs(G).max() * 10.0 ** (
            rng.uniform(-16, -3)) * np.eye(n)
        B = [np.eye(n), np.diag(rng.uniform(0.5, 2, n)), S @ S.T / n + np.eye(n),
             G - np.linalg.eigvalsh(G).min() * rng.uniform(0.5, 1.5) * np.eye(n),
             S, (barely + barely.T) / 2][k % 6]
        p = meicp.MEiCP(A, B, np.arange(k % 3))
        fast = meicp.MEiCP(A, B, np.arange(k % 3))
        _lean.prime(fast)
        assert ROW_SPREAD in fast.__dict__
        assert fast.scaled_norms == p.scaled_norms
        assert fast.is_symmetric == p.is_symmetric and fast.B_is_spd == p.B_is_spd, k
        m = _measure(p.A, p.B, np.ones(n))
        assert fast.__dict__[ROW_SPREAD] == m.max() / m.min()
        assert _lean.dense_form(fast)[2] == _compiled.is_identity(p.B)
        if k % 6 < 3:                      # spg's own check, on the B it takes
            assert _lean.dense_form(fast)[6] == (spg.diagonal_scaling(p) is not None)


def test_the_kernels_accuracy_of_a_sparse_problem_is_pythons():
    """meicp._kernels.lam_accuracy_sparse equals meicp._accuracy.accuracy on problems in CSR:
    B diagonal (its own bound), B not diagonal (the dense one), a stored zero on B's diagonal,
    public instances, at solutions and at pairs that are not."""
    import scipy.sparse as sp

    from meicp._accuracy import TRUST, accuracy
    K = _compiled.load()
    rng = np.random.default_rng(14)
    problems = [peer.load(name).problem for name in ("NEP_tub100", "RANDQEICP_0.05_50")]
    for n in (8, 30, 60):
        S = sp.random(n, n, 0.2, random_state=n, format="csr")
        A = sp.csr_matrix((S + S.T) / 2 + sp.eye(n))
        G = sp.random(n, n, 0.1, random_state=n + 1, format="csr")
        full = sp.csr_matrix(G @ G.T + sp.eye(n))
        # diagonal, but with zeros stored at (0, 1) and (1, 0): the bound of a full B_JJ
        d = rng.uniform(0.5, 2, n)
        indptr = np.concatenate([[0, 2, 4], np.arange(5, n + 3)])
        indices = np.concatenate([[0, 1, 0, 1], np.arange(2, n)])
        data = np.concatenate([[d[0], 0.0, 0.0, d[1]], d[2:]])
        zero_stored = sp.csr_matrix((data, indices, indptr), shape=(n, n))
        assert zero_stored.has_canonical_format and zero_stored.nnz == n + 2
        for B in (sp.csr_matrix(sp.diags(d)), full, zero_stored):
            problems.append(meicp.MEiCP(A, B, np.arange(n // 4)))
    for p in problems:
        sol = meicp.solve(p, method="spg")
        Ad, Bd, _, free_mask, _, comp, _ = _lean.dense_form(p)
        for lam, x in ((sol.lam, sol.x), (sol.lam * 1.01, sol.x + 0.01 * rng.random(p.n))):
            got = K.lam_accuracy_sparse(K.lapack_addresses(), _compiled.as_kernel_matrix(p.A),
                                        _compiled.as_kernel_matrix(p.B), Ad, Bd, free_mask,
                                        comp, p.norm_A, p.norm_B, float(lam), x, TRUST)
            want = accuracy(p, lam, x)
            assert got[0] == 1.0 and bool(got[3]) == want.rigorous
            assert bool(got[4]) == want.trusted
            for value, expected in ((got[1], want.condition), (got[2], want.bound)):
                assert value == pytest.approx(expected, rel=1e-12)


def test_a_problem_solved_again_skips_the_row_measure_and_keeps_its_answer(monkeypatch):
    """meicp._equilibrate keeps a problem's row-measure spread at e = 1 with its other checks:
    a second solve() of the same problem does not measure again (balanced rows), and one whose
    rows are far apart is equilibrated again to the same answer."""
    import meicp._equilibrate as eq
    rng = np.random.default_rng(14)
    balanced = instances.symmetric(rng, 30, 7)
    d = 2.0 ** rng.integers(-12, 12, 30)
    spread = meicp.MEiCP(d[:, None] * balanced.A * d, d[:, None] * balanced.B * d, balanced.free)
    first = [meicp.solve(p) for p in (balanced, spread)]
    calls = []
    real = eq._measure
    monkeypatch.setattr(eq, "_measure", lambda *a: calls.append(1) or real(*a))
    again = meicp.solve(balanced)
    assert calls == [] and again.lam == first[0].lam and np.array_equal(again.x, first[0].x)
    again = meicp.solve(spread)
    assert calls and again.lam == first[1].lam and np.array_equal(again.x, first[1].x)
