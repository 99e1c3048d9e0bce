"""Methods side by side on the same instances: median seconds after a warm-up, iterations,
λ and residual, in one run.

    python -m meicp.bench.compare --methods spg enumerate --instances peer:RANDEICP_-1_1_50 \\
        scene:lattice:nx=40,ny=20 --repeats 3

Instance specs: ``peer:NAME`` (meicp.peer; λ reported unshifted), ``peerq:NAME`` (a
RANDQEICP set as the QuadraticMEiCP itself, for methods that take it natively), ``scene:NAME`` or
``scene:NAME:key=value,...`` (the scene's problem; ``friction=μ`` adds sliding friction at the
contact dofs, see meicp.instances.sliding_friction). Method specs: ``NAME`` or
``NAME:key=value,...`` (options for that method only, e.g. ``clarabel:reuse_solver=false``).
Every time is also given as a ratio to one ``eigsh``/``eigh`` of the same (A, B) with no
complementarity (``ratio_eig``; of the symmetric parts for a nonsymmetric problem, of (−K, M)
for a quadratic one) and to the first method listed (``ratio_first``), measured in the same run.
Methods that report their QP costs (``clarabel``, ``cvxpy``) add the set-up seconds, the number
of QPs and the seconds per QP; other methods that report a set-up (``ipopt``: the CasADi build)
add the set-up of their first, warm-up call, which the timed calls then reuse.
"""
from __future__ import annotations

import inspect
import time

import numpy as np

from .. import peer, scenes
from .._errors import InputError, MEiCPError
from .._inputs import is_symmetric
from .._linalg import is_spd, largest_eigpair
from .._parser import study_parser
from .._problem import QuadraticMEiCP
from .._solve import solve
from .._text import parse_assignments, table
from ..instances import sliding_friction
from ..registry import all_methods
from . import Instance, timed


def instance(spec: str) -> Instance:
    kind, _, rest = spec.partition(":")
    if kind == "peer":
        inst = peer.load(rest)
        return Instance(rest, inst.family, inst.problem, inst.shift, inst.x0)
    if kind == "peerq":
        inst = peer.load(rest)
        if inst.quadratic is None:
            raise InputError(
                f"peerq:{rest}: not a quadratic (RANDQEICP) instance; use peer:{rest}.")
        problem = inst.quadratic
        # no x0: the toolbox's z0 belongs to its 2n reduction; the method picks its own start
        return Instance(rest + " (quadratic)", inst.family, problem, 0.0, None)
    if kind == "scene":
        name, _, kv = rest.partition(":")
        params = parse_assignments(filter(None, kv.split(",")), scenes.parameters(name))
        mu = params.pop("friction", None)
        sc = scenes.build(name, **params)
        label = name + (f"({kv})" if kv else "")
        return Instance(label, "scene",
                        sc.problem() if mu is None else sliding_friction(sc, float(mu)))
    raise InputError(f"instance spec {spec!r}: use peer:NAME, peerq:NAME or "
                     "scene:NAME[:key=value,...].")


def reference_pencil(problem):
    """The symmetric pencil whose largest eigenpair is the time unit (``ratio_eig``), or None."""
    if isinstance(problem, QuadraticMEiCP):
        A, B = -problem.K, problem.M
    else:
        A, B = problem.A, problem.B
    if not (is_symmetric(A) and is_symmetric(B)):
        A, B = (A + A.T) * 0.5, (B + B.T) * 0.5
    return (A, B) if is_spd(B) else None


def option_signature(name: str):
    """The signature of a registered method's run (its options and their defaults), or None."""
    method = all_methods().get(name)
    return None if method is None else inspect.signature(method.run)


def method_spec(spec: str) -> tuple[str, dict]:
    """``NAME`` or ``NAME:key=value,...`` → (name, options), the values typed from the method's
    own options (meicp._text.parse_assignments)."""
    name, _, kv = spec.partition(":")
    return name, parse_assignments(filter(None, kv.split(",")), option_signature(name),
                                   what="method options")


#: ``--clock``: wall seconds, or CPU seconds of this process (steadier on a shared machine)
CLOCKS = {"wall": time.perf_counter, "process": time.process_time}


def run(methods, specs, repeats=3, tol=1e-10, starts=1, clock="wall", **options):
    tick = CLOCKS[clock]
    rows = []
    for spec in specs:
        inst = instance(spec)
        p = inst.problem
        pencil = reference_pencil(p)
        t_eig = timed(lambda: largest_eigpair(*pencil), repeats,
                      clock=tick)[0] if pencil else np.nan
        t_first = None
        for m in methods:
            name, own = method_spec(m)
            calls = []

            def call():
                calls.append(solve(p, method=name, tol=tol, x0=inst.x0, starts=starts, seed=0,
                                   **options, **own))
                return calls[-1]
            try:
                t, sol = timed(call, repeats, clock=tick)
            except MEiCPError as exc:
                rows.append(dict(instance=inst.name, n=p.n, method=m, message=str(exc)))
                continue
            t_first = t if t_first is None else t_first
            row = dict(instance=inst.name, n=p.n, method=m, seconds=t, ratio_eig=t / t_eig,
                       ratio_first=t / t_first, iterations=sol.nit, lam=sol.lam - inst.shift,
                       residual=sol.residual, success=sol.success)
            if "qp_solves" in sol.extras:
                row.update(setup_s=sol.stats.setup_seconds, qps=sol.extras["qp_solves"],
                           per_qp_s=sol.extras["seconds_per_qp"])
            elif np.isfinite(calls[0].stats.setup_seconds):   # built in the warm-up, reused after
                row.update(setup_s=calls[0].stats.setup_seconds)
            rows.append(row)
    return rows


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """The study from the command line: ``meicp bench --suite compare [ARGS]``, or its
    alias ``python -m meicp.bench.compare [ARGS]``."""
    ap = study_parser(__doc__, prog)
    ap.add_argument("--methods", nargs="+", default=["spg"])
    ap.add_argument("--instances", nargs="+", required=True)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--starts", type=int, default=1)
    ap.add_argument("--clock", choices=sorted(CLOCKS), default="wall",
                    help="wall seconds (default) or CPU seconds of this process")
    args = ap.parse_args(argv)
    rows = run(args.methods, args.instances, args.repeats, args.tol, args.starts, args.clock)
    columns = ["instance", "n", "method", "seconds", "ratio_eig", "ratio_first", "iterations",
               "lam",
               "residual", "success"]
    if any("qps" in r for r in rows):
        columns += ["setup_s", "qps", "per_qp_s"]
    elif any("setup_s" in r for r in rows):
        columns += ["setup_s"]
    print(table(rows, columns + ["message"]))


if __name__ == "__main__":
    main(prog="python -m meicp.bench.compare")
