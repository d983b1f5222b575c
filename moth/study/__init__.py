"""The simulation study: designs, the sweep, its records, statistics, the report and figures.

- :mod:`moth.study.design` — a study as cells (configurations) × runs; seeds by cell name;
- :mod:`moth.study.records` — the manifest, the flight files' places, the one check of a file;
- :mod:`moth.study.sweep` — fly or resume a design, one result file per flight;
- :mod:`moth.study.stats` — per-flight table, Kruskal–Wallis, Dunn, letters, ``open_study``;
- :mod:`moth.study.report` — ``report.md``: the statistics and the paper's claims beside ours;
- :mod:`moth.study.figures` — Fig. 3 and the Fig. A2/A3 time series of the report;
- :mod:`moth.study.paper2`, :mod:`moth.study.paper2_figure`,
  :mod:`moth.study.paper2_validation` — the authors' Paper II results and the comparison.

Every name has one home: import it from its module.
"""
