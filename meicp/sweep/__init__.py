"""Parameter sweeps of a scene on dask.distributed: a results table (CSV) and a phase diagram.

    meicp sweep --grid shortening=0,0.03,0.06,0.09 stiffness_contrast=30,100,300 --out sweep-out

Every grid point (the Cartesian product of the ``--grid`` values, on top of the fixed
``--param`` values) is one task: build the scene, solve its problem for the largest λ (from the
solver's default start and from the held-contact start, meicp.physics.largest_growth), classify
the mode (meicp.physics.classify_mode), and give the stability verdict (Scene.stability: stable
or unstable by proof, else undecided). The tasks run on a dask.distributed LocalCluster on this
machine (one single-threaded worker per core by default) or, with ``--scheduler ADDRESS``, on an
existing cluster; a tqdm bar shows progress. Each row of the table holds the parameters, λ, the
growth rate, the phase (stable, folding, boudinage or other when proven; undecided when neither
a growth mode nor a bound < 0 was found), the verdict and its proven bound, the mode's
wavelength, the residual and the seconds the task took. The phase diagram colours the phase
over two swept parameters (one panel per value of the others; undecided points hollow) or, with
one swept parameter, draws the growth rate.

Runs never lose work: every grid value is checked before any cluster starts; each row is
appended to sweep.csv and flushed as it finishes (the file is put in grid order at the end); a
task that raises is rerun (dask's ``retries``), then becomes an error row, and so does a point
whose worker died on each of dask's attempts; Ctrl-C keeps the finished rows and says where. An
--out folder that already holds results is refused unless --overwrite. Workers import
meicp.sweep.run_point by name: a cluster of your own needs meicp installed, the same version.
"""
from ._command import OUTPUTS, add_arguments, main
from ._grid import check_values, grid_points, parse_grid, parse_values
from ._plot import PHASE_COLOURS, PHASE_LABELS, PHASE_MARKERS, UNITS, axis_label, phase_diagram
from ._run import PROOF_SECONDS, RESULT_COLUMNS, RETRIES, error_row, run_point, sweep, write_csv

__all__ = ["OUTPUTS", "PHASE_COLOURS", "PHASE_LABELS", "PHASE_MARKERS", "PROOF_SECONDS",
           "RESULT_COLUMNS", "RETRIES", "UNITS", "add_arguments", "axis_label", "check_values",
           "error_row", "grid_points", "main",
           "parse_grid", "parse_values", "phase_diagram", "run_point", "sweep", "write_csv"]
