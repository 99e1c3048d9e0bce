"""Methods 'clarabel' and 'cvxpy': the QP (LCP) shifted inverse iteration of formulations/qp.md.

Every claim is checked against exact enumeration (meicp.spectrum) on small instances, against
spg on the same instances, and on small peer-data instances; the CVXPY version must produce the
direct version's iterates. No timings are asserted.
"""
import sys

import numpy as np
import pytest
import scipy.sparse as sp

import meicp
from meicp import MEiCP, MEiCPError, QuadraticMEiCP, peer, residual, scenes
from meicp._deadline import Deadline
from meicp._formulations import _cone_iteration as iteration
from meicp._formulations import qp, qp_cvxpy
from meicp._linalg import largest_eigpair

TOL = 1e-10


def random_instance(seed: int, n: int, n_free: int) -> MEiCP:
    """Symmetric A (entries of both signs), SPD B, the last n_free indices free."""
    rng = np.random.default_rng(seed)
    A = rng.uniform(-1.0, 1.0, (n, n))
    A = (A + A.T) / 2
    M = rng.uniform(-1.0, 1.0, (n, n))
    B = M @ M.T / n + np.eye(n)
    return MEiCP(A, B, free=np.arange(n - n_free, n),
                 name=f"random(seed={seed}, n={n}, |F|={n_free})")


# (n, |F|): pure and mixed
SHAPES = [(6, 0), (8, 0), (9, 0), (7, 2), (9, 3), (10, 4)]
SMALL = [random_instance(seed, n, f) for seed, (n, f) in enumerate(SHAPES)]
SMALL.append(scenes.build("seed-16").problem())            # mixed: |F| = 22, |C| = 7, sparse


def in_spectrum(lam: float, spectrum) -> bool:
    return any(abs(lam - s.lam) <= 1e-8 * max(1.0, abs(s.lam)) for s in spectrum)


@pytest.fixture(scope="module")
def spectra():
    return {p.name: meicp.spectrum(p) for p in SMALL}


@pytest.mark.parametrize("method", ["clarabel", "cvxpy"])
@pytest.mark.parametrize("problem", SMALL, ids=lambda p: p.name)
def test_solution_is_in_the_exact_spectrum(problem, method, spectra):
    sol = meicp.solve(problem, method=method, tol=TOL)
    assert sol.success, sol.message
    assert sol.residual <= TOL
    assert residual(problem, sol.lam, sol.x) == sol.residual
    assert in_spectrum(sol.lam, spectra[problem.name])


@pytest.mark.parametrize("problem", SMALL, ids=lambda p: p.name)
def test_own_iteration_converges_without_polish(problem, spectra):
    """The QP iteration itself (no face polish) reaches 1e-7 and a λ of the exact spectrum."""
    sol = meicp.solve(problem, method="clarabel", tol=1e-7, polish=False)
    assert sol.success, sol.message
    nearest = min(spectra[problem.name], key=lambda s: abs(s.lam - sol.lam))
    scale = problem.norm_A + abs(nearest.lam) * problem.norm_B
    assert abs(sol.lam - nearest.lam) <= 1e-6 * scale


@pytest.mark.parametrize("problem", SMALL, ids=lambda p: p.name)
def test_agrees_with_spg(problem, spectra):
    """Both valid and both λ in the exact spectrum (they may find different local maxima)."""
    for method in ("clarabel", "spg"):
        sol = meicp.solve(problem, method=method, tol=TOL)
        assert sol.success, (method, sol.message)
        assert in_spectrum(sol.lam, spectra[problem.name]), method


@pytest.mark.parametrize("problem", SMALL, ids=lambda p: p.name)
def test_every_solution_is_a_fixed_point_with_lambda_from_sigma_and_scale(problem, spectra):
    """One QP step from an exact solution x* returns c·x*, c > 0, and λ* = σ − 1/c (qp.md)."""
    lam_max, _, _ = largest_eigpair(problem.A, problem.B)
    data = iteration.shifted_qp(problem, lam_max)
    step = qp.ClarabelStep(data)
    for s in spectra[problem.name]:
        sigma = data.shift(s.lam)
        x_plus = step(s.x, sigma) * data.b_scale / data.h_scale   # undo the QP's scaling
        c = (x_plus @ s.x) / (s.x @ s.x)
        assert c > 0
        assert np.abs(x_plus / c - s.x).max() <= 1e-6
        scale = problem.norm_A + abs(s.lam) * problem.norm_B
        assert abs((sigma - 1.0 / c) - s.lam) <= 1e-6 * scale


@pytest.mark.parametrize("line_search", [True, False])
@pytest.mark.parametrize("problem", SMALL[:5], ids=lambda p: p.name)
def test_rayleigh_quotient_never_decreases(problem, line_search):
    raw = qp.run(problem, tol=1e-9, line_search=line_search)
    lams = np.array([h[0] for h in raw.extras["history"]])
    sigmas = np.array([h[2] for h in raw.extras["history"]])
    scale = problem.norm_A + np.abs(lams).max() * problem.norm_B
    assert np.all(np.diff(lams) >= -1e-12 * scale)
    assert np.all(sigmas > raw.extras["lam_max"])      # every QP was convex


@pytest.mark.parametrize("which", ["random mixed", "seed-16", "RANDEICP_-1_1_50"])
def test_cvxpy_iterates_equal_direct_iterates(which):
    problem = {"random mixed": SMALL[3], "seed-16": SMALL[6]}.get(which) or peer.load(which).problem
    direct = qp.run(problem, tol=1e-9, record=True)
    modelled = qp_cvxpy.run(problem, tol=1e-9, record=True)
    assert direct.nit == modelled.nit > 0
    X, Y = direct.extras["iterates"], modelled.extras["iterates"]
    assert X.shape == Y.shape == (direct.nit + 1, problem.n)
    assert np.abs(X - Y).max() <= 1e-8
    modelled_costs = [h[2] for h in modelled.extras["history"]]
    assert [h[2] for h in direct.extras["history"]] == pytest.approx(modelled_costs, rel=1e-12)


@pytest.mark.parametrize("name", ["RANDEICP_-1_1_50", "RANDEICP_-10_10_50", "NEP_tub100"])
def test_peer_instances(name):
    """From the toolbox's x0: valid, the same λ as spg, and no smaller than the λ of the peer's
    published table (its BDCA is a local method too: on RANDEICP_-10_10_50 it stopped at a
    smaller solution, 32.0015 against 33.3194)."""
    inst = peer.load(name)
    assert inst.peer, "the peer's figures are read from meicp/data/peer/peer_figures.csv"
    lams = {}
    for method in ("clarabel", "spg"):
        sol = meicp.solve(inst.problem, method=method, tol=TOL, x0=inst.x0)
        assert sol.success, (method, sol.message)
        lams[method] = sol.lam - inst.shift
        assert lams[method] >= inst.peer["lam"] - 1e-8 * max(1.0, abs(inst.peer["lam"])), method
    assert lams["clarabel"] == pytest.approx(lams["spg"], rel=1e-10)


@pytest.mark.parametrize("method", ["clarabel", "cvxpy"])
def test_all_free_gives_the_largest_eigenvalue(method):
    """C = ∅: no cone, plain shifted inverse iteration (started away from the eigenvector)."""
    p = random_instance(11, 12, 12)
    lam_max, _, _ = largest_eigpair(p.A, p.B)
    sol = meicp.solve(p, method=method, tol=1e-12, polish=False, x0=np.ones(p.n))
    assert sol.success, sol.message
    assert sol.nit >= 1
    assert abs(sol.lam - lam_max) <= 1e-10 * (p.norm_A + abs(lam_max) * p.norm_B)


def test_costs_are_reported():
    inst = peer.load("RANDEICP_-1_1_50")
    raw = qp.run(inst.problem, tol=1e-8, x0=inst.x0)
    costs = raw.extras
    assert costs["qp_solves"] == raw.nit > 0
    assert raw.stats.setup_seconds > 0 and costs["seconds_per_qp"] > 0
    assert costs["ipm_iterations"] >= raw.nit
    assert costs["qp_seconds"] == pytest.approx(costs["seconds_per_qp"] * raw.nit)


def test_iteration_limit_is_reported_not_judged():
    p = SMALL[2]
    raw = qp.run(p, tol=1e-14, maxiter=2)
    assert raw.nit == 2 and "iteration limit" in raw.message
    sol = meicp.solve(p, method="clarabel", tol=1e-14, maxiter=2, polish=False)
    assert sol.success == (sol.residual <= 1e-14)


def test_failed_qp_raises_the_shift_floor():
    """A QP the back-end cannot solve is retried with a 100× larger (still convex) floor."""
    calls = []

    class FailingFirst(qp.ClarabelStep):
        def solve(self, b, sigma):
            calls.append(self.data.margin)
            if len(calls) == 1:
                raise iteration.QPStepFailed("simulated failure")
            return super().solve(b, sigma)

    p = SMALL[4]
    raw = iteration.cone_inverse_iteration(p, FailingFirst, tol=1e-8)
    assert calls[0] == iteration.MARGIN and calls[1] == 100 * iteration.MARGIN
    assert raw.extras["margin"] == 100 * iteration.MARGIN
    assert residual(p, raw.lam, raw.x) <= 1e-8


@pytest.mark.parametrize("step", [qp.ClarabelStep, qp_cvxpy.CvxpyStep])
def test_a_qp_stops_at_the_deadline(step):
    """One QP at 10⁶ unknowns can outlast time_limit: the back-end gets the seconds left."""
    p = scenes.build("lattice", nx=60, ny=30).problem()
    lam_max, v, _ = largest_eigpair(p.A, p.B)
    s = step(iteration.shifted_qp(p, lam_max, iteration.MARGIN, iteration.THETA))
    x = np.abs(v)
    s(x, s.data.shift(lam_max - 1.0))               # compiles (cvxpy) and solves in full
    s.deadline = Deadline(1e-9)                      # passed: the back-end gets 1 ms
    with pytest.raises(iteration.QPTimeLimit):
        s(x, s.data.shift(lam_max - 0.5))


def test_time_limit_inside_a_qp_ends_the_iteration():
    class DeadlinePassesInSecondQP(qp.ClarabelStep):
        def solve(self, b, sigma):
            if self.solves == 1:
                self.deadline = Deadline(1e-9)
            return super().solve(b, sigma)

    p = scenes.build("lattice", nx=60, ny=30).problem()
    raw = iteration.cone_inverse_iteration(p, DeadlinePassesInSecondQP, tol=1e-14, time_limit=600)
    assert "time limit (inside a QP)" in raw.message and raw.nit == 1
    assert residual(p, raw.lam, raw.x) == pytest.approx(raw.extras["own_residual"])


NONSYMMETRIC = MEiCP(np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(2))


@pytest.mark.parametrize("method", ["clarabel", "cvxpy"])
def test_nonsymmetric_input_is_refused_before_the_back_end(method, monkeypatch):
    import clarabel
    import cvxpy

    def forbidden(*args, **kwargs):
        raise AssertionError("the back-end must not be called")

    monkeypatch.setattr(clarabel, "DefaultSolver", forbidden)
    monkeypatch.setattr(cvxpy.Problem, "solve", forbidden)
    with pytest.raises(MEiCPError, match="'ipopt'.*'enumerate'|'enumerate'.*'ipopt'") as err:
        meicp.solve(NONSYMMETRIC, method=method)
    assert "symmetric" in str(err.value) and method in str(err.value)
    not_spd = MEiCP(np.eye(2), np.diag([1.0, -1.0]))
    with pytest.raises(MEiCPError, match="positive definite"):
        meicp.solve(not_spd, method=method)
    # judged on a nonsymmetric 2n pencil
    quadratic = QuadraticMEiCP(np.eye(2), np.eye(2), -np.eye(2))
    with pytest.raises(MEiCPError, match="symmetric"):
        meicp.solve(quadratic, method=method)


@pytest.mark.parametrize("method, module", [("clarabel", "clarabel"), ("cvxpy", "cvxpy")])
def test_missing_back_end_is_a_clear_error(method, module, monkeypatch):
    monkeypatch.setitem(sys.modules, module, None)       # import now raises ImportError
    with pytest.raises(MEiCPError, match=f"pip install {module}"):
        meicp.solve(SMALL[0], method=method)


def test_sparse_and_dense_input_give_the_same_iterates():
    """Same iteration, same answer; the iterates agree to the QP solver's accuracy (the KKT
    factorisations differ in round-off, which the interior point method does not remove)."""
    p = SMALL[4]
    ps = MEiCP(sp.csr_matrix(p.A), sp.csr_matrix(p.B), free=p.free)
    dense = qp.run(p, tol=1e-9, record=True, linear_solver="qdldl")
    sparse = qp.run(ps, tol=1e-9, record=True)
    assert dense.nit == sparse.nit
    assert np.abs(dense.extras["iterates"] - sparse.extras["iterates"]).max() <= 1e-6
    assert abs(dense.lam - sparse.lam) <= 1e-9 * (p.norm_A + abs(dense.lam) * p.norm_B)
