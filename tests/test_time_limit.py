"""time_limit is a promise (meicp._deadline): a solve ends within max(1.5·T, T + 1 s) of the call,
says "time limit" when it stops short, refuses up front with its estimate when even the first
stage cannot fit; Ctrl-C during IPOPT raises KeyboardInterrupt.

Not speed tests: the bounds are the promise times SLACK. The stage estimates are models scaled by
the speed measured on the first stage, and on this shared 2-core machine the same stage took 2–4×
longer from one minute to the next (meicp/deadline.py); SLACK = 2 absorbs that, and still fails
the overruns of issue 13 (9–49 s at T = 1 and 5, i.e. 5–25× the promise) by a wide margin.
"""
from __future__ import annotations

import math
import os
import signal
import threading
import time
from contextlib import contextmanager

import numpy as np
import pytest
import scipy.sparse as sp

import meicp
from meicp import factorize, scenes
from meicp._deadline import Deadline, OutOfTime, estimate, promise

SLACK = 2.0


@pytest.fixture(scope="module")
def lattice():
    # n = 35,520: unbounded, spg takes ~1.5 s, ipopt ~6 s, clarabel ~7 s here
    return scenes.build("lattice", nx=150, ny=120).problem()


def test_the_promise():
    assert promise(0.5) == 1.5 and promise(1.0) == 2.0 and promise(5.0) == 7.5
    d = Deadline(0.5)
    assert d.limited and 0.4 < d.left() <= 0.5 and d.hard_at - d.start == pytest.approx(1.5)
    assert not Deadline().limited and Deadline().left() == math.inf
    assert Deadline().fits("face", 10**9)
    assert Deadline.of(d) is d and 0.4 < float(d) <= 0.5
    part = d.before(10.0)            # never less than half of what is left
    assert d.at - 0.5 * 0.5 - 1e-3 <= part.at <= d.at and part.hard_at == d.hard_at
    assert part.end == d.at          # a stage that fits in T may start in the part


def test_estimates_grow_with_size_and_follow_the_measured_speed():
    for stage in ("eigensolve", "face", "ipopt_first"):
        assert estimate(stage, 4_000) < estimate(stage, 40_000) < estimate(stage, 400_000)
    d = Deadline(10.0)
    before = d.estimate("face", 20_000)
    with d.timed("eigensolve", 20_000):
        time.sleep(2 * estimate("eigensolve", 20_000))        # a machine twice as slow
    assert d.speed == pytest.approx(2.0, rel=0.25)
    assert d.estimate("face", 20_000) == pytest.approx(2 * before, rel=0.25)


@pytest.mark.parametrize("method", ["spg", "clarabel", "ipopt"])
def test_a_solve_ends_within_the_promise(lattice, method):
    T = 0.5
    t = time.perf_counter()
    sol = meicp.solve(lattice, method=method, time_limit=T)
    elapsed = time.perf_counter() - t
    assert elapsed <= SLACK * promise(T), f"{method}: {elapsed:.2f} s for time_limit = {T} s"
    if not sol.success:
        assert sol.status == "time_limit" and "time limit" in sol.message
    assert sol.success == (sol.residual <= 1e-10)


@pytest.mark.parametrize("method, stage", [("clarabel", "start eigensolve"),
                                           ("ipopt", "IPOPT set-up and first iteration")])
def test_a_first_stage_past_the_limit_is_not_started(lattice, method, stage):
    t = time.perf_counter()
    sol = meicp.solve(lattice, method=method, time_limit=1e-3)
    assert time.perf_counter() - t < 0.5           # refused, not run
    assert sol.status == "time_limit" and not sol.success and math.isnan(sol.lam)
    assert stage in sol.message and "not started" in sol.message
    assert "time_limit = 0.001 s" in sol.message


def test_spg_without_room_for_its_eigensolve_starts_from_ones(lattice):
    """spg's iterations stop at a deadline, so a start eigensolve that cannot fit is skipped,
    saying so, and spg runs from x_C = 1 instead of refusing."""
    sol = meicp.solve(lattice, method="spg", time_limit=1e-3)
    assert sol.status == "time_limit" and not sol.success and np.isfinite(sol.lam)
    assert "ones" in sol.message and "start eigensolve" in sol.message


def random_sparse(n: int, seed: int = 0, per_row: int = 6, symmetric: bool = True):
    """The issue's pattern: random A with about ``per_row`` entries a row (symmetrised) plus a
    random diagonal; B = I."""
    rng = np.random.default_rng(seed)
    m = n * per_row // 2
    r, c = rng.integers(0, n, m), rng.integers(0, n, m)
    A = sp.coo_matrix((rng.standard_normal(m), (r, c)), shape=(n, n)).tocsr()
    A = A + (A.T if symmetric else sp.coo_matrix((rng.standard_normal(m), (c, r)),
                                                 shape=(n, n)).tocsr())
    A = (A + sp.diags(3.0 * rng.standard_normal(n))).tocsr()
    return meicp.MEiCP(A, sp.identity(n, format="csr"))


def test_a_refusal_says_what_the_symbolic_analysis_predicted():
    """At n = 10⁴ a random pattern fills in: one factorisation of A − σB is seconds. With
    1 s it is not started, and the message gives the prediction and where it came from."""
    p = random_sparse(10_000, seed=1)
    t = time.perf_counter()
    sol = meicp.solve(p, method="clarabel", time_limit=1.0)
    assert time.perf_counter() - t <= promise(1.0)
    assert sol.status == "time_limit" and math.isnan(sol.lam)
    assert "predicted" in sol.message
    assert "factor entries" in sol.message and "flops" in sol.message


@pytest.mark.parametrize("backend", ["superlu", "pardiso"])
def test_the_symbolic_analysis_predicts_the_factor_exactly(backend):
    """Each back-end's analysis gives the entries its factorisation then has (PARDISO: its
    phase 11; SuperLU: the symbolic Cholesky counts of its own ordering), on a random, a banded
    and an arrow-head pattern."""
    if backend not in factorize.available():
        pytest.skip(f"{backend} is not installed")
    n = 3000
    band = sp.diags([np.full(n - k, 5.0 if k == 0 else -1.0) for k in range(8)], range(8))
    arrow = sp.lil_matrix((n, n))
    arrow.setdiag(10.0)
    arrow[0, :] = 1.0
    arrow[:, 0] = 1.0
    arrow.setdiag(10.0)
    cases = [random_sparse(n, seed=2).A - 20.0 * sp.identity(n), band + band.T, arrow]
    cls = factorize.get(backend)
    for M in cases:
        analysis = cls.analyse(sp.csr_matrix(M), "symmetric")
        p = analysis.prediction
        factor = analysis.factor()
        assert p is not None and p.seconds > 0 and p.flops >= 0
        assert p.entries == pytest.approx(factor.factor_entries, rel=0.01)
        x = factor.solve(np.ones(n))
        assert np.abs(M @ x - 1.0).max() < 1e-8


#: a small, fast subset of docs/time-limits.md's table: (pattern, n, function, T)
SUBSET = [("random symmetric", 10_000, "solve", 1.0), ("random nonsymmetric", 8_000, "solve", 1.0),
          ("random symmetric", 5_000, "largest", 1.0), ("arrow-head", 20_000, "solve", 1.0)]


@pytest.mark.parametrize("pattern, n, function, T", SUBSET)
def test_the_promise_holds_on_patterns_that_fill_in(pattern, n, function, T):
    """The issue's broken cells, held to max(1.5·T, T + 1 s) itself."""
    from meicp.bench import deadline as bench
    p = bench.problem(pattern, n, seed=1)
    call = meicp.solve if function == "solve" else meicp.largest
    t = time.perf_counter()
    sol = call(p, time_limit=T)
    elapsed = time.perf_counter() - t
    assert elapsed <= promise(T), f"{function} on {pattern} n = {n}: {elapsed:.2f} s"
    if not sol.success:
        assert sol.status == "time_limit" and "time limit" in sol.message


def test_the_summary_grid_marks_every_cell_past_its_promise():
    from meicp.bench.deadline import summary
    rows = [dict(pattern="banded", n=2000, function="solve", T=1.0, seconds=0.5, kept="yes"),
            dict(pattern="banded", n=2000, function="largest", T=1.0, seconds=2.4, kept="NO"),
            dict(pattern="lattice", n=1904, function="solve", T=1.0, seconds="> 44 (killed)",
                 kept="NO")]
    text = summary(rows)
    assert "| banded | 2,000 | 0.50 | **2.40** |" in text
    assert "| lattice | 1,904 | **killed** | – |" in text
    assert "solve T=1 (≤ 2)" in text and "1 of 3 cells within the promise." in text


def test_a_stage_in_a_worker_is_killed_at_its_limit_and_leaves_its_progress():
    from meicp import _stoppable
    if not _stoppable.available():
        pytest.skip("no os.fork here: stages run in the process")
    assert _stoppable.run(lambda: 6 * 7, time.perf_counter() + 10.0) == (True, 42)
    progress = _stoppable.Progress(3)

    def slow():
        for k in range(100):
            progress.write(np.array([k, k, k], dtype=float))
            time.sleep(0.02)
        return "done"

    t = time.perf_counter()
    done, result = _stoppable.run(slow, time.perf_counter() + 0.3)
    assert not done and result is None and time.perf_counter() - t < 0.6
    assert 3 <= progress.writes < 100 and progress.read()[0] == progress.writes - 1
    done, err = _stoppable.run(lambda: 1 / 0, time.perf_counter() + 10.0)
    assert done and isinstance(err, _stoppable.ChildError) and "ZeroDivisionError" in str(err)


def test_a_stage_that_does_not_fit_raises_out_of_time():
    d = Deadline(1e-3)
    with pytest.raises(OutOfTime, match="needs about .* for the face at n = 1000000"):
        d.require("face", 1_000_000)
    d.require("face", 10)          # a negligible stage always starts
    with pytest.raises(OutOfTime, match=r"needs about 5 s for the x at n = 7 \(predicted from y\)"):
        d.require_seconds(5.0, "x", 7, "y")
    part = Deadline(10.0).within(0.5)
    assert part.end == part.at and 4.9 < part.left() <= 5.0 and not part.fits_seconds(6.0)


def test_the_ipopt_build_is_predicted_before_it_starts(monkeypatch):
    """The CasADi build cannot be interrupted (2.0 s at 10⁵ unknowns under load, past T = 1):
    it is predicted from the problem's size and not started when it does not fit."""
    from meicp._deadline import ipopt_build_seconds
    from meicp._formulations.nlp import solver
    small, large = ipopt_build_seconds("gap", 10, 100), ipopt_build_seconds("gap", 10**5, 10**6)
    assert small[0] < large[0] and "1000000 stored entries" in large[1]
    rng = np.random.default_rng(3)
    problem = meicp.MEiCP(rng.standard_normal((30, 30)), np.eye(30))      # nonsymmetric
    solver.clear_cache()
    monkeypatch.setattr(solver, "ipopt_build_seconds", lambda form, n, e: (50.0, "the test"))
    monkeypatch.setattr(solver, "build", lambda *a: pytest.fail("built past its prediction"))
    sol = meicp.solve(problem, method="ipopt", time_limit=1.0)
    assert sol.status == "time_limit" and not sol.success
    assert "needs about 50 s for the IPOPT set-up" in sol.message
    assert "CasADi build" in sol.message and "predicted from the test" in sol.message
    monkeypatch.undo()
    assert meicp.solve(problem, method="ipopt", time_limit=10.0).success   # it fits: built


#: issue 21's cells of largest() and stability() that overran in the proofs (pattern, n, function):
#: an unpredicted eigensolve, banded Cholesky or dense eigh inside a bound (docs/time-limits.md)
PROOF_CELLS = [("random symmetric", 10_000, "stability"),
               ("random nonsymmetric", 2_000, "stability"), ("lattice", 1_904, "largest")]


@pytest.mark.parametrize("pattern, n, function", PROOF_CELLS)
def test_the_proofs_keep_the_promise(pattern, n, function):
    """A bound that does not fit is skipped, not started: the call ends within the promise
    itself (these cells took 24 s and more, killed, and 3.2 s at T = 1 before) and claims no
    verdict it has not proven."""
    from meicp.bench import deadline as bench
    p = bench.problem(pattern, n, seed=1)
    t = time.perf_counter()
    out = (meicp.stability if function == "stability" else meicp.largest)(p, time_limit=1.0)
    elapsed = time.perf_counter() - t
    assert elapsed <= promise(1.0), f"{function} on {pattern} n = {n}: {elapsed:.2f} s"
    if function == "stability":
        assert out.verdict in ("unstable", "undecided") or out.upper_bound < 0
    else:
        assert out.upper_bound >= out.lam or math.isnan(out.lam)


def test_a_cholesky_proof_that_does_not_fit_is_not_started():
    """prove_psd predicts each factorisation (meicp._deadline.cholesky_seconds) before it starts;
    proven_bound keeps a bound already proven when a later factorisation does not fit."""
    from meicp import _bounds, _proofs
    n = 3000
    M = np.eye(n) + 1e-3 * np.ones((n, n))
    t = time.perf_counter()
    with pytest.raises(OutOfTime, match="dense Cholesky of order 3000"):
        _proofs.prove_psd(M, np.zeros(n), deadline=Deadline(0.05))
    assert time.perf_counter() - t < 0.5             # refused, not factored (about 1-3 s here)
    assert _proofs.prove_psd(M, np.zeros(n))[0]       # and proven without a limit
    P = _bounds.make_pencil(np.diag(np.arange(5.0)), np.eye(5), np.arange(5))
    assert _bounds.proven_bound(P, 4.0, deadline=Deadline(10.0)) >= 4.0


def test_largest_keeps_the_time_limit(lattice):
    T = 0.5
    t = time.perf_counter()
    sol = meicp.largest(lattice, time_limit=T, starts=1)
    assert time.perf_counter() - t <= SLACK * promise(T)
    assert sol.upper_bound >= sol.lam or math.isnan(sol.lam)


def test_ctrl_c_during_ipopt_raises_keyboard_interrupt(monkeypatch):
    """CasADi swallows a KeyboardInterrupt raised inside IPOPT: solve() raises it after IPOPT
    stopped at its next iteration. SIGINT is sent 0.3 s after IPOPT started, on a problem whose
    gap-form solve runs for minutes (60×30 lattice)."""
    from meicp._formulations.nlp import solver
    real = solver.interruptible
    sent = []

    @contextmanager
    def interrupted_soon(callback):
        with real(callback):
            if not sent:
                sent.append(time.perf_counter())
                threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()
            yield

    monkeypatch.setattr(solver, "interruptible", interrupted_soon)
    p = scenes.build("lattice", nx=60, ny=30).problem()
    previous = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt, match="IPOPT"):
        meicp.solve(p, method="ipopt", form="gap", predictor=False)
    assert sent and time.perf_counter() - sent[0] < 10.0
    assert signal.getsignal(signal.SIGINT) is previous      # the handler is restored


def test_a_solve_without_time_limit_is_unchanged():
    p = scenes.build("lattice", nx=20, ny=10).problem()
    sol = meicp.solve(p, method="spg")
    assert sol.success and "time limit" not in sol.message
    assert np.isfinite(sol.lam)


@pytest.mark.parametrize("bad", ["1", True, -1.0, 0, float("nan")])
def test_a_bad_time_limit_is_refused_before_any_work(bad):
    p = scenes.build("lattice", nx=10, ny=5).problem()
    with pytest.raises(meicp.MEiCPError, match="time_limit must be positive seconds"):
        meicp.solve(p, method="spg", time_limit=bad)
