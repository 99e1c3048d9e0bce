"""Methods side by side on the same instances: median seconds after a warm-up, iterations,
λ and residual, in one run.

    python -m meicp.bench.compare --methods spg enumerate --instances peer:RANDEICP_-1_1_50 \\
        scene:lattice:nx=40,ny=20 --repeats 3

Instance specs: ``peer:NAME`` (../shared/peer-data; λ reported unshifted), ``scene:NAME`` or
``scene:NAME:key=value,...`` (the scene's problem). Method specs: ``NAME`` or
``NAME:key=value,...`` (options for that method only, e.g. ``clarabel:reuse_solver=false``).
Every time is also given as a ratio to one ``eigsh``/``eigh`` of the same (A, B) with no
complementarity (``ratio_eig``) and to the first method listed (``ratio_first``), measured in
the same run. Methods that report their QP costs (``clarabel``, ``cvxpy``) add the set-up
seconds, the number of QPs and the seconds per QP.
"""
from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass

import numpy as np

from .. import peer, scenes
from ..linalg import largest_eigpair
from ..problem import MEiCP, MEiCPError
from ..solve import solve


@dataclass
class Instance:
    name: str
    family: str
    problem: MEiCP
    shift: float = 0.0          # reported λ = λ(problem) − shift
    x0: np.ndarray | None = None


def instance(spec: str) -> Instance:
    kind, _, rest = spec.partition(":")
    if kind == "peer":
        inst = peer.load(rest)
        return Instance(rest, inst.family, inst.problem, inst.shift, inst.x0)
    if kind == "scene":
        name, _, kv = rest.partition(":")
        params = {}
        for item in filter(None, kv.split(",")):
            k, _, v = item.partition("=")
            params[k] = json.loads(v)
        sc = scenes.build(name, **params)
        label = name + (f"({kv})" if kv else "")
        return Instance(label, "scene", sc.problem())
    raise MEiCPError(f"instance spec {spec!r}: use peer:NAME or scene:NAME[:key=value,...].")


def method_spec(spec: str) -> tuple[str, dict]:
    """``NAME`` or ``NAME:key=value,...`` → (name, options); values parsed as JSON."""
    name, _, kv = spec.partition(":")
    options = {}
    for item in filter(None, kv.split(",")):
        k, _, v = item.partition("=")
        try:
            options[k] = json.loads(v)
        except json.JSONDecodeError:
            options[k] = v
    return name, options


#: ``--clock``: wall seconds, or CPU seconds of this process (steadier on a shared machine)
CLOCKS = {"wall": time.perf_counter, "process": time.process_time}


def median_time(fn, repeats: int, clock=time.perf_counter):
    """(median seconds of `repeats` calls after one warm-up call, last result)."""
    result = fn()
    times = []
    for _ in range(repeats):
        t = clock()
        result = fn()
        times.append(clock() - t)
    return float(np.median(times)), result


def run(methods, specs, repeats=3, tol=1e-10, starts=1, clock="wall", **options):
    tick = CLOCKS[clock]
    rows = []
    for spec in specs:
        inst = instance(spec)
        p = inst.problem
        t_eig, _ = median_time(lambda: largest_eigpair(p.A, p.B), repeats, tick)
        t_first = None
        for m in methods:
            name, own = method_spec(m)
            try:
                t, sol = median_time(lambda: solve(p, method=name, tol=tol, x0=inst.x0, starts=starts,
                                                   seed=0, **options, **own), repeats, tick)
            except MEiCPError as exc:
                rows.append(dict(instance=inst.name, n=p.n, method=m, message=str(exc)))
                continue
            t_first = t if t_first is None else t_first
            row = dict(instance=inst.name, n=p.n, method=m, seconds=t, ratio_eig=t / t_eig,
                       ratio_first=t / t_first, iterations=sol.nit, lam=sol.lam - inst.shift,
                       residual=sol.residual, success=sol.success)
            if "qp_solves" in sol.info:
                row.update(setup_s=sol.info["setup_seconds"], qps=sol.info["qp_solves"],
                           per_qp_s=sol.info["seconds_per_qp"])
            rows.append(row)
    return rows


def main(argv=None):
    from ..cli import table
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--methods", nargs="+", default=["spg"])
    ap.add_argument("--instances", nargs="+", required=True)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--starts", type=int, default=1)
    ap.add_argument("--clock", choices=sorted(CLOCKS), default="wall",
                    help="wall seconds (default) or CPU seconds of this process")
    args = ap.parse_args(argv)
    rows = run(args.methods, args.instances, args.repeats, args.tol, args.starts, args.clock)
    columns = ["instance", "n", "method", "seconds", "ratio_eig", "ratio_first", "iterations", "lam",
               "residual", "success"]
    if any("qps" in r for r in rows):
        columns += ["setup_s", "qps", "per_qp_s"]
    print(table(rows, columns + ["message"]))


if __name__ == "__main__":
    main()
