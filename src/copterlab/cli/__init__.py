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

# Each command module registers itself on ``app`` when imported (one line per module).
from copterlab.cli import catalog as _catalog  # noqa: E402,F401  # COMMANDS
from copterlab.cli import fly as _fly  # noqa: E402,F401
from copterlab.cli import bench as _bench  # noqa: E402,F401
from copterlab.cli import calibrate as _calibrate  # noqa: E402,F401
from copterlab.cli import validate as _validate  # noqa: E402,F401
from copterlab.cli import evaluate as _evaluate  # noqa: E402,F401
from copterlab.cli import design as _design  # noqa: E402,F401
from copterlab.cli import imu as _imu  # noqa: E402,F401
from copterlab.cli import mission as _mission  # noqa: E402,F401
from copterlab.cli import sitl as _sitl  # noqa: E402,F401

def main() -> None:
    """Entry point of the ``copterlab`` script."""
    app()
