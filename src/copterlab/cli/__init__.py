"""The ``copterlab`` command line. Thin: each command lives in its own module of this
package, parses options, calls the library and prints; heavy imports (numba, pandas,
matplotlib) happen inside the command functions so that start-up stays fast.
"""

import atexit
import os
import sys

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
    """Entry point of the ``copterlab`` script.

    When the command has finished (every file it writes is written and closed by then:
    ``copterlab.io`` renames complete files into place), the process exits without the
    interpreter's teardown of its modules: after a numba kernel has run, that teardown
    (LLVM's engines and modules, pandas, matplotlib) takes 0.2-0.3 s, an eighth of the 2 s
    start-up budget of ``copterlab design`` (ARCHITECTURE.md). ``atexit`` handlers still
    run and the standard streams are flushed first; an exception other than the exit
    itself takes the normal path (its traceback, then the usual teardown).
    """
    try:
        app()
        code = 0
    except SystemExit as exit_:
        code = exit_.code
    if code is None:
        code = 0
    elif not isinstance(code, int):
        print(code, file=sys.stderr)
        code = 1
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
