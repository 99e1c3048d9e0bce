"""Measure the peer's figures afresh: the BDCA toolbox on every peer instance, through Octave.

    nice -n 10 python tools/measure_peer_figures.py TOOLBOX_DIR [--out
    meicp/data/peer/peer_figures.csv]

TOOLBOX_DIR is a checkout of https://github.com/niuyishuai/BDCA_SEiCP_SQEiCP (MIT licence); GNU
Octave's octave-cli must be on PATH (Debian/Ubuntu: apt-get install octave). Each instance is run
by ``meicp.bench.peer_toolbox.PeerToolbox`` (the toolbox's BDCA, LnP model, its published
settings; timed inside Octave around the solver call, BLAS on one thread): a first call as the
warm-up, whose time chooses the repeats (5 below 1 s, 3 below 20 s, else 1), and the median of
those. The CSV is the one ``meicp.peer.peer_figures()`` reads; with ``--previous`` the ratio of
the fresh wall times to another CSV's is printed per instance, with the geometric mean.
"""
from __future__ import annotations

import argparse
import csv
import datetime
import math
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from meicp.bench.peer_toolbox import PeerToolbox  # noqa: E402

COLUMNS = ["instance", "n", "seconds", "cpu_seconds", "repeats", "iterations", "capped", "lam",
           "residual",
           "quadratic_residual", "machine", "date", "settings"]


def repeats_after(first_seconds: float) -> int:
    return 5 if first_seconds < 1.0 else 3 if first_seconds < 20.0 else 1


def header(machine: str, date: str, loads: tuple[str, str], niceness: int, rows: list[dict]) -> str:
    over = [float(r["seconds"]) / float(r["cpu_seconds"]) for r in rows
            if float(r["cpu_seconds"]) > 0]
    spread = (f"; wall / CPU {min(over):.2f}–{max(over):.2f}, geometric mean "
              f"{math.exp(sum(map(math.log, over)) / len(over)):.2f}") if over else ""
    return (
        "# The BDCA toolbox's own figures on these sets, measured by "
        "tools/measure_peer_figures.py\n"
        "# (meicp.bench.peer_toolbox): its BDCA, LnP model, published settings (tolx 1e-8, FISTA "
        "tolerance\n"
        "# 1e-6, at most 1e4 iterations, exact line search, the stored x0 / z0; etabar = n, on "
        "RANDQEICP\n"
        "# 10*max(condest G, condest D) on its 2n reduction), timed inside Octave around the "
        "solver call:\n"
        "# seconds = wall (tic/toc), cpu_seconds = cputime, medians of `repeats` calls after a "
        "warm-up.\n"
        "# λ unshifted; residual is meicp's residual (formulations/conventions.md) of the "
        "toolbox's x on\n"
        "# meicp's instance (RANDQEICP: z on the 2n reduction, n = 2 x its size; "
        "quadratic_residual: the\n"
        "# quadratic problem itself with v = z[n:]).\n"
        f"# Machine: {machine}; {date}. Shared with other jobs: 1-min load average {loads[0]} at "
        "the start,\n"
        f"# {loads[1]} at the end, run at niceness {niceness}{spread}\n"
        "# (the wall times include waiting for a core; the CPU times do not).\n")


def load_average() -> str:
    try:
        return f"{os.getloadavg()[0]:.1f}"
    except OSError:
        return "unknown"


def previous_seconds(path: Path) -> dict[str, float]:
    with path.open(encoding="utf-8") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        return {r["instance"]: float(r["seconds"]) for r in rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("toolbox", type=Path, help="a checkout of niuyishuai/BDCA_SEiCP_SQEiCP")
    here = Path(__file__).resolve().parents[1]
    ap.add_argument("--out", type=Path,
                    default=here / "meicp" / "data" / "peer" / "peer_figures.csv")
    ap.add_argument("--previous", type=Path,
                    help="a peer_figures.csv to compare the wall times with")
    ap.add_argument("--names", nargs="*",
                    help="only these instances (default: all in the checkout)")
    args = ap.parse_args(argv)
    before = previous_seconds(args.previous) if args.previous else {}
    date = datetime.date.today().isoformat()
    start_load = load_average()
    rows = []
    with PeerToolbox(args.toolbox) as toolbox:
        machine = toolbox.machine
        print(f"{machine}; Octave ready in {toolbox.startup_seconds:.2f} s", flush=True)
        for name in args.names or toolbox.names():
            first = toolbox.run(name, repeats=1, warmup=False)
            k = repeats_after(first.seconds)
            run = first if k == 1 else toolbox.run(name, repeats=k, warmup=False)
            qres = "" if run.quadratic_residual is None else f"{run.quadratic_residual:.1e}"
            rows.append(dict(instance=name, n=run.n, seconds=f"{run.seconds:.3f}",
                             cpu_seconds=f"{run.cpu_seconds:.3f}", repeats=k,
                             iterations=run.iterations, capped="yes" if run.capped else "no",
                             lam=f"{run.lam:.10g}", residual=f"{run.residual:.1e}",
                             quadratic_residual=qres,
                             machine=machine, date=date, settings=run.settings))
            ratio = f"  {run.seconds / before[name]:.2f}x the previous" if name in before else ""
            print(f"{name}: {run.seconds:.3f} s wall, {run.cpu_seconds:.3f} s CPU (median of {k}), "
                  f"{run.iterations} iterations, λ {run.lam:.10g}, residual "
                  f"{run.residual:.1e}{ratio}",
                  flush=True)
    ratios = [float(r["seconds"]) / before[r["instance"]] for r in rows if r["instance"] in before]
    if ratios:
        geo = math.exp(sum(math.log(q) for q in ratios) / len(ratios))
        print(f"fresh / previous wall seconds on {len(ratios)} instances: "
              f"{min(ratios):.2f}–{max(ratios):.2f}, geometric mean {geo:.2f}")
    with args.out.open("w", encoding="utf-8", newline="") as f:
        f.write(header(machine, date, (start_load, load_average()), os.nice(0), rows))
        writer = csv.DictWriter(f, COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
