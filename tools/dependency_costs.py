"""What each heavy dependency costs: its size on disk (with what it alone pulls in) and its
import time.

    python tools/dependency_costs.py

For each top-level dependency, the size is the installed files of its distribution plus those of
every distribution it requires that neither the core nor another listed package already needs
(so the figure is what leaving it out would save); the import time is the median of 5 fresh
interpreters of ``import numpy, scipy.sparse`` then ``import MODULE``, timed from after numpy
and scipy.sparse (those are paid by ``import meicp`` anyway). Reads the installed environment;
prints a Markdown table (the README's "Dependencies" table).
"""
from __future__ import annotations

import importlib.metadata as md
import os
import re
import statistics
import subprocess
import sys

#: distribution → the module to time; the order is the table's
PACKAGES = {"numpy": "numpy", "scipy": "scipy.sparse", "matplotlib": "matplotlib.pyplot",
            "casadi": "casadi", "clarabel": "clarabel", "cvxpy": "cvxpy", "scs": "scs",
            "pyamg": "pyamg", "tqdm": "tqdm", "threadpoolctl": "threadpoolctl",
            "distributed": "dask.distributed", "numba": "numba", "mkl": None}


def requires(dist: str) -> set[str]:
    """The distributions ``dist`` requires (no extras, markers that hold here)."""
    out = set()
    for req in md.requires(dist) or []:
        if "extra ==" in req:
            continue
        name = re.split(r"[ ;<>=!~\[(]", req, maxsplit=1)[0]
        out.add(name.lower().replace("_", "-"))
    return out


def closure(dist: str) -> set[str]:
    seen, todo = set(), [dist.lower()]
    while todo:
        d = todo.pop()
        if d in seen:
            continue
        try:
            md.distribution(d)
        except md.PackageNotFoundError:
            continue
        seen.add(d)
        todo.extend(requires(d))
    return seen


def size_mb(dist: str) -> float:
    d = md.distribution(dist)
    return sum(os.path.getsize(d.locate_file(f)) for f in d.files or []
               if os.path.isfile(d.locate_file(f))) / 1e6


def import_ms(module: str) -> float:
    code = ("import time, numpy, scipy.sparse; t = time.perf_counter(); import {m}; "
            "print(time.perf_counter() - t)").format(m=module)
    runs = [float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                 check=True).stdout) for _ in range(5)]
    return 1000 * statistics.median(runs)


def main() -> None:
    closures = {d: closure(d) for d in PACKAGES}
    print("| dependency | own MB | MB with what it alone pulls in | import ms |")
    print("|---|---|---|---|")
    for dist, module in PACKAGES.items():
        others = set().union(*(c for d, c in closures.items() if d != dist))
        alone = {dist} | (closures[dist] - others)
        ms = "—" if module is None else f"{import_ms(module):.0f}"
        print(f"| {dist} | {size_mb(dist):.0f} | {sum(map(size_mb, alone)):.0f} | {ms} |")


if __name__ == "__main__":
    main()
