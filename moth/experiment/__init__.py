"""The paper's experimental analyses.

- :mod:`moth.experiment.tracks` — DeepLabCut tracks → :class:`~moth.experiment.tracks.Track`;
- :mod:`moth.experiment.path_metrics` — RMS velocity and acceleration, tortuosity,
  box dimension, spectrum of a track;
- :mod:`moth.experiment.compare` — a folder or manifest of tracks → a metrics table,
  the two-group Wilcoxon rank-sum tests and the figures;
- :mod:`moth.experiment.stiffness` — κ and η from lever recordings, per trial and specimen;
- :mod:`moth.experiment.incidence` — the flight incidence χ² test;
- :mod:`moth.experiment.blinding` — blinded scoring of videos.
"""
