"""Suite "small" of `meicp bench` on a subset of its problem sets (the full suite takes about an
hour on a loaded 2-core machine): the chosen random families at the chosen sizes and the named
public instances, measured by the suite's own functions (meicp.bench.suites.small), its table
printed and written to DIR/small.md.

    python -m meicp.bench.small [--families F ...] [--sizes N ...] [--names NAME ...]
        [--throughput COUNT] [--repeats R] [--out DIR]
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .suites.small import FAMILIES, REPEATS, THROUGHPUT, small_table, subset, throughput


def main(argv: list[str] | None = None) -> None:
    """The command line (module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m meicp.bench.small",
                                 description="Suite 'small' on a subset of its problem sets.")
    ap.add_argument("--families", nargs="*", default=[], choices=FAMILIES)
    ap.add_argument("--sizes", nargs="*", type=int, default=[])
    ap.add_argument("--names", nargs="*", default=[], help="public instances (meicp.peer)")
    ap.add_argument("--throughput", type=int, default=0,
                    help=f"also solve_batch on this many problems of n = {THROUGHPUT[1]}")
    ap.add_argument("--repeats", type=int, default=REPEATS)
    ap.add_argument("--out", type=Path, default=None, help="write small.md here")
    args = ap.parse_args(argv)
    measured = subset(args.families, args.sizes, args.names, args.repeats)
    if args.throughput:
        measured.append(throughput(args.throughput, THROUGHPUT[1]))
    text = small_table(measured)
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "small.md").write_text(text + "\n")


if __name__ == "__main__":
    main()
