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
    """The base of every error meicp raises on purpose.

    ``except meicp.MEiCPError`` catches every member of the family (the module docstring draws
    it); each member is also the standard exception of its kind, so ``except ValueError`` still
    catches an InputError.

    Parameters
    ----------
    message : str
        What is wrong and how to fix it.

    Examples
    --------
    >>> import meicp
    >>> try:
    ...     meicp.scenes.build("no-such-scene")
    ... except meicp.MEiCPError as exc:
    ...     print(type(exc).__name__)
    InputError
    """


class InputError(MEiCPError, ValueError):
    """Bad input, found before any back-end is called.

    Parameters
    ----------
    message : str
        What is wrong and how to fix it (the value refused, the range or form accepted).
    """


class BackendUnavailable(MEiCPError, ImportError):
    """An optional package that a method or tool needs is not importable.

    Parameters
    ----------
    message : str
        What needs the package, and what to install (``pip install "meicp[EXTRA]"``) or to use
        instead.
    """


class SolverError(MEiCPError, RuntimeError):
    """A back-end failed numerically where the input was valid.

    For instance a factorisation that stayed singular, or a QP its solver could not solve.

    Parameters
    ----------
    message : str
        Which back-end failed, how, and what to try.
    """


class NotSolved(MEiCPError, RuntimeError):
    """An analysis needed a solution that the solver did not deliver.

    Only the analyses built on solutions raise it (meicp.physics: a growth mode, a threshold);
    ``solve`` itself returns a Solution with ``success`` False instead.

    Parameters
    ----------
    message : str
        Which solution was missing (the solver missed its tolerance, no threshold in range) and
        what to change.
    """


@contextmanager
def in_family(what: str) -> Iterator[None]:
    """Let only the error family (and KeyboardInterrupt, and other BaseExceptions) leave a block.

    Any other exception from inside ``what`` (a back-end's ValueError, a LinAlgError, a
    FloatingPointError) becomes a SolverError that names it, chained to it (``__cause__``).

    Parameters
    ----------
    what : str
        What runs in the block, for the message.

    Yields
    ------
    None
        The block runs inside.

    Raises
    ------
    SolverError
        For any exception from the block that is not a MEiCPError.

    Examples
    --------
    >>> from meicp._errors import SolverError, in_family
    >>> try:
    ...     with in_family("a solve"):
    ...         raise ValueError("array must not contain infs or NaNs")
    ... except SolverError as exc:
    ...     print(type(exc).__name__, "from", type(exc.__cause__).__name__)
    SolverError from ValueError
    """
    try:
        yield
    except MEiCPError:
        raise
    except Exception as exc:
        raise SolverError(f"{what} failed inside: {type(exc).__name__}: {exc} (a bug in meicp or "
                          "a back-end: please report it with the problem)") from exc
