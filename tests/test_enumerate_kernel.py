"""The compiled enumeration (meicp._kernels.enumerate_faces) follows the Python loop
(meicp._formulations.enumerate._python_faces): the same solutions and the same proven bound to
round-off on random symmetric, mixed and nonsymmetric problems; its enclosure is a proof on
pencils with known spectra; solve() gives the same Solution with it and without; the pruned
symmetric search (interlacing) finds the same largest solution under a valid bound."""
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meicp
from meicp import _compiled, _proofs, instances
from meicp._deadline import Deadline
from meicp._formulations import enumerate as enumeration

pytest.importorskip("numba", reason="the compiled enumeration needs numba (meicp[fast])")

TIGHT = 1e-12


@pytest.fixture(scope="module")
def K():
    kernels = _compiled.load()
    assert kernels is not None
    return kernels


@contextmanager
def python_only():
    """solve() with the compiled kernels off (and not loaded on the way)."""
    saved = dict(_compiled._state)
    _compiled._state.update(kernels=None, tried=True)
    try:
        yield
    finally:
        _compiled._state.update(saved)


def make(family: str, n: int, seed: int) -> meicp.MEiCP:
    rng = np.random.default_rng([seed, n, 22])
    if family == "symmetric":
        return instances.symmetric(rng, n, 0 if n <= 8 else n - 8)
    if family == "mixed":
        return instances.symmetric(rng, n, max(1, n // 4, n - 8))
    return instances.nonsymmetric(rng, n, max(1, n // 4, n - 8))


def same_search(p: meicp.MEiCP, K, prove: bool = True) -> None:
    ref_pairs, ref_U = enumeration._faces(p, 1e-9, prove, compiled_kernels=None)
    got_pairs, got_U = enumeration._faces(p, 1e-9, prove, compiled_kernels=K)
    ref, got = enumeration._unique(ref_pairs), enumeration._unique(got_pairs)
    assert len(got) == len(ref)
    for (lam, x), (lam_ref, x_ref) in zip(got, ref):
        assert lam == pytest.approx(lam_ref, rel=TIGHT, abs=TIGHT)
        assert np.abs(x - x_ref).max() <= 1e-10
    if got_U == ref_U or got_U == pytest.approx(ref_U, rel=TIGHT, abs=TIGHT):
        return
    # a cluster whose eigenvectors are ill-conditioned (a Jordan block) has discs as wide as
    # the rounding of its residual times cond(V): the two bounds agree to a tenth of that width
    top = max(lam for lam, _ in ref) if ref else -np.inf
    assert np.isfinite(ref_U) and abs(got_U - ref_U) <= 0.1 * (ref_U - top), (got_U, ref_U)


def test_the_kernels_constants_are_the_proofs():
    from meicp import _kernels
    assert _kernels.UNIT_ROUNDOFF == _proofs.UNIT_ROUNDOFF
    assert _kernels.UNDERFLOW == _proofs.UNDERFLOW and _kernels.SUM_SLACK == _proofs.SUM_SLACK


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(family=st.sampled_from(["symmetric", "mixed", "nonsymmetric"]),
       n=st.integers(3, 12), seed=st.integers(0, 10 ** 6))
def test_the_kernel_finds_what_the_python_loop_finds(K, family, n, seed):
    same_search(make(family, n, seed), K)


def test_the_kernel_equals_the_python_loop_on_the_enumerate_tests(K):
    from test_enclosure import JORDAN
    rng = np.random.default_rng(2)
    problems = [meicp.MEiCP(JORDAN, np.eye(3)), meicp.MEiCP(-np.eye(3), np.eye(3)),
                meicp.MEiCP(JORDAN, np.eye(3), free=[True, False, False])]
    for _ in range(6):
        S = rng.standard_normal((5, 5))
        problems.append(meicp.MEiCP(rng.standard_normal((5, 5)), S @ S.T / 5 + np.eye(5)))
    # a singular B (a visco-elastic linearization's): infinite eigenvalues α/β, β = 0
    problems.append(meicp.MEiCP(rng.standard_normal((4, 4)), np.diag([1.0, 2.0, 0.0, 0.0]),
                                free=[True, False, False, False]))
    for p in problems:
        for prove in (True, False):
            same_search(p, K, prove)


def test_the_kernels_enclosure_holds_every_eigenvalue(K):
    """On integer pencils with known spectra (tests/test_enclosure.py), each connected union of
    the kernel's discs holds its count of the true eigenvalues, and a disc it calls real holds
    a real one: its enclosure is a proof, as meicp._enclosure's."""
    from test_enclosure import integer_pencil
    rng = np.random.default_rng(5)
    enclosed = 0
    for _ in range(200):
        A, B, values = integer_pencil(rng, int(rng.integers(2, 8)))
        solved, vals, V = K.ggev(K.lapack_addresses(), A, B)
        assert solved
        ok, _, radius, label, real, _, _ = K.enclose(A, B, vals, V)
        if not ok:
            continue
        enclosed += 1
        for c in np.unique(label):
            members = np.flatnonzero(label == c)
            inside = [any(abs(z - vals[k]) <= radius[k] for k in members) for z in values]
            assert sum(inside) == members.size
        for k in np.flatnonzero(real):
            assert values[np.argmin(abs(values - vals[k]))].imag == 0
    assert enclosed >= 190


@pytest.mark.parametrize("family", ["symmetric", "mixed", "nonsymmetric"])
def test_solve_gives_the_same_solution_with_the_kernel_and_without(K, family):
    for seed in range(3):
        p = make(family, 7, seed)
        fast = meicp.solve(p, method="enumerate")
        with python_only():
            slow = meicp.solve(p, method="enumerate")
        assert fast.lam == pytest.approx(slow.lam, rel=TIGHT, abs=TIGHT)
        assert np.abs(fast.x - slow.x).max() <= 1e-10
        assert fast.residual == pytest.approx(slow.residual, abs=1e-15)
        assert (fast.certified, fast.status, fast.success) == (slow.certified, slow.status,
                                                              slow.success)
        # the pruned search's bound counts a pruned face's top: a valid bound, as close
        assert fast.upper_bound >= fast.lam - meicp.certify_gap(p, fast.lam, 1e-10)
        assert fast.upper_bound == pytest.approx(slow.upper_bound, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("family", ["symmetric", "mixed"])
def test_the_pruned_search_finds_the_largest_solution_under_a_valid_bound(K, family):
    """Interlacing prunes: the largest λ and its x are those of the full search, every
    solution lies at or below the pruned U, and fewer solutions are visited on some problem."""
    fewer = 0
    for seed in range(8):
        p = make(family, 9, seed)
        full, U = enumeration.exhaustive(p)
        pruned, U_pruned = enumeration.exhaustive(p, prune=True)
        assert pruned[-1][0] == pytest.approx(full[-1][0], rel=TIGHT, abs=TIGHT)
        assert np.abs(pruned[-1][1] - full[-1][1]).max() <= 1e-10
        assert max(lam for lam, _ in full) <= U_pruned
        assert U_pruned == pytest.approx(U, rel=1e-9, abs=1e-12)
        fewer += len(pruned) < len(full)
    assert fewer >= 1


def test_the_compiled_search_stops_at_its_time_limit(K):
    p = make("symmetric", 12, 0)
    pairs, U = enumeration.exhaustive(p, deadline=Deadline.of(1e-9))
    assert U == np.inf and pairs == []
