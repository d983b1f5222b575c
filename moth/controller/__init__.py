"""The paper's sampling receding-horizon controller (Methods, Fig. 2).

- :mod:`moth.controller.boxes` — the control box and its named presets (docs/decisions.md §D7);
- :mod:`moth.controller.goal` — the flower's motion, the goal of eq. 2, and the hover task;
- :mod:`moth.controller.selection` — the certified choice of a re-plan's winner (§D13);
- :mod:`moth.controller.planner` — the planner interface and the random-sampling planner;
- :mod:`moth.controller.tracker` — :func:`~moth.controller.tracker.fly`, the receding-horizon loop.
"""
