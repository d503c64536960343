"""copterlab: from a parts catalog to a simulated delivery flight.

Layers (see README.md): ``physics`` (pure vectorised models) is imported by ``catalog``,
``design`` and ``flight``; ``onboard`` uses flight's interfaces; ``sitl`` and ``mission``
join the halves; ``report`` and ``cli`` sit on top. Nothing below ``cli`` prints or exits.
"""

from copterlab import _numba_cache

__version__ = "0.1.0"

_numba_cache.configure()
