"""The suites of ``meicp bench``, one module each.

A suite that measures fixed problems has ``instances(quick) -> list[Instance]``: the runner
solves each with every method, then one eigensolve of the same pencil (the baselines). A suite
that decides as it goes (scaling: the next size only while a method keeps up) has
``rows(methods, quick, progress, max_n)``, yielding (row, x) as each finishes. A suite may add
``tables(rows, methods) -> {file name: Markdown}`` and ``plots(out, rows, methods, colors)``
for its own rows; meicp/bench/results.py writes them when the suite ran (name each file in
results.OUTPUT_FILES). The peer suite's own rows (the toolbox, the certified bound) are
interleaved per instance through measure.instance_rows' ``before``/``after`` (peer.PeerRows).
"""
from . import peer, scaling, scenes, small, stress

#: name → module, in the order `meicp bench --suite all` runs them
SUITES = {"peer": peer, "scenes": scenes, "stress": stress, "scaling": scaling, "small": small}
