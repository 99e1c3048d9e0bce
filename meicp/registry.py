"""The method registry: how a method plugs into ``solve``, and the contract between them.

A method is one module of ``meicp/_formulations/`` (found and imported by that package) with a
function::

    run(problem, *, tol, x0, maxiter, time_limit, seed, verbose, <its options>) -> Raw

registered by ``@register(name, check=..., domain=..., cost=..., accuracy=..., <traits>)``. The
traits say everything ``solve`` and the benchmarks need to know about the method, so that no
module outside the method's own names it in a decision:

- ``auto``: the :class:`AutoRule` s by which ``method="auto"`` picks it (a priority and a
  predicate that gives the reason, or None); :func:`choose` asks every method's rules in order
  of priority;
- ``starts``: its default start provider (``meicp._start_set``), called by ``solve`` when no x0
  is given;
- ``time_limit``: whether its ``run`` honours a time limit (stops at the deadline between
  iterations);
- ``complementarity``: whether it solves problems with complementarity dofs at all (the
  eigensolver fast path does not: the benchmarks leave it out);
- ``uses_start``, ``coarse_tol``, ``quadratic``, ``package`` (below).

What to suggest instead when a method refuses a problem is not written by hand: ``check``
raises an InputError saying why, and :meth:`Method.require` adds the names of the registered
methods that take the problem.

A method's options are the keyword arguments of ``run`` after the common ones, each with a
default; its docstring documents each in an ``Options`` section, numpydoc style (``name : type``
then the meaning indented below), which ``show_options`` prints. A method whose back-end is an
optional package declares it (``package="cvxpy"``): ``all_methods()`` (and so
``meicp.methods()`` and ``auto``) leaves it out while that package is not installed, and ``get``
raises BackendUnavailable naming the extra of meicp that installs it (``EXTRAS``). A method
registered with ``quadratic=True`` also receives QuadraticMEiCP problems and returns
x = z = (v, λv) (length 2n).

A method never judges itself: it returns its pair (λ, x), the reason it stopped (a
``METHOD_STATUSES`` entry), typed ``Stats``, its own ``extras`` and, optionally, candidate pairs
it found on the way; ``solve`` polishes and judges them all with the one residual.

Over 400 lines: one concern, the seam where a method plugs in: the Method record and its
traits, what a method returns (Raw, Candidate), when auto picks it (AutoRule) and what it
starts from (StartSet), its options read from its docstring, and the functions that register,
find and choose methods.
About half the lines are the numpydoc sections and examples of these public names.
"""
from __future__ import annotations

import importlib.util
import inspect
import re
import sys
import textwrap
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ._errors import BackendUnavailable, InputError
from ._solution import METHOD_STATUSES, Solution, Stats

if TYPE_CHECKING:
    from ._deadline import Deadline
    from ._problem import MEiCP, QuadraticMEiCP

#: the keyword arguments every run takes from solve; the others are the method's options
COMMON = ("tol", "x0", "maxiter", "time_limit", "seed", "verbose")

#: an optional package → the extra of meicp that installs it (pyproject.toml); a package not
#: here is a core dependency
EXTRAS = {"dask.distributed": "sweep", "numba": "fast", "mkl": "fast", "pyscipopt": "global"}


_FOUND: set[str] = set()     # found once: a package does not vanish while meicp runs


def installed(module: str) -> bool:
    """Whether ``module`` can be imported, found without importing it.

    A module set to None in sys.modules counts as absent, as ``import`` treats it (that is how
    tests simulate absence); a module once found is remembered (find_spec costs ~0.1 ms, and
    solve asks on every call).

    Parameters
    ----------
    module : str
        A module's dotted name, e.g. "dask.distributed".

    Returns
    -------
    bool
        True when an import of ``module`` would find it.

    Examples
    --------
    >>> from meicp import registry
    >>> registry.installed("numpy"), registry.installed("no_such_package")
    (True, False)
    """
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
    """How to get ``module``: the meicp extra that holds it, or the core package itself.

    Parameters
    ----------
    module : str
        A module's dotted name.

    Returns
    -------
    str
        A pip command (with a word on why, for a core dependency).

    Examples
    --------
    >>> from meicp import registry
    >>> registry.install_hint("dask.distributed")
    'pip install "meicp[sweep]"'
    """
    extra = EXTRAS.get(module)
    if extra is not None:
        return f'pip install "meicp[{extra}]"'
    return (f"pip install {module.split('.')[0]} (a core dependency of meicp: the installation "
            "is incomplete)")


def require(module: str, needed_by: str) -> None:
    """Raise BackendUnavailable naming what to install unless ``module`` is installed.

    Parameters
    ----------
    module : str
        A module's dotted name.
    needed_by : str
        What needs it, for the message (e.g. "method 'cvxpy'").

    Raises
    ------
    BackendUnavailable
        ``module`` is not installed; the message gives :func:`install_hint`.
    """
    if not installed(module):
        raise BackendUnavailable(f"{needed_by} needs {module}, which is not installed: "
                                 f"{install_hint(module)}.")


@dataclass
class Candidate:
    """A further pair a method found (e.g. a predictor's), for solve to polish and judge.

    It replaces the method's own pair when its polished pair is exact and its λ larger.

    Attributes
    ----------
    lam : float
        The candidate's λ.
    x : ndarray
        Its vector.
    note : str
        Added to the Solution's message when the candidate is taken, with ``{lam}`` standing
        for the polished λ.
    """
    lam: float
    x: np.ndarray
    note: str


@dataclass
class Raw:
    """What a method's ``run`` returns: an approximate eigenpair and its own report.

    ``solve`` polishes and judges it (and its candidates) with the one residual: a Raw never
    says whether it solved the problem.

    Attributes
    ----------
    lam : float
        The method's λ.
    x : ndarray
        Its vector (length n; z = (v, λv), length 2n, for a quadratic problem).
    nit : int
        Iterations.
    message : str
        What the method has to say about its run.
    status : str
        Why it stopped: one of METHOD_STATUSES ("converged", "max_iter", "time_limit",
        "stalled", "no_solution", "backend_error").
    stats : Stats
        Typed counts (mat-vecs, factorisations, ...).
    extras : dict
        Method-specific results.
    candidates : list of Candidate
        Further pairs for solve to polish and judge.

    Raises
    ------
    ValueError
        A status outside METHOD_STATUSES (a method's bug, hence no InputError).
    """
    lam: float
    x: np.ndarray
    nit: int = 0
    message: str = ""
    status: str = "converged"
    stats: Stats = field(default_factory=Stats)
    extras: dict[str, Any] = field(default_factory=dict)
    candidates: list[Candidate] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.status not in METHOD_STATUSES:
            raise ValueError(f"internal: a method returned status {self.status!r}, not one of "
                             f"{', '.join(METHOD_STATUSES)}")


@dataclass(frozen=True)
class Option:
    """One option of a method: its name, default and documented meaning.

    Attributes
    ----------
    name : str
        The keyword argument of the method's ``run``.
    default : object
        Its default.
    kind : str
        Its type as the Options section of ``run``'s docstring writes it.
    meaning : str
        What it does, from that section.
    """
    name: str
    default: Any
    kind: str
    meaning: str


@dataclass(frozen=True)
class AutoRule:
    """When ``method="auto"`` picks a method.

    Rules of every method are asked in order of ``priority``, lowest first; the first reason
    wins (:func:`choose`).

    Attributes
    ----------
    priority : int
        The rule's place in the order, lowest first.
    when : callable
        ``when(problem, quadratic)`` gives the reason the method fits (a phrase for the
        Solution's message), or None; ``problem`` is the linear form, ``quadratic`` whether it
        is the linearization of a QuadraticMEiCP.
    """
    priority: int
    when: Callable[[MEiCP, bool], str | None]


@dataclass
class StartSet:
    """What solve() runs when no x0 is given, as a method's start provider makes it.

    Attributes
    ----------
    first : ndarray or None
        The first start; None: the method's own default start.
    extras : list
        Further starts (None among them: the method's default), screened at the coarse
        tolerance.
    top : float or None
        λ_max(A, B) when computed: no solution lies above it.
    top_vector : ndarray or None
        Its eigenvector.
    solution : Solution or None
        A solution already found (solve() returns it without running the method).
    via_reduction : bool
        A quadratic problem: solve() tries its 2n reduction first.
    note : str
        What the Solution's message should say of the start set (e.g. why a start eigensolve
        was left out under a time limit).
    names : list of str
        What each start is, ``first`` then ``extras`` (the Solution's message names the start
        its pair came from); empty: "start 1", "start 2", ...
    """
    first: np.ndarray | None = None
    extras: list = field(default_factory=list)
    top: float | None = None
    top_vector: np.ndarray | None = None
    solution: Solution | None = None
    via_reduction: bool = False
    note: str = ""
    names: list[str] = field(default_factory=list)

    def name(self, k: int) -> str:
        """What start ``k`` is.

        Parameters
        ----------
        k : int
            0 for ``first``, 1… for ``extras``.

        Returns
        -------
        str
            Its entry of ``names``, or "start k+1".
        """
        return self.names[k] if k < len(self.names) else f"start {k + 1}"


#: what a start provider is: (problem, its quadratic form or None, the clock) → the start set
StartProvider = Callable[["MEiCP", "QuadraticMEiCP | None", "Deadline"], StartSet]


@dataclass(frozen=True)
class Method:
    """A registered method and its traits (the module docstring says what each is for).

    Made by :func:`register`; :func:`get` and :func:`all_methods` return them.

    Attributes
    ----------
    name : str
        The method's name (``solve(problem, method=name)``).
    run : callable
        Its ``run(problem, *, tol, x0, maxiter, time_limit, seed, verbose, <options>)``,
        returning a :class:`Raw`.
    check : callable
        ``check(problem)`` raises InputError saying why the method cannot take the problem.
    domain : str
        Which problems, in words (the README's table, column "accepts").
    cost : str
        The cost per solve or iteration, in words.
    accuracy : str
        What the residual typically is, in words.
    uses_start : bool
        It runs from x0 (so ``starts`` > 1 means anything).
    coarse_tol : float or None
        Run to this, polish, and only refine further if needed.
    quadratic : bool
        It takes a QuadraticMEiCP natively (else it gets the linearization).
    options : tuple of Option
        Its options (the keyword arguments of ``run`` after COMMON).
    package : str or None
        The optional package its back-end imports, if any.
    auto : tuple of AutoRule
        When ``auto`` picks it.
    starts : callable or None
        Its default start provider without x0: (problem, its quadratic form or None, the
        clock) → :class:`StartSet`.
    time_limit : bool
        Its run stops at a time limit between iterations.
    complementarity : bool
        It takes problems with complementarity dofs.
    """
    name: str
    run: Callable[..., Raw]
    check: Callable[[Any], None]
    domain: str
    cost: str
    accuracy: str
    uses_start: bool = True
    coarse_tol: float | None = None
    quadratic: bool = False
    options: tuple[Option, ...] = ()
    package: str | None = None
    auto: tuple[AutoRule, ...] = ()
    starts: StartProvider | None = None
    time_limit: bool = False
    complementarity: bool = True

    @property
    def available(self) -> bool:
        """Whether the method's package (if it declares one) is installed."""
        return self.package is None or installed(self.package)

    def accepts(self, problem: MEiCP | QuadraticMEiCP) -> bool:
        """Whether the method takes this problem (``check`` as a predicate).

        Parameters
        ----------
        problem : MEiCP or QuadraticMEiCP
            The problem to check.

        Returns
        -------
        bool
            False where ``check`` raises InputError.

        Examples
        --------
        >>> import numpy as np, meicp
        >>> from meicp import registry
        >>> nonsymmetric = meicp.MEiCP(np.array([[2.0, 1.0], [0.0, 2.0]]), np.eye(2))
        >>> registry.get("spg").accepts(nonsymmetric)
        False
        """
        try:
            self.check(problem)
        except InputError:
            return False
        return True

    def require(self, problem: MEiCP | QuadraticMEiCP) -> None:
        """``check``, with the methods that do take the problem named in the InputError.

        Parameters
        ----------
        problem : MEiCP or QuadraticMEiCP
            The problem to check.

        Raises
        ------
        InputError
            The method does not take the problem: why, and which registered methods do.

        Examples
        --------
        >>> import numpy as np, meicp
        >>> from meicp import registry
        >>> nonsymmetric = meicp.MEiCP(np.array([[2.0, 1.0], [0.0, 2.0]]), np.eye(2))
        >>> registry.get("spg").require(nonsymmetric)
        Traceback (most recent call last):
        ...
        meicp._errors.InputError: method 'spg' needs symmetric A and B, ...; use ..., which take it.
        """
        try:
            self.check(problem)
        except InputError as exc:
            others = [m.name for m in all_methods().values()
                      if m.name != self.name and m.accepts(problem)]
            instead = (f"; use {' or '.join(repr(o) for o in others)}, which take it" if others
                       else "; no registered method takes it")
            raise InputError(f"{str(exc).rstrip('.')}{instead}.") from None

    def check_options(self, options: dict[str, Any]) -> None:
        """Refuse the options the method does not have.

        Parameters
        ----------
        options : dict
            Option name → value, as given to ``solve``.

        Raises
        ------
        InputError
            Naming every unknown option and listing the method's own.
        """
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
        """The options with their defaults and meaning, as text (``meicp methods --options``).

        Returns
        -------
        str
            A line per option (name, type, default), its meaning wrapped below it.
        """
        if not self.options:
            return f"{self.name}: no options"
        lines = [f"{self.name} options:"]
        for o in self.options:
            lines.append(f"  {o.name} : {o.kind} (default {o.default!r})")
            lines.append(textwrap.fill(o.meaning, width=96, initial_indent=" " * 6,
                                       subsequent_indent=" " * 6))
        return "\n".join(lines)


_METHODS: dict[str, Method] = {}


def documented_options(run: Callable[..., Any]) -> dict[str, tuple[str, str]]:
    """The options documented in the numpydoc ``Options`` section of run's docstring.

    Entries are ``name : type`` with their meaning indented below, as in a Parameters section.

    Parameters
    ----------
    run : callable
        A method's ``run``.

    Returns
    -------
    dict
        Option name → (type, meaning), in the order documented; empty without the section.

    Examples
    --------
    >>> from meicp import registry
    >>> def run(problem, *, tol, memory=10):
    ...     '''A method.
    ...
    ...     Options
    ...     -------
    ...     memory : int
    ...         How many past values the line search compares with.
    ...     '''
    >>> registry.documented_options(run)
    {'memory': ('int', 'How many past values the line search compares with.')}
    """
    doc = inspect.getdoc(run) or ""
    match = re.search(r"^Options\n-+\n((?:[^\n]*\n?)*?)(?=^\S[^\n]*\n-+\n|\Z)", doc, flags=re.M)
    out: dict[str, tuple[str, str]] = {}
    if match is None:
        return out
    current = None
    for line in match.group(1).splitlines():
        entry = re.match(r"^(\w+) : (.*)$", line)
        if entry:
            current = entry.group(1)
            out[current] = (entry.group(2).strip(), "")
        elif line.strip() and current is not None:
            kind, meaning = out[current]
            out[current] = (kind, f"{meaning} {line.strip()}".strip())
    return out


def read_options(name: str, run: Callable[..., Any]) -> tuple[Option, ...]:
    """The options of run (its keyword arguments after COMMON), with their type and meaning.

    Parameters
    ----------
    name : str
        The method's name, for the message.
    run : callable
        The method's ``run``.

    Returns
    -------
    tuple of Option
        In the order of run's signature, each with its default and its documented type and
        meaning (:func:`documented_options`).

    Raises
    ------
    TypeError
        The signature and the Options section do not name the same options (a method must
        say what each of its options does; a programming error, hence no InputError).
    """
    params = [p for p in inspect.signature(run).parameters.values()
              if p.kind is p.KEYWORD_ONLY and p.name not in COMMON]
    documented = documented_options(run)
    names = [p.name for p in params]
    if set(names) != set(documented):
        raise TypeError(f"method {name!r}: the options of run ({', '.join(names) or 'none'}) and "
                        "the Options section of its docstring "
                        f"({', '.join(documented) or 'none'}) must name the same options")
    return tuple(Option(p.name, p.default, *documented[p.name]) for p in params)


def register(name: str, *, check: Callable[[Any], None], domain: str, cost: str, accuracy: str,
             uses_start: bool = True, coarse_tol: float | None = None, quadratic: bool = False,
             package: str | None = None, auto: tuple[AutoRule, ...] = (),
             starts: StartProvider | None = None, time_limit: bool = False,
             complementarity: bool = True) -> Callable[[Callable[..., Raw]], Callable[..., Raw]]:
    """Decorator registering ``run`` as method ``name`` with its traits (the module docstring).

    Parameters
    ----------
    name : str
        The method's name (``solve(problem, method=name)``).
    check : callable
        ``check(problem)`` raises InputError saying why the method cannot take the problem
        (or BackendUnavailable), before any back-end is called.
    domain, cost, accuracy : str
        What the method accepts, what it costs and how accurate it is, in words (the README's
        table and ``meicp methods``).
    uses_start, coarse_tol, quadratic, package, auto, starts, time_limit, complementarity
        The traits of :class:`Method`.

    Returns
    -------
    callable
        The decorator; it returns ``run`` unchanged.
    """
    def wrap(run: Callable[..., Raw]) -> Callable[..., Raw]:
        _METHODS[name] = Method(name, run, check, domain, cost, accuracy, uses_start, coarse_tol,
                                quadratic, read_options(name, run), package, tuple(auto), starts,
                                time_limit, complementarity)
        return run
    return wrap


def unregister(name: str) -> None:
    """Remove method ``name`` from the registry (a stand-in registered by a test).

    Parameters
    ----------
    name : str
        The method's name; a name not registered is ignored.
    """
    _METHODS.pop(name, None)


@contextmanager
def registered(name: str, run: Callable[..., Raw], **traits: Any) -> Iterator[Method]:
    """Register method ``name`` for the block of a ``with`` statement only.

    Parameters
    ----------
    name : str
        The method's name, not registered yet.
    run : callable
        Its ``run`` (as for :func:`register`).
    **traits
        The keyword arguments of :func:`register` (check, domain, cost, accuracy, ...).

    Yields
    ------
    Method
        The registered method; it is unregistered when the block ends.

    Raises
    ------
    ValueError
        A method of that name is registered already.
    """
    if name in _METHODS:
        raise ValueError(f"method {name!r} is registered already")
    register(name, **traits)(run)
    try:
        yield _METHODS[name]
    finally:
        unregister(name)


def get(name: str) -> Method:
    """The registered method ``name``.

    Parameters
    ----------
    name : str
        A method's name (``meicp.methods()`` lists them).

    Returns
    -------
    Method
        The method and its traits.

    Raises
    ------
    InputError
        No method of that name: the message lists the others.
    BackendUnavailable
        Its package is missing: the message says what to install.

    Examples
    --------
    >>> from meicp import registry
    >>> method = registry.get("spg")
    >>> method.quadratic, [o.name for o in method.options][:2]
    (False, ['start', 'memory'])
    """
    if name not in _METHODS:
        raise InputError(f"unknown method {name!r}: choose one of {', '.join(all_methods())} "
                         "or 'auto'.")
    method = _METHODS[name]
    if method.package is not None:
        require(method.package, f"method {name!r}")
    return method


def all_methods() -> dict[str, Method]:
    """Every registered method whose package is installed.

    Returns
    -------
    dict
        Name → :class:`Method`, in registration order (meicp._formulations imports them all).
    """
    return {name: m for name, m in _METHODS.items() if m.available}


def choose(problem: MEiCP, quadratic: bool = False) -> tuple[str, str]:
    """The method ``auto`` picks for ``problem``, and why.

    The first rule, by priority, of the available methods whose predicate gives a reason
    (:class:`AutoRule`).

    Parameters
    ----------
    problem : MEiCP
        The linear form of the problem.
    quadratic : bool, optional
        ``problem`` is the linearization of a QuadraticMEiCP.

    Returns
    -------
    name : str
        The method's name.
    reason : str
        Why, for the Solution's message.

    Raises
    ------
    InputError
        No registered method takes the problem.

    Examples
    --------
    >>> import numpy as np, meicp
    >>> from meicp import registry
    >>> registry.choose(meicp.MEiCP(np.array([[2.0, 1.0], [1.0, 2.0]]), np.eye(2)))
    ('enumerate', 'small (n = 2, |C| = 2): exact enumeration of the 2^2 faces')
    """
    rules = sorted(((rule.priority, k, m.name, rule) for k, m in enumerate(all_methods().values())
                    for rule in m.auto), key=lambda r: r[:2])
    for _, _, name, rule in rules:
        why = rule.when(problem, quadratic)
        if why:
            return name, why
    raise InputError("no registered method takes this problem (n = "
                     f"{problem.n}, |C| = {problem.comp_idx.size}, symmetric = "
                     f"{problem.is_symmetric}): `meicp methods` says what each accepts.")
