"""Reproduction of the paper's three experiments (spec §4, §10).

Per-seed runs, metrics, acceptance criteria and figures.

One module per experiment, each with the same three functions:

``run_seed(seed, outdir, quick=False) -> dict``
    Run the experiment for one seed (traces under ``outdir``) and return its per-seed metrics
    as plain JSON data.
``criteria(per_seed) -> dict``
    The experiment's acceptance criteria (spec §4, §10.3) over the list of per-seed metrics:
    name -> :func:`synthant.paper.stats.criterion` record.
``figures(per_seed, outdir) -> list[Path]``
    The experiment's figures (PNG) written into ``outdir``.

``tools/reproduce_paper.py`` (``make reproduce``) maps ``run_seed`` over the seeds on Dask and
writes ``results.json`` and the figures.
"""
