"""The errors meicp raises: one family, each member also a standard exception of its kind.

    MEiCPError                          the base: ``except meicp.MEiCPError`` catches them all
    ├── InputError (ValueError)         bad input, found before any back-end is called
    ├── BackendUnavailable (ImportError)  an optional package a method or tool needs is missing
    ├── SolverError (RuntimeError)      a back-end failed numerically (a factorisation that stayed
    │                                   singular, a QP it could not solve)
    └── NotSolved (RuntimeError)        an analysis needs a solution it could not get (the
                                        solver missed its tolerance, no threshold in range)

Every message names what is wrong and how to fix it. A solve that misses its tolerance is not
an error: ``solve`` returns a Solution with ``success`` False and its ``status``; only the
analyses built on solutions (meicp.physics) raise NotSolved.
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager


class MEiCPError(Exception):
    """The base of every error meicp raises on purpose."""


class InputError(MEiCPError, ValueError):
    """Bad input. The message names what is wrong and how to fix it."""


class BackendUnavailable(MEiCPError, ImportError):
    """An optional package is not importable; the message says what to install or use instead."""


class SolverError(MEiCPError, RuntimeError):
    """A back-end failed numerically where the input was valid."""


class NotSolved(MEiCPError, RuntimeError):
    """An analysis needed a solution that the solver did not deliver (see the message)."""


@contextmanager
def in_family(what: str) -> Iterator[None]:
    """Let only the error family (and KeyboardInterrupt, and other BaseExceptions) leave the
    block: any other exception from inside ``what`` (a back-end's ValueError, a LinAlgError, a
    FloatingPointError) becomes a SolverError that names it, chained to it (``__cause__``)."""
    try:
        yield
    except MEiCPError:
        raise
    except Exception as exc:
        raise SolverError(f"{what} failed inside: {type(exc).__name__}: {exc} (a bug in meicp or "
                          "a back-end: please report it with the problem)") from exc
