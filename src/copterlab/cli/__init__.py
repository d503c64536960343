"""The ``copterlab`` command line. Thin: each command lives in its own module of this
package, parses options, calls the library and prints; heavy imports (numba, pandas,
matplotlib) happen inside the command functions so that start-up stays fast.
"""

import typer

app = typer.Typer(
    name="copterlab",
    help="Design delivery multicopters: propulsion search, flight simulation, onboard control.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

# Each command module registers itself on ``app`` when imported.
from copterlab.cli import (  # noqa: E402,F401
    bench,
    calibrate,
    catalog,
    design,
    evaluate,
    fly,
    imu,
    mission,
    sitl,
    validate,
)


def main() -> None:
    """Entry point of the ``copterlab`` script."""
    app()
