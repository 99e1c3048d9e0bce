"""Benchmarks: run time against error, measured side by side in one run."""
from __future__ import annotations

import time

import numpy as np


def timed(fn, repeats: int, warmup: bool = True, clock=time.perf_counter):
    """(median seconds over ``repeats`` calls after an optional warm-up call, last result); the
    warm-up takes first-touch page faults, caches and one-time set-up out of the figure."""
    if warmup:
        result = fn()
    times = []
    for _ in range(max(repeats, 1)):
        t = clock()
        result = fn()
        times.append(clock() - t)
    return float(np.median(times)), result
