"""Short flights for the tests: ``flown(params, duration, seed, **controller)``."""

from moth.configuration import configuration
from moth.controller.tracker import fly


def flown(p=None, duration=0.02, seed=0, box=None, screen_steps="default", mid_steps="default",
          weights=None, progress=False, **fields):
    """``fly(configuration(params=p, box=box, **fields), duration, seed)``; tiers of None → 0."""
    kw = dict(fields)
    for name, value in (("screen_steps", screen_steps), ("mid_steps", mid_steps)):
        if value != "default":
            kw[name] = 0 if value is None else value
    if weights is not None:
        kw["weights"] = tuple(sorted(weights.items())) if isinstance(weights, dict) else weights
    return fly(configuration(params=p, box=box, **kw), duration=duration, seed=seed,
               progress=progress)


def swept(out, runs=1, groups=None, duration=0.02, seed=0, workers=1, dask=None, progress=False,
          log=None, box=None, samples=None, screen_steps=None, mid_steps=None, config=None,
          command=None):
    """``run_sweep`` of the paper's design (``groups`` of ``config``) with small settings."""
    from moth.study.design import paper_design
    from moth.study.sweep import run_sweep

    fields = {k: v for k, v in (("samples", samples), ("screen_steps", screen_steps),
                                ("mid_steps", mid_steps)) if v is not None}
    base = configuration(config, box=box, **fields)
    d = paper_design(base, runs=runs, duration=duration, seed=seed, groups=groups)
    return run_sweep(out, d, workers=workers, dask=dask, progress=progress, log=log,
                     command=command)
