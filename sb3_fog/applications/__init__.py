"""The applications layer's modules outside a package of their own: what a user runs on top of the
core and the evaluation layer.

* :mod:`~sb3_fog.applications.saved_models`: which method a model file holds, loading it, ``sb3-fog eval``;
* :mod:`~sb3_fog.applications.demo`: ``sb3-fog demo``, METRA vs FoG vs random on the point env;
* :mod:`~sb3_fog.applications.downstream`: a high-level SAC that picks a frozen skill every K steps;
* :mod:`~sb3_fog.applications.notebook`: the notebooks' shared set-up;
* :mod:`~sb3_fog.applications.cli_errors`: the errors every command line reports in one line.

The layer's packages are :mod:`sb3_fog.experiments` (configs, runner, sweeps, reports, the gallery,
the ``sb3-fog`` command) and :mod:`sb3_fog.judge` (the human-judge kit), with ``python -m sb3_fog``.
It may import every layer (``tests/test_import_graph.py``; docs/architecture.md). Nothing is imported
here: each module is imported by its own name.
"""
