"""The simulation study: designs, the sweep, its records, statistics, the report and figures.

- :mod:`moth.study.design` — a study as cells (configurations) × runs; seeds by cell name;
- :mod:`moth.study.records` — the manifest, the flight files' places, the one check of a file;
- :mod:`moth.study.sweep` — fly or resume a design, one result file per flight;
- :mod:`moth.study.stats` — per-flight table, Kruskal–Wallis, Dunn, letters, ``open_study``;
- :mod:`moth.study.claims` — the paper's computational claims as data, and their evaluation;
- :mod:`moth.study.report` — ``report.md`` of any design (the paper's claims where it holds the
  eight groups), and studies side by side;
- :mod:`moth.study.figures` — Fig. 3, every metric per cell, the Fig. A2/A3 time series;
- :mod:`moth.study.paper2`, :mod:`moth.study.paper2_figure`,
  :mod:`moth.study.paper2_validation` — the authors' Paper II results and the comparison.

Every name has one home: import it from its module. Imports go one way: report → claims →
stats → records → design; report → figures; sweep → records → :mod:`moth.flight`.
"""
