"""Modal analysis of the two-body moth (paper appendix, eqs. A.34–A.37).

- :mod:`moth.modal.analysis` — operating point, linear model, undamped and
  damped modes, frequency response, sensitivity and the JSON-ready report;
- :mod:`moth.modal.text` — the readable text table of a report;
- :mod:`moth.modal.figures` — mode shapes, pole map and Bode plot;
- :mod:`moth.modal.notebook` — the authors' MultibodyModes.nb redone step by step
  (``moth modes --recipe notebook-2022``) and the walk from this project's recipe to it.

Imports go one way: ``text``, ``figures`` and ``notebook`` use ``analysis``, never the reverse.
"""
