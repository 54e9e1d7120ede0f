"""Reproduction of the paper's three experiments (docs/model.md §4, §10).

Per-seed runs, metrics, acceptance criteria and figures.

One package per experiment (``landmark_stability``, ``confidence_recovery``,
``manipulation``), each split the same way: ``protocol`` (the protocols and the run of one
seed), ``metrics`` (traces reduced to per-seed metrics), ``acceptance`` (the criteria) and
``plotting`` (the figures). Each exports the same three functions:

``run_seed(seed, outdir, quick=False, *, system=None) -> dict``
    Run the experiment for one seed (traces under ``outdir``) and return its per-seed metrics
    as plain JSON data. ``system`` is the system file; by default the one shipped with the
    package (the repository's ``systems/`` is installed as ``synthant.systems``, see
    :func:`synthant.paper.legs.experiment`), so the installed package needs no repository.
``criteria(per_seed) -> dict``
    The experiment's acceptance criteria (model.md §4, §10.3) over the list of per-seed metrics:
    name -> :func:`synthant.paper.stats.criterion` record.
``figures(per_seed, outdir) -> list[Path]``
    The experiment's figures (PNG) written into ``outdir``.

``tools/reproduce_paper.py`` (``make reproduce``) maps ``run_seed`` over the seeds on Dask and
writes ``results.json`` and the figures.
"""
