"""The ``copterlab`` command line. Thin: each command lives in its own module of this
package, parses options, calls the library and prints; heavy imports (numba, pandas,
matplotlib) happen inside the command functions so that start-up stays fast.

``copterlab.cli.app`` is the whole command line (every command module imported on first
access); the entry point :func:`main` imports only the module of the command it runs
(all of them for ``--help`` and anything it does not recognise), so that ``copterlab
design`` does not load the other twelve command modules and what they import.
"""

import atexit
import importlib
import os
import sys

from copterlab.cli._app import (  # noqa: F401 - the exit codes and one_line, re-exported
    EXIT_BAD_INPUT,
    EXIT_INCOMPLETE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    one_line,
)

COMMAND_MODULES = {
    "bench": "bench",
    "calibrate": "calibrate",
    "catalog": "catalog",
    "design": "design",
    "evaluate": "evaluate",
    "export-params": "export_params",
    "fly": "fly",
    "montecarlo": "fly",
    "frame": "frame",
    "imu": "imu",
    "mission": "mission",
    "serve": "serve",
    "sitl": "sitl",
    "validate": "validate",
}
"""Each command, in the order ``--help`` lists them, and the module that registers it."""


def load_commands(names=None):
    """Import the modules of the commands ``names`` (default: every command), which
    register themselves on the app, and return the app (commands in
    :data:`COMMAND_MODULES` order, whatever order their modules were imported in)."""
    from copterlab.cli import _app

    for module in dict.fromkeys(COMMAND_MODULES[n] for n in (names or COMMAND_MODULES)):
        importlib.import_module(f"copterlab.cli.{module}")
    order = {name: k for k, name in enumerate(COMMAND_MODULES)}
    _app.app.registered_commands.sort(
        key=lambda c: order.get(c.name or c.callback.__name__.replace("_", "-"), len(order)))
    return _app.app


def __getattr__(name: str):
    if name == "app":  # the whole command line: every command registered
        return load_commands()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main() -> None:
    """Entry point of the ``copterlab`` script.

    When the command has finished (every file it writes is written and closed by then:
    ``copterlab.io`` renames complete files into place), the process exits without the
    interpreter's teardown of its modules: after a numba kernel has run, that teardown
    (LLVM's engines and modules, pandas, matplotlib) takes 0.2-0.3 s, an eighth of the 2 s
    start-up budget of ``copterlab design`` (ARCHITECTURE.md). ``atexit`` handlers still
    run and the standard streams are flushed first; an exception other than the exit
    itself takes the normal path (its traceback, then the usual teardown).

    Stray numpy ``RuntimeWarning`` lines (overflow, invalid value) never reach the user's
    stderr unless Python's ``-W`` asks for them: results are checked for NaN and infinity
    where they are made, and the tests (catalog fuzz, hostile arguments) run with such
    warnings turned into errors, so a warning is a defect found there, not a message.
    """
    if not sys.warnoptions:  # no -W given: numpy's RuntimeWarnings stay off stderr
        import warnings

        warnings.simplefilter("ignore", RuntimeWarning)
    command = sys.argv[1] if len(sys.argv) > 1 else None
    app = load_commands([command] if command in COMMAND_MODULES else None)
    try:
        app(prog_name="copterlab")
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
