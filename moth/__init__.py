"""moth: the two-body hawkmoth flight model, derived, simulated and analysed.

The runtime package. It uses only the numeric code emitted by ``derive/`` into
``generated/`` (installed as :mod:`moth.generated`) and never imports SymPy.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
