"""A stage that cannot be predicted, run where it can be stopped: a forked worker process with a
hard limit, killed when it expires.

A back-end call that neither checks a clock nor can be predicted from the problem (IPOPT's
first iteration: MUMPS's factorisations of the KKT system, as many as its inertia correction
needs) runs in a child made by ``os.fork`` (the child shares the parent's memory copy-on-write,
so the problem and a built solver are not copied or pickled); its result comes back pickled
through a pipe. When the limit passes first the child is killed (SIGKILL) and :func:`run`
returns ``finished=False``: what the child had written into a :class:`Progress` buffer (shared
memory, e.g. the iterate of its last finished iteration) is still there for the parent.
Ctrl-C in the parent kills the child and is raised as usual; the child ignores SIGINT.

Where ``os.fork`` does not exist (Windows) or cannot be used, :func:`available` is False and the
caller runs the stage in its own process.
"""
from __future__ import annotations

import mmap
import os
import pickle
import select
import signal
import sys
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np


def available() -> bool:
    """Whether a stage can run in a forked worker here (POSIX with ``os.fork``)."""
    return hasattr(os, "fork") and sys.platform != "win32"


class Progress:
    """``size`` float64 values in memory shared with a forked child, and a counter of writes:
    the child writes, the parent reads what was written last (after the child ended)."""

    def __init__(self, size: int) -> None:
        self._buffer = mmap.mmap(-1, 8 * (size + 1))        # anonymous, MAP_SHARED
        self._values = np.frombuffer(self._buffer, dtype=np.float64)
        self._values[:] = np.nan
        self._values[0] = 0.0

    def write(self, values: np.ndarray) -> None:
        """Store ``values`` (at most ``size`` of them) and count the write."""
        v = np.asarray(values, dtype=np.float64).ravel()
        self._values[1:1 + v.size] = v
        self._values[0] += 1.0

    @property
    def writes(self) -> int:
        return int(self._values[0])

    def read(self) -> np.ndarray:
        """A copy of the values last written (NaN where nothing was)."""
        return self._values[1:].copy()


def run(fn: Callable[[], Any], until: float) -> tuple[bool, Any]:
    """(True, fn()) when a forked child computes ``fn()`` before ``until`` (perf_counter
    seconds), else (False, None) with the child killed. An exception inside the child comes
    back as (True, ChildError): the caller decides what it means."""
    read_fd, write_fd = os.pipe()
    with warnings.catch_warnings():      # Python 3.12+ warns on fork with threads alive: the
        warnings.simplefilter("ignore", DeprecationWarning)   # child runs one back-end call
        pid = os.fork()
    if pid == 0:                                              # the child
        code = 0
        try:
            os.close(read_fd)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                payload: tuple[str, Any] = ("ok", fn())
            except BaseException as exc:                      # reported to the parent
                payload = ("error", f"{type(exc).__name__}: {exc}")
            data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
            view = memoryview(data)
            while view:
                view = view[os.write(write_fd, view):]
        except BaseException:
            code = 1
        finally:
            os._exit(code)
    os.close(write_fd)
    chunks: list[bytes] = []
    try:
        while True:
            left = until - time.perf_counter()
            if left <= 0:
                _kill(pid)
                return False, None
            ready, _, _ = select.select([read_fd], [], [], left)
            if ready:
                chunk = os.read(read_fd, 1 << 20)
                if not chunk:
                    break
                chunks.append(chunk)
    except BaseException:                                     # Ctrl-C: the child goes too
        _kill(pid)
        raise
    finally:
        os.close(read_fd)
    os.waitpid(pid, 0)
    if not chunks:
        return True, ChildError("the worker process ended without a result")
    kind, value = pickle.loads(b"".join(chunks))
    return True, (value if kind == "ok" else ChildError(value))


class ChildError:
    """An exception raised inside the worker, as text (the exception itself stays there)."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __str__(self) -> str:
        return self.text


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    os.waitpid(pid, 0)
