"""The command group of ``copterlab``: exit codes, one-line errors, the Typer app and its root
options. The command modules register themselves on :data:`app` when imported
(:func:`copterlab.cli.load_commands`).
"""

import importlib
import sys

import typer
from typer.core import TyperGroup

# Click's exception classes, from wherever this Typer takes Click (0.29 vendors its own copy)
_click_exceptions = importlib.import_module(typer.BadParameter.__module__)

EXIT_OK, EXIT_INCOMPLETE, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
"""Exit codes (README): 0 done; 1 ran but did not reach its goal (a mission that does not
complete); 2 bad input or usage, with a one-line message on stderr; 130 interrupted."""


def one_line(message: str) -> str:
    """A message as one line (inner line breaks and runs of spaces become one space)."""
    return " ".join(str(message).split())


class WholeSentenceGroup(TyperGroup):
    """A command group whose ``--help`` lists each command with its first sentence whole
    (wrapped to the terminal by Click's formatter) rather than cut at the end of the line."""

    def format_commands(self, ctx, formatter) -> None:
        """The list of commands, each with its first sentence."""
        rows = [(name, command.get_short_help_str(limit=10_000))
                for name in self.list_commands(ctx)
                if (command := self.get_command(ctx, name)) is not None and not command.hidden]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


class _OneLineErrors(WholeSentenceGroup):
    """The command group, with every usage error (Click's and Typer's: unknown option or
    command, missing or bad value) and every :class:`CopterlabError` that reaches it shown
    as one line on stderr with exit code 2, in place of Typer's multi-line box."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True,
             **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        from copterlab.errors import CopterlabError

        try:
            code = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except _click_exceptions.NoArgsIsHelpError as e:  # no arguments: the help, on stdout
            typer.echo(e.format_message())
            sys.exit(e.exit_code)
        except _click_exceptions.ClickException as e:
            message = one_line(e.format_message()).replace("Value error, ", "")
            if not message:  # no arguments: the help was printed
                sys.exit(e.exit_code)
            ctx = getattr(e, "ctx", None)
            where = f"{ctx.command_path}: " if ctx is not None else ""
            hint = f" (see {ctx.command_path} --help)" if ctx is not None else ""
            typer.echo(f"{where}{message}{hint}", err=True)
            sys.exit(EXIT_BAD_INPUT)
        except typer.Abort:
            typer.echo("interrupted", err=True)
            sys.exit(EXIT_INTERRUPTED)
        except CopterlabError as e:
            typer.echo(one_line(e), err=True)
            sys.exit(EXIT_BAD_INPUT)
        sys.exit(code if isinstance(code, int) else EXIT_OK)



app = typer.Typer(
    name="copterlab",
    help="Design delivery multicopters: propulsion search, flight simulation, onboard control.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    cls=_OneLineErrors,
)


def _version(value: bool) -> None:
    if value:
        from copterlab import __version__

        typer.echo(f"copterlab {__version__}")
        raise typer.Exit(EXIT_OK)


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """Design delivery multicopters: propulsion search, flight simulation, onboard control.

    Exit codes: 0 done, 1 ran but did not reach its goal (a mission that does not
    complete), 2 bad input (one line on stderr), 130 interrupted."""
