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

import meicp
from meicp import scenes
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


@pytest.mark.parametrize("method, stage", [("spg", "start eigensolve"),
                                           ("clarabel", "start eigensolve"),
                                           ("ipopt", "IPOPT set-up and first iteration")])
def test_a_first_stage_that_cannot_fit_is_refused_with_its_estimate(lattice, method, stage):
    t = time.perf_counter()
    sol = meicp.solve(lattice, method=method, time_limit=1e-3)
    assert time.perf_counter() - t < 0.5           # refused, not run
    assert sol.status == "time_limit" and not sol.success and math.isnan(sol.lam)
    assert stage in sol.message and f"n = {lattice.n}" in sol.message
    assert "needs about" in sol.message and "time_limit = 0.001 s" in sol.message
    assert sol.extras["needed_seconds"] > 1e-3


def test_a_stage_that_does_not_fit_raises_out_of_time():
    d = Deadline(1e-3)
    with pytest.raises(OutOfTime, match="needs about .* for the face at n = 1000000"):
        d.require("face", 1_000_000)
    d.require("face", 10)          # a negligible stage always starts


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
