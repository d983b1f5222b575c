"""The flight engine: batched stiff rollouts of the generated equations of motion.

- :mod:`moth.engine.integrate` — batched rollouts of many constant controls from one state
  (the accurate, error-controlled setting and the fixed-step tiers);
- :mod:`moth.engine.rosenbrock` — the lane-blocked ROS34PW2 core those rollouts run on;
- :mod:`moth.engine.sincos` — a branch-free sin/cos that vectorises;
- :mod:`moth.engine.jit` — numba settings and the cache folder per generated-code version;
- :mod:`moth.engine.reference` — Radau reference rollouts for accuracy checks.

Imports go one way: ``integrate`` → ``rosenbrock`` → ``sincos``, ``jit`` → :mod:`moth.generated`.
"""
