"""Options of the commands that read a thrust-stand sweep (``calibrate``, ``validate
bench``): one definition for both."""

from typing import Annotated

import typer

StandAirDensityOption = Annotated[float, typer.Option(
    "--air-density", help="Air density during the test in kg/m³.")]
CommandMinOption = Annotated[float, typer.Option(
    "--command-min", help="ESC command in µs at throttle 0.")]
CommandMaxOption = Annotated[float, typer.Option(
    "--command-max", help="ESC command in µs at throttle 1.")]
