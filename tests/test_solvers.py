"""Core solvers (enumerate, eig, spg) and face polishing against exact answers."""
import re

import numpy as np
import pytest
import scipy.sparse as sp

import meicp
from meicp import MEiCP, MEiCPError, peer, scenes
from meicp._linalg import largest_eigpair
from meicp._polish import polish
from meicp.instances import random_symmetric


def in_spectrum(lam, spectrum, rel=1e-8):
    return any(abs(lam - s.lam) <= rel * (1 + abs(s.lam)) for s in spectrum)


def test_registry_has_the_core_methods():
    assert {"enumerate", "eig", "spg"} <= set(meicp.methods())


def test_enumeration_finds_the_known_spectrum_of_a_diagonal_eicp():
    # A = diag(a), B = I, F = ∅: x = e_i with λ = a_i (w = 0 off the support); no mixed support
    a = np.array([1.0, 2.0, 4.0])
    spec = meicp.spectrum(MEiCP(np.diag(a), np.eye(3)))
    lams = sorted(s.lam for s in spec)
    assert np.allclose(lams, [1.0, 2.0, 4.0])
    assert all(s.success and s.residual < 1e-15 for s in spec)


def test_enumeration_of_a_2x2_with_closed_form():
    # A = [[0, 1], [1, 0]], B = I: only (1, [1, 1]/√2); x = e1 would give w_2 = −1 < 0
    spec = meicp.spectrum(MEiCP(np.array([[0.0, 1.0], [1.0, 0.0]]), np.eye(2)))
    assert [round(s.lam, 12) for s in spec] == [1.0]
    assert np.allclose(spec[-1].x, [2 ** -0.5, 2 ** -0.5])
    # A = −[[0, 1], [1, 0]]: x = e1, e2 with λ = 0 (w = (0, 1), (1, 0)) and ([1, 1]/√2, −1)
    spec = meicp.spectrum(MEiCP(-np.array([[0.0, 1.0], [1.0, 0.0]]), np.eye(2)))
    assert [round(s.lam, 12) for s in spec] == [-1.0, 0.0, 0.0]


@pytest.mark.parametrize("free_fraction", [0.0, 0.3, 0.7])
@pytest.mark.parametrize("B_kind", ["spd", "diag"])
def test_spg_on_random_instances_is_valid_and_in_the_exact_spectrum(free_fraction, B_kind):
    largest = 0
    for seed in range(60):
        rng = np.random.default_rng(seed)
        p = random_symmetric(int(rng.integers(2, 9)), rng, free_fraction, B_kind)
        spec = meicp.spectrum(p)
        sol = meicp.solve(p, method="spg", tol=1e-10)
        assert sol.success and sol.residual <= 1e-10
        assert in_spectrum(sol.lam, spec)
        assert meicp.residual(p, sol.lam, sol.x) == pytest.approx(sol.residual)
        largest += abs(sol.lam - spec[-1].lam) <= 1e-8 * (1 + abs(spec[-1].lam))
    assert largest >= 45  # one start finds the largest λ on most instances (meicp.bench.largest)


def test_enough_starts_find_the_largest_lambda():
    for seed in range(60):
        rng = np.random.default_rng(1000 + seed)
        p = random_symmetric(int(rng.integers(3, 9)), rng, 0.3 * (seed % 2))
        top = meicp.spectrum(p)[-1].lam
        sol = meicp.solve(p, method="spg", starts=20, seed=seed)
        assert sol.success and sol.lam == pytest.approx(top, rel=1e-9, abs=1e-9)


def test_auto_chooses_and_says_why():
    rng = np.random.default_rng(3)
    small = random_symmetric(5, rng)
    assert "auto chose 'enumerate'" in meicp.solve(small).message
    everything_free = MEiCP(small.A, small.B, free=np.arange(5))
    sol = meicp.solve(everything_free)
    assert "auto chose 'eig'" in sol.message and sol.success
    big = scenes.build("lattice", nx=12, ny=6).problem()
    assert "auto chose 'spg'" in meicp.solve(big).message


def test_eig_fast_path_dense_and_sparse_agree_with_lapack():
    rng = np.random.default_rng(4)
    p = random_symmetric(30, rng, free_fraction=1.0)
    sol = meicp.solve(p, method="eig")
    ref = np.linalg.eigvals(np.linalg.solve(p.B, p.A)).real.max()
    assert sol.success and sol.lam == pytest.approx(ref, rel=1e-10)
    q = scenes.build("lattice", nx=30, ny=16).problem()       # n > DENSE_MAX: the sparse path
    m = q.B.diagonal()[0]                                     # uniform masses: B = m·I
    dense = np.linalg.eigvalsh(q.A.toarray() / m)
    # shifts s put 0, a few, or all eigenvalues above the first shift σ = 0
    for s in (0.0, -dense[-5], 5.0):
        A = q.A + s * q.B
        lam, _, info = largest_eigpair(A, q.B)
        assert info.how == "shift-invert eigsh"
        assert lam == pytest.approx(dense[-1] + s, rel=1e-10, abs=1e-12)
        sol = meicp.solve(MEiCP(A, q.B, free=np.arange(q.n)), method="eig")
        assert sol.success and sol.lam == pytest.approx(dense[-1] + s, rel=1e-10, abs=1e-12)


def test_eig_refuses_complementarity_dofs_clearly():
    p = scenes.build("seed-16").problem()
    with pytest.raises(MEiCPError, match=re.escape("needs every dof free")):
        meicp.solve(p, method="eig")


def test_polish_turns_a_rough_solution_into_an_exact_one():
    rng = np.random.default_rng(7)
    for seed in range(20):
        p = random_symmetric(8, rng, 0.3)
        exact = meicp.spectrum(p)[-1]
        noisy = exact.x + 1e-4 * rng.standard_normal(p.n)
        before = meicp.residual(p, exact.lam + 1e-4, noisy)
        out = polish(p, exact.lam + 1e-4, noisy)
        assert out is not None
        lam, x, info = out
        assert meicp.residual(p, lam, x) < min(1e-13, before)
        assert lam == pytest.approx(exact.lam, rel=1e-10)


def test_polish_starts_no_face_that_does_not_fit_its_deadline(monkeypatch):
    """A face starts only when its estimate fits in what is left (at 10⁶ unknowns a face is a
    minute): with every face counted as costly and the deadline passed, none starts."""
    import meicp._deadline as deadline_module
    import meicp._polish as polish_module
    calls = []
    real = polish_module.eigpairs_near
    monkeypatch.setattr(polish_module, "eigpairs_near",
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(deadline_module, "NEGLIGIBLE", 0.0)
    rng = np.random.default_rng(11)
    counts = []
    for seed in range(30):
        p = random_symmetric(7, rng)
        s = meicp.spectrum(p)[-1]
        x = s.x.copy()
        x[np.flatnonzero(s.x > 1e-8)[:1]] = 0.0
        # a wrong support: several faces without a deadline
        x[p.comp_idx] += 0.3
        calls.clear()
        polish(p, s.lam, x)
        free_run = len(calls)
        calls.clear()
        clock = deadline_module.Deadline(1e-9)
        clock.hard_at = clock.at                   # no slack left either
        assert polish(p, s.lam, x, deadline=clock) is None
        counts.append((free_run, len(calls)))
    assert all(limited == 0 for _, limited in counts)
    assert max(free for free, _ in counts) > 1


def test_polish_repairs_a_wrong_support():
    # the exact solution with its first support index zeroed: polish must find the support again
    # by its active-set rounds (it can cycle on rare instances: the support is the hard part)
    rng = np.random.default_rng(11)
    repaired = tried = 0
    for seed in range(50):
        p = random_symmetric(7, rng)
        s = meicp.spectrum(p)[-1]
        supp = np.flatnonzero(s.x > 1e-8)
        if supp.size < 2:
            continue
        x = s.x.copy()
        x[supp[0]] = 0.0
        out = polish(p, s.lam, x)
        tried += 1
        repaired += out is not None and meicp.residual(p, out[0], out[1]) < 1e-12
    assert tried >= 40 and repaired >= 0.9 * tried


def test_polish_ends_a_tight_cluster_exact_from_a_coarse_pair():
    """NEP_bfw782b's top eigenvalues agree to 1e-8, tighter than the coarse pair's λ error: the
    support is updated from the face pair nearest to a solution within the nearest one's cluster
    (meicp._polish._closest), and the coarse polish's budget ends exact (by the nearest λ alone
    it ended at 3e-5 after its 6 faces, and needed a refinement and 4 more)."""
    from meicp._stages import COARSE_FACES
    p = peer.load("NEP_bfw782b").problem
    coarse = meicp.solve(p, method="spg", tol=1e-6, polish=False)
    assert 1e-10 < coarse.residual <= 1e-6
    lam, x, info = polish(p, coarse.lam, coarse.x, max_faces=COARSE_FACES)
    assert meicp.residual(p, lam, x) <= 1e-13
    assert info["polish_rounds"] <= 3
    assert lam >= coarse.lam


def test_the_closest_face_pair_is_taken_within_the_nearest_ones_cluster_only():
    from meicp._polish import CLUSTER, _closest
    p = MEiCP(np.diag([1.0, 2.0]), np.eye(2))           # ‖A‖₁/‖B‖₁ + |λ| ≈ 3
    x = np.ones(2)
    near, twin, far = (1e-3, 1.0, x), (1e-5, 1.0 + 0.5 * CLUSTER, x), (1e-9, 1.5, x)
    assert _closest([near, twin, far], p) is twin       # the cluster's smallest residual
    assert _closest([near, far], p) is near             # not another λ's
    from meicp import _kernels
    assert _kernels.CLUSTER == CLUSTER                  # the compiled active set's copy


def test_spg_needs_symmetric_spd_and_says_what_to_use_instead():
    p = MEiCP(np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(2))
    with pytest.raises(MEiCPError, match="ipopt"):
        meicp.solve(p, method="spg")
    q = MEiCP(np.eye(2), np.diag([1.0, -1.0]))
    with pytest.raises(MEiCPError, match="positive definite"):
        meicp.solve(q, method="spg")


def test_enumerate_refuses_large_complementarity_sets():
    p = scenes.build("lattice", nx=20, ny=4).problem()
    assert p.comp_idx.size > 16
    with pytest.raises(MEiCPError, match="2\\^\\|C\\|"):
        meicp.solve(p, method="enumerate")


@pytest.mark.parametrize("kwargs, words", [
    (dict(method="lemke"), "unknown method"),
    (dict(tol=-1.0), "tol must be"),
    (dict(starts=0), "starts must be"),
    (dict(maxiter=0), "maxiter"),
    (dict(time_limit=0.0), "time_limit"),
    (dict(x0=np.ones(3)), "x0 must have length"),
    (dict(x0=np.zeros(5)), "nonzero"),
])
def test_solve_rejects_bad_arguments(kwargs, words):
    p = random_symmetric(5, np.random.default_rng(0))
    with pytest.raises(MEiCPError, match=words):
        meicp.solve(p, **kwargs)
    with pytest.raises(MEiCPError, match="takes an MEiCP"):
        meicp.solve(np.eye(3))


def test_time_limit_is_honoured():
    p = scenes.build("lattice", nx=60, ny=30).problem()
    sol = meicp.solve(p, method="spg", time_limit=1e-3, polish=False, start="ones")
    assert "time limit" in sol.message


@pytest.mark.parametrize("name", ["RANDEICP_-1_1_50", "RANDEICP_-10_10_100", "NEP_olm100",
                                  "NEP_tub100", "NEP_lop163", "NEP_rdb200"])
def test_spg_on_small_peer_instances_beats_the_peer_residual_and_lambda(name):
    inst = peer.load(name)
    sol = meicp.solve(inst.problem, method="spg", x0=inst.x0, tol=1e-12)
    assert sol.success and sol.residual <= 1e-12
    # the peer's λ (unshifted) is a valid solution's; ours must be at least as large
    assert sol.lam - inst.shift >= inst.peer["lam"] - 1e-7 * max(1.0, abs(inst.peer["lam"]))


def test_scenes_solve_to_machine_precision():
    for name in ["seed-quad4", "seed-16", "two-layer", "layer-in-matrix", "lattice"]:
        sol = meicp.solve(scenes.build(name).problem())
        assert sol.success and sol.residual < 1e-13, (name, sol)


def test_sparse_and_dense_input_give_the_same_answer():
    rng = np.random.default_rng(5)
    p = random_symmetric(7, rng, 0.3)
    q = MEiCP(sp.csr_matrix(p.A), sp.csr_matrix(p.B), p.free)
    a, b = meicp.solve(p, method="spg"), meicp.solve(q, method="spg")
    assert a.lam == pytest.approx(b.lam, rel=1e-12)


def test_large_face_path_krylov_agrees_with_arpack(monkeypatch):
    """The face solve used from FACE_KRYLOV_MIN unknowns (Rayleigh–Ritz on the shift-invert
    Krylov space of the iterate, one pinned pattern for every face) gives the pair ARPACK's
    shift-invert nearest the iterate's λ gives, exact to round-off."""
    import meicp._polish as polish_module
    from meicp._formulations import spg
    p = scenes.build("lattice", nx=40, ny=20).problem()
    raw = spg.run(p, tol=1e-5)
    lam_arpack, x_arpack, _ = polish(p, raw.lam, raw.x)
    monkeypatch.setattr(polish_module, "FACE_KRYLOV_MIN", 0)
    lam_kry, x_kry, _ = polish(p, raw.lam, raw.x)
    assert meicp.residual(p, lam_kry, x_kry) <= 1e-14
    assert lam_kry == pytest.approx(lam_arpack, rel=1e-10)
    assert abs(x_kry @ x_arpack) == pytest.approx(1.0, abs=1e-8)
