"""meicp.largest: every bound proven, every certificate right (against exact enumeration), and
solve()'s default start set on the public sets. The 10⁴-problem run is the bench
`python -m meicp.bench.certify --count 10000`."""
import numpy as np
import pytest
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

import meicp
from meicp import _bounds as bounds
from meicp import _dnn as dnn
from meicp import _proofs as proofs
from meicp import certify_gap, peer, scenes
from meicp._linalg import dense, largest_eigpair
from meicp.bench.certify import FAMILIES, check


@pytest.mark.parametrize("family", FAMILIES)
def test_no_wrong_bound_or_certificate_against_enumeration(family):
    k = FAMILIES.index(family)
    # 24 of the family
    rows = [check(seed) for seed in range(k, len(FAMILIES) * 24, len(FAMILIES))]
    assert not [r for r in rows if r["wrong_bound"] or r["wrong_certificate"]]
    assert all(np.isfinite(r["bound"]) for r in rows)
    if family.startswith("symmetric"):   # the largest found and certified every time
        assert all(r["certified"] and r["found_top"] for r in rows)
    if family.startswith("integer"):     # ties: a multiple top eigenvalue on a face leaves a gap
        assert all(r["found_top"] for r in rows) and np.mean([r["certified"] for r in rows]) >= 0.8


def test_proof_refuses_a_bound_below_the_top_eigenvalue():
    rng = np.random.default_rng(3)
    p = meicp.MEiCP(rng.standard_normal((6, 6)) + rng.standard_normal((6, 6)).T, np.eye(6))
    P = bounds.pencil(p)
    lam = largest_eigpair(P.A, P.B)[0]
    assert not bounds.proves_psd(P, lam - 1e-9 * (1 + abs(lam)))
    U = bounds.proven_bound(P, lam)
    assert lam <= U <= lam + 1e-13 * (P.norm_A + abs(lam))


@pytest.mark.parametrize("sparse", [False, True])
def test_prove_psd_refuses_an_indefinite_matrix_and_proves_a_definite_one(sparse):
    with threadpool_limits(limits=1, user_api="blas"):    # as largest() runs it
        _prove_psd_cases(sparse)


def _prove_psd_cases(sparse):
    rng = np.random.default_rng(5)
    n = 300
    if sparse:       # a permuted band: the proof's margin is that of the band, not of n
        M = sp.diags([-np.ones(n - 1), 2.0 + rng.random(n), -np.ones(n - 1)], [-1, 0, 1],
                     format="csr")
        p = rng.permutation(n)
        M = M[p][:, p]
    else:
        X = rng.standard_normal((n, n))
        M = X @ X.T / n + 0.05 * np.eye(n)
    lo = np.linalg.eigvalsh(M.toarray() if sparse else M)[0]
    eye = sp.identity(n) if sparse else np.eye(n)
    zero = np.zeros(n)
    tight = 1e-12 if sparse else 1e-9      # dense: the margin grows with n (~n²u‖M‖), banded not
    for rel in (1e-6, tight):
        assert proofs.prove_psd(M - lo * (1 - rel) * eye, zero)[0]
        assert not proofs.prove_psd(M - lo * (1 + rel) * eye, zero)[0]
    # a hint far too small is caught by the verification on the factor, never accepted as it is
    ok, hint = proofs.prove_psd(M - lo * (1 - tight) * eye, zero, hint=np.zeros(n))
    assert ok and hint is not None and np.all(hint > 0)
    assert not proofs.prove_psd(M - lo * (1 + tight) * eye, zero, hint=np.zeros(n))[0]


def test_top_eigenvector_signs_are_proven_only_for_a_simple_top_eigenvalue():
    rest = np.arange(3)
    A = np.diag([1.0, 0.5, 0.0])
    Q = np.linalg.qr(np.array([[1.0, 1, 0], [-1, 1, 0], [0, 0, 1]]))[0]   # v₁ = (1, −1, 0)/√2
    A = Q @ A @ Q.T
    vals, vecs = np.linalg.eigh(A)
    assert proofs.top_eigenvector_has_both_signs(A, np.eye(3), vals[-1], vecs[:, -1], vals[-2],
                                                 rest, 1.0, 1.0)
    # a double top eigenvalue: the computed vector is one of many, nothing is proven
    A2 = Q @ np.diag([1.0, 1.0, 0.0]) @ Q.T
    vals, vecs = np.linalg.eigh(A2)
    assert not proofs.top_eigenvector_has_both_signs(A2, np.eye(3), vals[-1], vecs[:, -1],
                                                     vals[-2], rest, 1.0, 1.0)
    # a cluster 1e-14 apart: the eigenvector is not determined well enough to prove its signs
    A3 = Q @ np.diag([1.0, 1.0 - 1e-14, 0.0]) @ Q.T
    vals, vecs = np.linalg.eigh(A3)
    assert not proofs.top_eigenvector_has_both_signs(A3, np.eye(3), vals[-1], vecs[:, -1],
                                                     vals[-2], rest, 1.0, 1.0)


@pytest.mark.parametrize("name", scenes.names())
def test_certifies_seed_scenes(name):
    p = scenes.build(name).problem()
    sol = meicp.largest(p)
    assert sol.success and sol.certified
    assert sol.lam <= sol.upper_bound + certify_gap(p, sol.lam, 1e-12)
    assert meicp.residual(p, sol.lam, sol.x) <= 1e-10


def test_certifies_a_public_instance_by_the_dnn_bound():
    inst = peer.load("RANDEICP_-10_10_50")
    sol = meicp.largest(inst.problem)
    assert sol.certified                        # the unconstrained bound alone is 20 % above
    assert sol.lam - inst.shift > inst.peer["lam"] + 1.0   # 33.32: larger than the peer's 32.00


def _repair_inputs(problem):
    sol = meicp.solve(problem, tol=1e-10)
    P = bounds.pencil(problem)
    return sol, P, dense(P.A), dense(P.B), P.to_pencil(sol.x)


def test_repaired_multiplier_proves_a_public_instance_without_an_sdp():
    # NEP_rdb200: the complementary multiplier grown from N = 0 proves λ, no SCS at all
    p = peer.load("NEP_rdb200").problem
    sol, P, A, B, y = _repair_inputs(p)
    C = P.comp_idx
    N = dnn.repaired(A, B, C, np.zeros((C.size, C.size)), sol.lam, y)
    assert N is not None and N.min() >= 0.0
    support = y[C] > 1e-12 * np.abs(y).max()
    assert not N[np.ix_(support, support)].any()          # complementary to the solution
    w = sol.lam * (B @ y) - A @ y
    assert np.allclose(N[np.ix_(~support, support)] @ y[C][support], np.maximum(w[C][~support], 0),
                       rtol=1e-9, atol=1e-12 * np.abs(w).max())
    U = dnn.repaired_bound(P, A, B, np.zeros_like(N), sol.lam, y)
    assert sol.lam <= U <= sol.lam + certify_gap(p, sol.lam, 1e-10)
    full = meicp.largest(p)
    assert full.certified and "no SDP" in full.extras["bounds"][-1]


def test_failed_repair_leaves_the_search_to_go_on():
    # 2I − Horn: Horn's matrix is copositive but not PSD + nonnegative, so no multiplier proves
    # λ* = 2 (the maximum: Horn's form is >= 0 on the cone and 0 at x = e1 + e2) and the repair
    # gives up; the DNN goes on to SCS and its bound, 2.236 = √5, is a bound
    horn = np.array([[1, -1, 1, 1, -1], [-1, 1, -1, 1, 1], [1, -1, 1, -1, 1],
                     [1, 1, -1, 1, -1], [-1, 1, 1, -1, 1]], dtype=float)
    p = meicp.MEiCP(2.0 * np.eye(5) - horn, np.eye(5))
    sol, P, A, B, y = _repair_inputs(p)
    assert abs(sol.lam - 2.0) <= 1e-12
    assert dnn.repaired(A, B, P.comp_idx, np.zeros((5, 5)), sol.lam, y) is None
    U, info = dnn.dnn_bound(P, sol.lam, sol.x, target=certify_gap(p, sol.lam, 1e-10))
    assert info["dnn"].startswith("SCS") and U >= 2.0
    assert meicp.largest(p).upper_bound >= 2.0
    # a random problem where the repair from N = 0 stalls and SCS's multiplier then certifies
    rng = np.random.default_rng(3)
    for _ in range(5):
        M = rng.uniform(-1, 1, (20, 20))
    q = meicp.MEiCP((M + M.T) / 2, np.eye(20))
    sol, P, A, B, y = _repair_inputs(q)
    assert dnn.repaired(A, B, P.comp_idx, np.zeros((20, 20)), sol.lam, y) is None
    found = meicp.largest(q)
    assert found.certified and "SCS" in found.extras["bounds"][-1]


def test_solve_default_starts_reach_the_peer_without_its_start():
    for name in ("RANDEICP_-10_10_50", "RANDEICP_-10_10_200", "NEP_ck400"):
        inst = peer.load(name)
        sol = meicp.solve(inst.problem, tol=1e-12)
        assert sol.success and sol.lam - inst.shift >= inst.peer["lam"] - 1e-8
    # a quadratic set where ipopt's own start ends lower (3.4294 against 3.5030): the reduction
    inst = peer.load("RANDQEICP_0.10_200")
    sol = meicp.solve(inst.quadratic, tol=1e-12)
    assert sol.success and sol.lam >= inst.peer["lam"] - 1e-8
    assert meicp.residual(inst.quadratic, sol.lam, sol.x) <= 1e-12


def test_solve_certifies_when_the_top_eigenvector_is_in_the_cone():
    sol = meicp.solve(scenes.build("two-layer").problem())
    assert sol.certified and np.isfinite(sol.upper_bound)
    # enumerate has no start set, but its own proof: every face enclosed
    small = meicp.solve(scenes.build("seed-16").problem())
    assert small.method == "enumerate" and small.certified
    assert "every face enclosed" in small.message


def test_a_proof_at_the_top_eigenvalue_is_made_once_and_ends_the_random_starts():
    """NEP_lop163's λ is the top eigenvalue of (A, B): solve() proves it, largest() reuses that
    proof (no second eigensolve), and no random start runs after it (none can beat it)."""
    problem = peer.load("NEP_lop163").problem
    sol = meicp.solve(problem, starts=4, seed=1)
    assert sol.certified and len(sol.stats.starts) == 1
    found = meicp.largest(problem, starts=4)
    assert found.certified and found.upper_bound == sol.upper_bound
    assert found.extras["bounds"] == [f"solve()'s certificate {sol.upper_bound:.12g}"]
    # a random start still runs where the first start is not at the top
    two = meicp.MEiCP(-np.array([[1.0, 2.0], [2.0, 1.0]]), np.eye(2))
    assert len(meicp.solve(two, method="spg", starts=3, seed=1).stats.starts) > 1


def test_largest_refuses_bad_input():
    with pytest.raises(meicp.MEiCPError, match="MEiCP"):
        meicp.largest(np.eye(3))
    with pytest.raises(meicp.MEiCPError, match="time_limit"):
        meicp.largest(meicp.MEiCP(np.eye(2), np.eye(2)), time_limit=-1)
