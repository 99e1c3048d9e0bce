"""Suite "small" of `meicp bench` on a subset of its problem sets (the full suite takes about an
hour on a loaded 2-core machine): the chosen random families at the chosen sizes and the named
public instances, measured by the suite's own functions (meicp.bench.suites.small), its table
printed and written to DIR/small.md (its rows to DIR/results.csv, the figure to DIR/small.png).

    python -m meicp.bench.small [--families F ...] [--sizes N ...] [--names NAME ...]
        [--throughput COUNT] [--repeats R] [--out DIR]
    python -m meicp.bench.small --merge RESULTS.csv [RESULTS.csv ...] --out DIR

``--merge`` makes one table of several runs' rows without measuring: a later file's row of a
problem set (and method) replaces an earlier one's, so that a complete run updated by the subsets
measured again since reads as one table (each row keeps the run it came from in results.csv).
"""
from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path

from .._rows import replace_csv
from .measure import COLUMNS, rows_from_csv
from .suites.small import FAMILIES, REPEATS, THROUGHPUT, plots, small_table, subset, throughput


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
    ap.add_argument("--out", type=Path, default=None,
                    help="write small.md and results.csv here")
    ap.add_argument("--merge", nargs="+", type=Path, default=None, metavar="RESULTS.csv",
                    help="one table of these runs' rows, a later file's replacing an earlier's")
    args = ap.parse_args(argv)
    if args.merge:
        measured = merged(args.merge)
    else:
        measured = subset(args.families, args.sizes, args.names, args.repeats)
        if args.throughput:
            measured.append(throughput(args.throughput, THROUGHPUT[1]))
    text = small_table(measured)
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "small.md").write_text(text + "\n")
        replace_csv([asdict(r) for r in measured], args.out / "results.csv", COLUMNS)
        plots(args.out, measured, [], {})          # small.png: seconds against n, log-log


def merged(paths: list[Path]) -> list:
    """The rows of the results.csv files, one per (problem set, method): the last file's."""
    rows: dict[tuple[str, str], object] = {}
    for path in paths:
        for row in rows_from_csv(path):
            rows[(row.instance, row.method)] = row
    return list(rows.values())


if __name__ == "__main__":
    main()
