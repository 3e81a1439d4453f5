"""Digital twin: synthetic subjects walking, rendered into every sensor with ground truth.

No stage imports this package; tests, benchmarks and the demo do.
"""

from gaitscope.sim.walker import walk

__all__ = ["walk"]
