"""Parameter sweeps on ``dask.distributed``: ``neurosim sweep FILE --seeds A:B --set KEY=V1,V2``.

Every seed × parameter combination is one run of :func:`neurosim.runner.run`, executed in a
worker of a dask cluster (a :class:`distributed.LocalCluster` of single-threaded worker
processes, or an existing cluster given by its scheduler address). Each run writes one trace
into the output directory, named after its seed and swept values
(``seed0007__episodes.count=3.h5``), and ``summary.json`` there lists every run.

Grammar of the command line:

``--seeds``
    ``A:B`` is the half-open range A ≤ seed < B; also a single seed (``7``) or a comma list of
    seeds and ranges (``1,4,10:12``).
``--set KEY=V1,V2,...``
    Sweeps ``KEY`` over the values, each parsed as YAML. The text is split on commas that are
    outside brackets (``[]``, ``{}``) and quotes, so ``--set a=[1,2]`` is the one list value
    ``[1, 2]``, ``--set a=[1,2],[3]`` the two values ``[1, 2]`` and ``[3]``, and a string with a
    comma is quoted: ``--set 'name="a,b"'``. Several ``--set`` give their Cartesian product; a
    ``--set`` with one value is a fixed override (applied to every run, not in the file names).

Every combination is validated (and built once, with the first seed) before anything is
submitted, so a configuration error stops the sweep with ``FILE:LINE:COL`` before any run starts.

Faults: a worker that dies while running a run (SIGKILL, out of memory, a crash) costs that
attempt only; the scheduler starts the run again on another worker, and it has one row in the
summary with its ``attempts``. A run whose workers die four times (dask's
``distributed.scheduler.allowed-failures``, 3 retries) is failed, as is one that raises: the
other runs go on, and the command exits 1.

Resuming: a run is finished when ``summary.json`` lists it complete and its trace exists with
the root attribute ``status == "complete"``, made from the same resolved system (its
``system_yaml`` and ``seed`` attributes match). Every attempt at a run writes a file of its own
(``NAME.h5.<8 hex>.part``) and renames it to ``NAME.h5`` when it ends, and the summary row is
written (atomically) after that, so a run killed midway never looks finished and a trace is
replaced in one step; rerunning the same command computes only the runs that are not finished
(the files of attempts that never ended are removed). A failed run's trace
(``status == "failed"``, rows up to the failure) is kept under its name and recomputed on the
next sweep.

With ``--scheduler``, the workers must have neurosim and the system's plugins installed and see
the system file and the output directory under the same paths (a shared filesystem).

The package: :mod:`.plan` (the grammar and the list of runs), :mod:`.runs` (one run in a
worker, the whole sweep with its summary), :mod:`.driver` (the dask driver, which the paper
reproduction uses too) and :mod:`.cli` (the command).
"""

from .cli import add_parser, cmd_sweep
from .driver import Job, Outcome, run_jobs
from .plan import parse_grid, parse_seeds, plan, split_values
from .runs import run_one, sweep

__all__ = [
    "Job",
    "Outcome",
    "add_parser",
    "cmd_sweep",
    "parse_grid",
    "parse_seeds",
    "plan",
    "run_jobs",
    "run_one",
    "split_values",
    "sweep",
]
