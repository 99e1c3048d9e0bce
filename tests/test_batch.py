"""meicp.solve_batch: one Solution per problem, in order, each the one solve() returns for it."""
import numpy as np
import pytest

import meicp
from meicp import instances, peer, scenes
from meicp.instances import random_symmetric


def mixed_batch():
    rng = np.random.default_rng(0)
    out = [random_symmetric(int(n), rng, f) for n, f in zip(rng.integers(11, 50, 12),
                                                             np.tile([0.0, 0.3, 0.6], 4))]
    out.append(random_symmetric(5, rng))                    # small: enumerate
    out.append(instances.symmetric(rng, 12, 12))           # all free: eig
    out.append(instances.nonsymmetric(rng, 6, 1))          # nonsymmetric: enumerate / ipopt
    out.append(peer.load("RANDEICP_-1_1_50").problem)
    out.append(scenes.build("seed-16").problem())
    return out


def test_batch_answers_are_the_single_answers():
    problems = mixed_batch()
    sols = meicp.solve_batch(problems)
    assert len(sols) == len(problems)
    for p, s in zip(problems, sols):
        single = meicp.solve(p)
        assert s.method == single.method and s.status == single.status
        assert s.lam == single.lam and np.array_equal(s.x, single.x)
        assert s.residual == single.residual and s.certified == single.certified
        assert s.success and meicp.residual(p, s.lam, s.x) == pytest.approx(s.residual, abs=1e-16)


def same_solution(a, b):
    """Every field of two Solutions equal, but the time (the same computation, so to the bit)."""
    from dataclasses import fields
    for f in fields(a):
        if f.name == "time":
            continue
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, np.ndarray):
            assert np.array_equal(va, vb, equal_nan=True), f.name
        elif f.name == "stats":
            assert repr(va) == repr(vb)
        else:
            assert va == vb or (va != va and vb != vb), f.name


def test_batch_solutions_are_solves_in_every_field(monkeypatch):
    """Problems of several sizes solved together by the batch kernel (meicp._kernels.spg_batch),
    with x0 for some: each Solution equals solve()'s, message and stats included."""
    pytest.importorskip("numba", reason="the batch kernel needs numba (meicp[fast])")
    from meicp import _batch, _compiled
    assert _compiled.load() is not None
    together = []
    original = _batch._solve_together
    monkeypatch.setattr(_batch, "_solve_together",
                        lambda group: together.append(len(group)) or original(group))
    rng = np.random.default_rng(6)
    problems = [instances.symmetric(rng, n, f) for n in (20, 20, 33, 20, 33) for f in (0, 5)]
    problems.append(random_symmetric(30, rng, 0.3, "identity"))
    x0 = [None, np.ones(20)] + [None] * (len(problems) - 2)
    for p, start, s in zip(problems, x0, meicp.solve_batch(problems, x0=x0)):
        same_solution(s, meicp.solve(p, x0=start))
    assert sorted(together) == [1, 4, 6]          # by size: 20 (6), 33 (4), 30 (1)


def test_batch_passes_solves_arguments_and_starts():
    rng = np.random.default_rng(2)
    problems = [random_symmetric(20, rng, 0.2) for _ in range(4)]
    x0 = [np.ones(20), None, np.arange(20.0), None]
    sols = meicp.solve_batch(problems, method="spg", tol=1e-12, x0=x0, start_set=False)
    for p, start, s in zip(problems, x0, sols):
        single = meicp.solve(p, method="spg", tol=1e-12, x0=start, start_set=False)
        assert s.lam == single.lam and np.array_equal(s.x, single.x)


def test_stacked_arrays_make_one_problem_each():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((5, 8, 8))
    A = (A + A.transpose(0, 2, 1)) / 2
    problems = meicp.stacked_problems(A, np.eye(8), free=[0, 1])
    assert len(problems) == 5 and all(p.free_idx.tolist() == [0, 1] for p in problems)
    sols = meicp.solve_batch(problems)
    assert [s.lam for s in sols] == [meicp.solve(p).lam for p in problems]


def test_a_bad_problem_is_named_by_its_position():
    rng = np.random.default_rng(4)
    with pytest.raises(meicp.InputError, match="problem 1 of the batch"):
        meicp.solve_batch([random_symmetric(6, rng), "not a problem"])
    with pytest.raises(meicp.InputError, match="one start per problem"):
        meicp.solve_batch([random_symmetric(6, rng)], x0=[None, None])
    with pytest.raises(meicp.InputError, match="shape"):
        meicp.stacked_problems(np.zeros((3, 4)), np.eye(4))


WITHOUT_NUMBA = """
import json, sys
{setup}
import numpy as np, meicp
from meicp import instances, peer, registry
rng = np.random.default_rng(5)
problems = [instances.random_symmetric(n, rng, f) for n, f in ((12, 0.0), (20, 0.3), (40, 0.6))]
problems += [instances.symmetric(rng, 12, 12), peer.load("RANDEICP_-1_1_50").problem]
single = [meicp.solve(p) for p in problems]
batch = meicp.solve_batch(problems)
print(json.dumps(dict(installed=registry.installed("numba"),
                      loaded=sys.modules.get("numba") is not None,
                      sols=[[s.method, s.status, s.lam, s.residual, s.certified, s.x.tolist()]
                            for s in single + batch])))
"""


@pytest.mark.parametrize("how", ["MEICP_COMPILED=0", "numba not installed"])
def test_without_numba_solve_and_solve_batch_give_the_same_answers(how):
    """The compiled kernels are optional (meicp[fast]): with MEICP_COMPILED=0, or with numba
    absent (registry.installed("numba") False), solve and solve_batch run the numpy code and
    return the answers they return with the kernels."""
    import json
    import os
    import subprocess
    import sys
    env = {**os.environ, "MEICP_COMPILED": "0" if how == "MEICP_COMPILED=0" else ""}
    setup = "" if how == "MEICP_COMPILED=0" else "sys.modules['numba'] = None"
    out = subprocess.run([sys.executable, "-c", WITHOUT_NUMBA.format(setup=setup)], env=env,
                         capture_output=True, text=True, check=True)
    got = json.loads(out.stdout)
    assert got["loaded"] is False
    if how != "MEICP_COMPILED=0":
        assert got["installed"] is False
    rng = np.random.default_rng(5)
    problems = [random_symmetric(n, rng, f) for n, f in ((12, 0.0), (20, 0.3), (40, 0.6))]
    problems += [instances.symmetric(rng, 12, 12), peer.load("RANDEICP_-1_1_50").problem]
    here = meicp.solve_batch(problems)           # with the kernels when numba is installed
    m = len(problems)
    for k, (p, s) in enumerate(zip(problems, here)):
        for method, status, lam, res, certified, x in (got["sols"][k], got["sols"][m + k]):
            assert (method, status, certified) == (s.method, s.status, s.certified)
            assert lam == pytest.approx(s.lam, rel=1e-13, abs=1e-13)
            assert np.abs(np.array(x) - s.x).max() <= 1e-11
            assert abs(res - s.residual) <= 1e-15 and res <= 1e-10
            assert meicp.residual(p, lam, np.array(x)) == pytest.approx(res, abs=1e-16)
