"""Measured propulsion data: UIUC static propeller tests, thrust-stand sweeps, and the fits
that calibrate copterlab's models against them (issue 7, ``docs/measured-data.md``).

Nothing here bundles measured data: every reader takes a path the user gives.

Modules
-------
uiuc
    Reader of UIUC-shaped static propeller tables (C_T, C_P against rpm).
measured_propeller
    :class:`MeasuredPropeller` (C_T(ω), C_M(ω) interpolated in speed) and
    :func:`propeller_coefficients`, the one place that chooses between the thesis formula,
    the UIUC refit and measured data.
propeller_fit
    Error of the thesis formula against UIUC data, and the refit of its constants.
thrust_stand
    Readers of thrust-stand sweeps (RCbenchmark whitespace text, CSV with named columns).
operating
    Steady operating point at an ESC voltage or a speed with any propeller model, the
    ESC throttle map, the motor's effective constants.
motor_fit
    Calibration of motor, propeller and ESC throttle map from one sweep.
catalog_rows
    Catalog rows of a calibration and the side files of a catalog folder
    (``measured_propellers.csv``, ``throttle_maps.csv``).
"""

from copterlab.errors import CopterlabError


class MeasuredDataError(CopterlabError):
    """A measured-data file is malformed or cannot support a fit. The message names the
    file and, where there is one, the line and the column."""
