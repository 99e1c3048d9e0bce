"""Bad input, one case per line: one exception (InputError, a MEiCPError and a ValueError), a
message that names the problem and the fix, raised before any back-end is called; never a hang."""
import builtins
import re
import sys
import time

import numpy as np
import pytest

import meicp
from meicp import BackendUnavailable, InputError, MEiCP, MEiCPError, registry, scenes
from meicp.assembly import Boundary, bonds
from meicp.instances import random_symmetric

SYM = random_symmetric(5, np.random.default_rng(0), 0.4)
NONSYM = MEiCP(np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(2))
INDEF_B = MEiCP(np.eye(2), np.diag([1.0, -1.0]))

CASES = {
    "NaN entry": (lambda: MEiCP(np.array([[np.nan, 0], [0, 1.0]]), np.eye(2)), "NaN or Inf"),
    "Inf entry": (lambda: MEiCP(np.eye(2), np.array([[np.inf, 0], [0, 1.0]])), "NaN or Inf"),
    "not square": (lambda: MEiCP(np.ones((2, 3)), np.ones((2, 3))), "must be square"),
    "mismatched shapes": (lambda: MEiCP(np.eye(2), np.eye(3)), "same shape"),
    "index out of range": (lambda: MEiCP(np.eye(3), np.eye(3), free=[3]), "lie in [0, 2]"),
    "empty problem": (lambda: MEiCP(np.zeros((0, 0)), np.zeros((0, 0))), "empty"),
    "B not positive definite": (lambda: meicp.solve(INDEF_B, method="spg"), "positive definite"),
    "nonsymmetric for spg": (lambda: meicp.solve(NONSYM, method="spg"), "not symmetric"),
    "every dof fixed": (lambda: Boundary(2, fixed=[0, 1, 2, 3]), "every dof is fixed"),
    "duplicate points": (lambda: bonds([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]], 2.0), "coincide"),
    "radius gives no bonds": (lambda: bonds([[0.0, 0.0], [5.0, 0.0]], 1.0), "gives no bonds"),
    "unknown method": (lambda: meicp.solve(SYM, method="lemke"), "unknown method 'lemke'"),
    "unknown scene": (lambda: scenes.build("moon"), "unknown scene 'moon'"),
    "unknown scene parameter": (lambda: scenes.build("lattice", size=3), "no parameter size"),
    "x0 of the wrong length": (lambda: meicp.solve(SYM, x0=np.ones(2)), "x0 must have length"),
    "negative tolerance": (lambda: meicp.solve(SYM, tol=-1), "tol must be"),
    "negative seed": (lambda: meicp.solve(SYM, seed=-1), "seed must be a nonnegative integer"),
    "seed not an integer": (lambda: meicp.solve(SYM, seed="abc"),
                            "seed must be a nonnegative integer"),
    "unknown scene option": (lambda: scenes.build("seed-16").stability(bogus=1),
                             "Scene.stability has no option bogus"),
    "unknown instance family": (lambda: __import__("meicp.instances").instances.draw("nope", 1),
                                "unknown family 'nope'"),
    "too large for the CVXPY teaching version": (
        lambda: meicp.solve(scenes.build("lattice", nx=60, ny=50).problem(), method="cvxpy"),
        "use 'clarabel'"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_raises_one_clear_error(case):
    call, words = CASES[case]
    with pytest.raises(MEiCPError, match=re.escape(words)) as err:
        call()
    assert isinstance(err.value, InputError) and isinstance(err.value, ValueError)


# the back-end each method imports (lazily); a method listed here and registered must turn a
# missing back-end into an MEiCPError
BACKENDS = {"ipopt": "casadi", "clarabel": "clarabel", "cvxpy": "cvxpy"}


@pytest.mark.parametrize("method", [m for m in BACKENDS if m in meicp.methods()])
def test_a_missing_backend_is_a_clear_error(method, monkeypatch):
    real_import = builtins.__import__
    missing = BACKENDS[method]

    def fake_import(name, *args, **kwargs):
        if name == missing or name.startswith(missing + "."):
            raise ImportError(f"No module named {missing!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    for mod in [m for m in list(sys.modules) if m == missing or m.startswith(missing + ".")]:
        monkeypatch.delitem(sys.modules, mod)
    with pytest.raises(MEiCPError, match=missing) as err:
        meicp.solve(SYM, method=method)
    assert isinstance(err.value, BackendUnavailable) and isinstance(err.value, ImportError)


def accepts(method: str, problem: MEiCP) -> bool:
    try:
        registry.get(method).require(problem)
        return True
    except InputError:
        return False


@pytest.mark.parametrize("method", [m for m in meicp.methods() if registry.get(m).time_limit])
def test_time_limit_is_honoured_by_every_iterative_method(method):
    lattice = scenes.build("lattice", nx=40, ny=20).problem()
    # the lattice with its contact dofs; all free (the eigensolver's); seed-16 (|C| small)
    candidates = [lattice, MEiCP(lattice.A, lattice.B, free=np.arange(lattice.n)),
                  scenes.build("seed-16").problem()]
    p = next(c for c in candidates if accepts(method, c))
    t = time.perf_counter()
    sol = meicp.solve(p, method=method, time_limit=0.5, tol=1e-15)
    elapsed = time.perf_counter() - t
    # no hang (not a speed test): the limit plus one polish and the set-up, generously bounded
    assert elapsed < 60
    assert sol.success == (sol.residual <= 1e-15)
