"""Time-integration benchmark: cost per step of meicp.dynamics.simulate with many contact changes.

    python -m meicp.bench.dynamics [--sizes 40x10 100x20] [--steps 300] [--clarabel-first]

A visco-elastic lattice (base and lid) starts from a random state whose contact dofs sit 100 times
closer to their obstacle than the typical displacement, so that contacts close and open all the
time (the hard case for the step's complementarity problem). Reported: kept dofs, steps, steps
whose active set changed, Clarabel calls, seconds per step (set-up included; one run: the
machine is shared, so read the figures as orders of magnitude). ``--clarabel-first`` also times
the check mode (``reuse_active_set=False``: Clarabel solves every step, then the exact
active-set solve) and reports the largest difference between the two trajectories.
"""
from __future__ import annotations

import numpy as np

from .. import dynamics, scenes
from .._parser import study_parser
from .._text import header, row
from . import timed


def run(sizes=((40, 10), (100, 20)), steps=300, dt=0.1, clarabel_first=False):
    rows = []
    for nx, ny in sizes:
        scene = scenes.build("lattice", nx=nx, ny=ny, lid=True, regime="visco-elastic")
        b = scene.boundary
        z = np.random.default_rng(0).standard_normal(b.n_kept)
        held = ~b.free_reduced
        z[held] = 0.01 * np.abs(z[held])
        u0 = 0.01 * b.expand(z)
        _ = scene.stiffness, scene.mass, scene.viscosity           # assembly is not timed
        modes = [("active set, Clarabel as fallback", True)] + (
            [("Clarabel first at every step", False)] if clarabel_first else [])
        first = None
        for label, reuse in modes:
            seconds, tr = timed(lambda: dynamics.simulate(scene, u0, None, steps * dt, dt,
                                                          reuse_active_set=reuse), 1, warmup=False)
            on = tr.gap() == 0
            diff = ("" if first is None
                    else f"{np.abs(tr.u - first.u).max() / np.abs(first.u).max():.1e}")
            first = first or tr
            rows.append(dict(scene=f"lattice {nx}×{ny}", dofs=b.n_kept, mode=label, steps=tr.steps,
                             changes=int(np.any(on[1:] != on[:-1], axis=1).sum()),
                             clarabel=tr.qp_solves, ms_per_step=1e3 * seconds / tr.steps,
                             diff=diff))
    return rows


def table(rows) -> str:
    columns = ["scene", "kept dofs", "mode", "steps", "steps with a contact change",
               "Clarabel calls",
               "ms per step", "max difference to the first mode (relative)"]
    return "\n".join([header(columns)] + [
        row([r["scene"], f"{r['dofs']:,}", r["mode"], str(r["steps"]), str(r["changes"]),
             str(r["clarabel"]), f"{r['ms_per_step']:.2f}", r["diff"]]) for r in rows])


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """The study from the command line: ``meicp bench --suite dynamics [ARGS]``, or its
    alias ``python -m meicp.bench.dynamics [ARGS]``."""
    ap = study_parser(__doc__, prog)
    ap.add_argument("--sizes", nargs="+", default=["40x10", "100x20"], help="lattices NXxNY")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--clarabel-first", action="store_true", help="also time the check mode")
    args = ap.parse_args(argv)
    sizes = [tuple(int(v) for v in s.lower().split("x")) for s in args.sizes]
    print(table(run(sizes, args.steps, clarabel_first=args.clarabel_first)))


if __name__ == "__main__":
    main(prog="python -m meicp.bench.dynamics")
