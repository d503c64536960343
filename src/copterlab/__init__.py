"""copterlab: from a parts catalog to a simulated delivery flight.

Layers (see docs/architecture.md): ``physics`` (pure vectorised models) is imported by
``catalog``, ``design`` and ``flight``; ``onboard`` uses flight's interfaces; ``report``
and ``cli`` sit on top. Nothing below ``cli`` prints or exits.
"""

__version__ = "0.1.0"
