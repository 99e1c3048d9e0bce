"""The method registry and the contract between ``solve`` and its methods.

A method is one module of meicp/formulations/ with a function

    run(problem, *, tol, x0, maxiter, time_limit, seed, verbose, <its options>) -> Raw

registered by ``@register(name, check=..., domain=..., cost=..., accuracy=...)``. Its options
are the keyword arguments after the common ones, each with a default; the docstring of ``run``
says what each means in an ``Options:`` section (one ``name: meaning`` entry per option), which
``show_options`` prints. ``check(problem)`` raises InputError (naming the methods to use
instead) when the method cannot take the problem, or BackendUnavailable; ``accepts(problem)``
is the same test as a predicate. A method whose back-end is an optional package declares it
(``package="cvxpy"``): ``all_methods()`` (and so ``meicp.methods()`` and ``auto``) leaves it out
while that package is not installed, and ``get`` raises BackendUnavailable naming the extra of
meicp that installs it (``EXTRAS``). A method registered with ``quadratic=True`` also receives
QuadraticMEiCP problems and returns x = z = (v, λv) (length 2n).

A method never judges itself: it returns its pair (λ, x), the reason it stopped (a
``METHOD_STATUSES`` entry), typed ``Stats``, its own ``extras`` and, optionally, candidate pairs
it found on the way; ``solve`` polishes and judges them all with the one residual.
"""
from __future__ import annotations

import importlib.util
import inspect
import re
import sys
import textwrap
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ._errors import BackendUnavailable, InputError
from ._solution import METHOD_STATUSES, Stats

#: the keyword arguments every run takes from solve; the others are the method's options
COMMON = ("tol", "x0", "maxiter", "time_limit", "seed", "verbose")

#: an optional package → the extra of meicp that installs it (pyproject.toml); a package not
#: here is a core dependency
EXTRAS = {"dask.distributed": "sweep", "numba": "fast", "mkl": "fast"}


_FOUND: set[str] = set()     # found once: a package does not vanish while meicp runs


def installed(module: str) -> bool:
    """Whether ``module`` can be imported, found without importing it. A module set to None in
    sys.modules counts as absent, as ``import`` treats it (that is how tests simulate absence);
    a module once found is remembered (find_spec costs ~0.1 ms, and solve asks on every call)."""
    if module in sys.modules:
        return sys.modules[module] is not None
    if module in _FOUND:
        return True
    try:
        found = importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):        # a parent package missing, or a broken __spec__
        return False
    if found:
        _FOUND.add(module)
    return found


def install_hint(module: str) -> str:
    """How to get ``module``: the meicp extra that holds it, or the core package itself."""
    extra = EXTRAS.get(module)
    if extra is not None:
        return f'pip install "meicp[{extra}]"'
    return (f"pip install {module.split('.')[0]} (a core dependency of meicp: the installation "
            "is incomplete)")


def require(module: str, needed_by: str) -> None:
    """BackendUnavailable naming what to install unless ``module`` is installed."""
    if not installed(module):
        raise BackendUnavailable(f"{needed_by} needs {module}, which is not installed: "
                                 f"{install_hint(module)}.")


@dataclass
class Candidate:
    """A further pair a method found (e.g. a predictor's), for solve to polish and judge. It
    replaces the method's own pair when its polished pair is exact and its λ larger; ``note``
    is added to the message then, with ``{lam}`` standing for the polished λ."""
    lam: float
    x: np.ndarray
    note: str


@dataclass
class Raw:
    """What a formulation returns: an approximate eigenpair and its own report."""
    lam: float
    x: np.ndarray
    nit: int = 0
    message: str = ""
    status: str = "converged"                         # one of METHOD_STATUSES
    stats: Stats = field(default_factory=Stats)
    extras: dict[str, Any] = field(default_factory=dict)
    candidates: list[Candidate] = field(default_factory=list)

    def __post_init__(self):
        if self.status not in METHOD_STATUSES:
            raise ValueError(f"internal: a method returned status {self.status!r}, not one of "
                             f"{', '.join(METHOD_STATUSES)}")


@dataclass(frozen=True)
class Option:
    name: str
    default: Any
    meaning: str


@dataclass(frozen=True)
class Method:
    name: str
    run: Callable[..., Raw]
    check: Callable[[Any], None]
    domain: str                      # which problems, in words (README table, column "accepts")
    cost: str                        # cost per solve or iteration, in words
    accuracy: str                    # what the residual typically is, in words
    uses_start: bool = True          # runs from x0 (so `starts` > 1 means anything)
    coarse_tol: float | None = None  # run to this, polish, and only refine further if needed
    quadratic: bool = False          # takes a QuadraticMEiCP natively (else gets its linearization)
    options: tuple[Option, ...] = ()
    package: str | None = None       # the optional package its back-end imports, if any

    @property
    def available(self) -> bool:
        """Whether the method's package (if it declares one) is installed."""
        return self.package is None or installed(self.package)

    def accepts(self, problem) -> bool:
        """Whether the method takes this problem (``check`` as a predicate)."""
        try:
            self.check(problem)
        except InputError:
            return False
        return True

    def check_options(self, options: dict) -> None:
        """InputError naming every unknown option and listing the method's own."""
        known = {o.name for o in self.options}
        unknown = [k for k in options if k not in known]
        if not unknown:
            return
        names = ", ".join(repr(k) for k in unknown)
        own = (f"its options are {', '.join(o.name for o in self.options)}" if self.options
               else "it takes no options")
        raise InputError(f"method {self.name!r} has no option {names}: {own} "
                         f"(meicp methods --options {self.name} says what each does).")

    def show_options(self) -> str:
        """The options with their defaults and meaning, as text."""
        if not self.options:
            return f"{self.name}: no options"
        lines = [f"{self.name} options:"]
        for o in self.options:
            lines.append(f"  {o.name} (default {o.default!r})")
            lines.append(textwrap.fill(o.meaning, width=96, initial_indent=" " * 6,
                                       subsequent_indent=" " * 6))
        return "\n".join(lines)


_METHODS: dict[str, Method] = {}


def documented_options(run) -> dict[str, str]:
    """name → meaning from the ``Options:`` section of run's docstring: entries ``name: text``
    indented under it, continuation lines indented deeper."""
    doc = inspect.getdoc(run) or ""
    match = re.search(r"^Options:\n((?:[ \t]+.*\n?|\n)*)", doc, flags=re.M)
    out: dict[str, str] = {}
    if match is None:
        return out
    current = None
    for line in match.group(1).splitlines():
        entry = re.match(r"^ {4}(\w+): (.*)$", line)
        if entry:
            current = entry.group(1)
            out[current] = entry.group(2).strip()
        elif line.strip() and current is not None:
            out[current] += " " + line.strip()
    return out


def read_options(name: str, run) -> tuple[Option, ...]:
    """The options of run (its keyword arguments after COMMON) with their documented meaning;
    a TypeError when the signature and the docstring disagree (a method must say what each of
    its options does)."""
    params = [p for p in inspect.signature(run).parameters.values()
              if p.kind is p.KEYWORD_ONLY and p.name not in COMMON]
    meaning = documented_options(run)
    names = [p.name for p in params]
    if set(names) != set(meaning):
        raise TypeError(f"method {name!r}: the options of run ({', '.join(names) or 'none'}) and "
                        f"the Options: section of its docstring ({', '.join(meaning) or 'none'}) "
                        "must name the same options")
    return tuple(Option(p.name, p.default, meaning[p.name]) for p in params)


def register(name: str, *, check, domain: str, cost: str, accuracy: str, uses_start: bool = True,
             coarse_tol: float | None = None, quadratic: bool = False, package: str | None = None):
    """Decorator registering ``run`` as method ``name`` (``package``: the module its back-end
    needs, when that may be missing)."""
    def wrap(run):
        _METHODS[name] = Method(name, run, check, domain, cost, accuracy, uses_start, coarse_tol,
                                quadratic, read_options(name, run), package)
        return run
    return wrap


def get(name: str) -> Method:
    """The registered method ``name``: InputError listing the others when there is none,
    BackendUnavailable naming what to install when its package is missing."""
    if name not in _METHODS:
        raise InputError(f"unknown method {name!r}: choose one of {', '.join(all_methods())} or "
                         "'auto'.")
    method = _METHODS[name]
    if method.package is not None:
        require(method.package, f"method {name!r}")
    return method


def all_methods() -> dict[str, Method]:
    """Every registered method whose package is installed, by name, in registration order
    (meicp.solve imports them all)."""
    return {name: m for name, m in _METHODS.items() if m.available}
