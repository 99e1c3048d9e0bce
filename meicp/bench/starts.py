"""solve()'s default start set against one start, on the public sets as distributed (no x0).

    python -m meicp.bench.starts [--repeats 3] [--names ...]

For every RANDEICP/NEP instance (solve(problem)) and RANDQEICP instance (solve(quadratic)),
side by side in one run: "one start" is the method's own single default start (spg: the better
projection of ±v; ipopt: its own start), ``solve(..., start_set=False)``, as before the start
set; "default" is solve() with no x0 (its start set). λ is unshifted; the peer's λ is the
published BDCA toolbox's (meicp/data/peer/peer_figures.csv). Times are medians of ``repeats``
runs after a warm-up, BLAS on one thread (solve's default); the ratio is default / one start.
Per family, the total time of each variant and their ratio.
"""
from __future__ import annotations

import numpy as np

from .. import peer
from .._parser import study_parser
from .._solve import solve
from .._text import table
from . import timed


def run(repeats: int = 3, names=None, tol: float = 1e-12):
    rows = []
    for name in names or peer.names():
        inst = peer.load(name)
        q = inst.quadratic
        p = q if q is not None else inst.problem
        shift = 0.0 if q is not None else inst.shift
        t1, s1 = timed(lambda: solve(p, tol=tol, start_set=False), repeats)
        t2, s2 = timed(lambda: solve(p, tol=tol), repeats)
        ref = inst.peer.get("lam", np.nan)
        ok = s2.success and s2.lam - shift - ref >= -1e-9 * (1 + abs(ref))
        rows.append(dict(family=inst.family, instance=name, n=p.n,
                         one_start_lam=f"{s1.lam - shift:.10g}", one_start_s=t1,
                         default_lam=f"{s2.lam - shift:.10g}", default_s=t2,
                         ratio=t2 / t1, peer_lam=f"{ref:.10g}",
                         at_least_peer="yes" if ok else "NO",
                         certified="yes" if s2.certified else "no"))
        print({k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in rows[-1].items()},
              flush=True)
    return rows


def families(rows):
    out = []
    for fam in dict.fromkeys(r["family"] for r in rows):
        r = [x for x in rows if x["family"] == fam]
        t1, t2 = sum(x["one_start_s"] for x in r), sum(x["default_s"] for x in r)
        out.append(dict(family=fam, instances=len(r), one_start_total_s=t1, default_total_s=t2,
                        total_ratio=t2 / t1, max_ratio=max(x["ratio"] for x in r),
                        at_least_peer=f"{sum(x['at_least_peer'] == 'yes' for x in r)}/{len(r)}",
                        certified=f"{sum(x['certified'] == 'yes' for x in r)}/{len(r)}"))
    return out


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """The study from the command line: ``meicp bench --suite starts [ARGS]``, or its
    alias ``python -m meicp.bench.starts [ARGS]``."""
    ap = study_parser(__doc__, prog)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--names", nargs="*")
    args = ap.parse_args(argv)
    rows = run(args.repeats, args.names)
    print(table(families(rows), list(families(rows)[0])))
    print()
    print(table(rows, [c for c in rows[0] if c != "family"]))
    ratios = [r["ratio"] for r in rows]
    print(f"time ratio default/one start: geometric mean {np.exp(np.mean(np.log(ratios))):.2f}, "
          f"max {max(ratios):.2f}; at least the peer: "
          f"{sum(r['at_least_peer'] == 'yes' for r in rows)}/{len(rows)}")


if __name__ == "__main__":
    main(prog="python -m meicp.bench.starts")
