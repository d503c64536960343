"""Software in the loop: the onboard flight controller flown against the flight simulator.

* :mod:`.plant` - thin adapter around :mod:`copterlab.flight.dynamics` (the only module of
  the package that touches its internals), with ground contact and disturbances;
* :mod:`.harness` - the SITL loop: simulated clock, plant at 1 kHz, simulated MPU6050,
  position sensor, ESC outputs and battery, fault injection;
* :mod:`.scenario` - scripted flights (hover, square) and their results.

See docs/sitl.md.
"""
