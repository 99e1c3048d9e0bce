"""The plug-in seams: a stand-in method and a stand-in factorisation back-end registered from
here, touching no other file, and used by everything that iterates over the registries (auto,
the start set, the time-limit trait, the refusals' suggestions, meicp methods, the benchmark's
method list; the choice of a back-end by size, the definiteness proof of the face solver)."""
import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

import meicp
from meicp import factorize, registry
from meicp.bench import benchmarked_methods
from meicp.instances import random_symmetric
from meicp.registry import AutoRule, Raw, StartSet


def power_run(problem, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False,
              shift: float = 0.0):
    """The top eigenvector of (A, B) by dense eigh, projected on the cone: a stand-in method.

    Options
    -------
    shift : float
        Added to A's diagonal before the eigensolve (to see the option reach the method).
    """
    A = np.asarray(problem.A.todense() if sp.issparse(problem.A) else problem.A)
    B = np.asarray(problem.B.todense() if sp.issparse(problem.B) else problem.B)
    _, vecs = sla.eigh(A + shift * np.eye(problem.n), B)
    x = problem.project(vecs[:, -1]) if x0 is None else problem.project(x0)
    return Raw(problem.rayleigh(x), x, 1, "stand-in: the projected top eigenvector")


def only_symmetric(problem):
    problem.require_symmetric_spd("standin")


STARTS_ASKED = []


def ones_start(problem, quadratic, deadline):
    STARTS_ASKED.append(problem.n)
    x = np.zeros(problem.n)
    x[problem.comp_idx] = 1.0
    return StartSet(x)


TRAITS = dict(check=only_symmetric, domain="symmetric A, B positive definite (a test)",
              cost="one dense eigh", accuracy="whatever the polish reaches", time_limit=True,
              starts=ones_start,
              auto=(AutoRule(1, lambda p, q: "the stand-in goes first" if p.n == 7 else None),))


def test_a_stand_in_method_plugs_in_through_the_registry_alone():
    problem = random_symmetric(7, np.random.default_rng(3), free_fraction=0.3)
    other = random_symmetric(8, np.random.default_rng(3), free_fraction=0.3)
    with registry.registered("standin", power_run, **TRAITS) as method:
        assert "standin" in meicp.methods() and method.time_limit
        assert [o.name for o in method.options] == ["shift"]
        assert "shift : float (default 0.0)" in meicp.show_options("standin")
        # auto asks its rule first: it takes n = 7 only
        STARTS_ASKED.clear()
        sol = meicp.solve(problem)
        assert sol.method == "standin" and "the stand-in goes first" in sol.message
        assert STARTS_ASKED == [7]               # its own start provider
        assert sol.success == (sol.residual <= 1e-10)
        assert meicp.residual(problem, sol.lam, sol.x) == pytest.approx(sol.residual, abs=1e-15)
        assert meicp.solve(other).method != "standin"
        assert meicp.solve(problem, method="standin", shift=1.0).method == "standin"
        # the refusals' suggestions and the benchmark's methods come from the registry
        nonsymmetric = meicp.MEiCP(np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(2))
        with pytest.raises(meicp.InputError, match="needs symmetric A and B.*use 'enumerate'"):
            meicp.solve(nonsymmetric, method="standin")
        with pytest.raises(meicp.InputError, match="'standin'"):
            meicp.solve(problem, method="eig")           # named where it takes the problem
        assert "standin" in benchmarked_methods()
    assert "standin" not in meicp.methods()
    with pytest.raises(meicp.InputError, match="unknown method 'standin'"):
        meicp.solve(problem, method="standin")


class DenseCholesky(factorize.Factor):
    """A stand-in back-end: dense LDLᵀ (scipy.linalg.ldl) with the inertia."""
    name = "dense-ldl"
    title = "a dense stand-in"
    min_n = 10**9 // 2                 # only for matrices no other back-end is meant for
    proves_definiteness = True
    missing = "nothing: a test's stand-in"
    built = []

    def __init__(self, M, kind="symmetric"):
        M = sp.csr_matrix(M)
        M.sort_indices()
        self.n, self.kind = M.shape[0], kind
        self._keep_pattern(M)
        self._factor(M)
        DenseCholesky.built.append(self.n)

    def _factor(self, M):
        dense = M.toarray()
        self.lu, self.d, self.perm = sla.ldl(dense)
        self.dense = dense
        eig = np.linalg.eigvalsh(self.d)
        self._inertia = (int((eig > 0).sum()), int((eig < 0).sum()), int((eig == 0).sum()))
        if self.kind == "spd" and self._inertia[1:] != (0, 0):
            raise factorize.SingularMatrix("the matrix is not positive definite (stand-in)")

    def refactorize(self, M):
        self._factor(self._same_pattern(M))

    def solve(self, b):
        return np.linalg.solve(self.dense, np.asarray(b, dtype=np.float64))

    @property
    def inertia(self):
        return self._inertia

    @property
    def factor_entries(self):
        return int(np.count_nonzero(self.lu))


def test_a_stand_in_back_end_plugs_in_through_the_registry_alone():
    S = sp.random(40, 40, density=0.2, random_state=1)
    S = (S + S.T + 10 * sp.identity(40)).tocsr()
    with factorize.registered_backend(DenseCholesky):
        assert "dense-ldl" in factorize.available() and "dense-ldl" in factorize.backends()
        assert factorize.choose(10**9) == "dense-ldl"          # the largest min_n that fits
        assert factorize.choose(100) == "superlu"
        f = factorize.factorize(S, "spd", backend="dense-ldl")
        b = np.arange(40.0)
        assert np.allclose(S @ f.solve(b), b) and f.inertia == (40, 0, 0)
        with factorize.forced("dense-ldl"):                    # every factorisation of a solve
            DenseCholesky.built.clear()
            p = meicp.scenes.build("lattice", nx=40, ny=20).problem()
            assert meicp.solve(p, tol=1e-10).success
            assert DenseCholesky.built                         # the solve's went through it
        with pytest.raises(factorize.SingularMatrix, match="stand-in"):
            factorize.factorize((S - 100 * sp.identity(40)).tocsr(), "spd", backend="dense-ldl")
    assert "dense-ldl" not in factorize.backends()
    with pytest.raises(meicp.InputError, match="unknown factorisation back-end 'dense-ldl'"):
        factorize.choose(10, "dense-ldl")
