"""The paper's simulation study: the sweep, its statistics, the report and its figures.

- :mod:`moth.study.sweep` — every group × run, one result file per flight, resumable;
- :mod:`moth.study.stats` — per-flight summaries, Kruskal–Wallis, Dunn, letters
  (its public names are re-exported here: ``moth.study.flight_table``, ...);
- :mod:`moth.study.report` — ``report.md``: the statistics and the paper's claims beside ours;
- :mod:`moth.study.figures` — Fig. 3 and the Fig. A2/A3 time series of the report.

Imports go one way: report → figures, stats, sweep → :mod:`moth.flight`.
"""

from moth.study.stats import *  # the statistics are the package's API
from moth.study.stats import __all__  # noqa: F401
