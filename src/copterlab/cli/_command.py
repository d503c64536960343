"""What every command does around its work, in one place: its options, its output paths,
its errors and its exit code.

A command declares its options as a class of annotated fields (Typer's ``Annotated``
style, one field per option, in ``--help`` order) and its body takes one instance of it::

    @options
    class FlyOptions:
        payload_kg: Annotated[float, typer.Option("--payload-kg", help="...")] = 0.0
        json_path: JsonOption = None

    @command(app, FlyOptions, outputs=("plots/", "json_path"))
    def fly(o: FlyOptions) -> int | None:
        ...

:func:`command` registers the body on the Typer app with one keyword parameter per field
(so ``--help`` and the parsing are Typer's own), and around the body:

- checks the output paths named by ``outputs`` (fields; a trailing ``/`` marks a folder)
  in that order before any work (:func:`check_outputs`; None is skipped), so that an
  unwritable ``--json`` is refused before a long search or flight;
- turns a :class:`~copterlab.errors.CopterlabError` into its message as one line on stderr
  and exit code 2 (:data:`~copterlab.cli.EXIT_BAD_INPUT`);
- with ``interrupted=TEXT``, turns Ctrl-C into TEXT on stderr and exit code 130;
- exits with the code the body returns: None or 0 done, 1
  (:data:`~copterlab.cli.EXIT_INCOMPLETE`) ran but did not reach its goal, 130
  interrupted.

The command functions therefore hold no ``try``/``except``, no exit code and no path
check of their own, and no function takes more than one parameter per option group.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import EXIT_BAD_INPUT, EXIT_INTERRUPTED

JsonOption = Annotated[Path | None, typer.Option(
    "--json", help="Write the result as JSON to this file.")]
"""``--json FILE``, the option of every command that writes its result as JSON."""


def options(cls):
    """Make a class of annotated option fields a frozen, keyword-only dataclass (the
    options of one command, see the module docstring)."""
    return dataclasses.dataclass(frozen=True, kw_only=True)(cls)


def message_line(error: BaseException) -> str:
    """An error's message as one line: inner line breaks become spaces, nothing else
    changes (a path with two spaces in it is shown as it is)."""
    return " ".join(str(error).splitlines())


def check_outputs(*paths: tuple[Path | None, bool]) -> None:
    """Refuse, before long work, an output file or folder that cannot be written.

    Each argument is ``(path, is_folder)``, checked in order; a None path (an output not
    asked for) is skipped. Raises :class:`~copterlab.errors.CopterlabError` ``"cannot
    write PATH: reason"`` (:func:`copterlab.io.check_writable`)."""
    from copterlab.io import check_writable

    for path, folder in paths:
        if path is not None:
            check_writable(path, folder=folder)


def command(group: typer.Typer, options_class: type, *, name: str | None = None,
            outputs: tuple[str, ...] = (), interrupted: str | None = None,
            **typer_kwargs) -> Callable:
    """Register ``body(options) -> int | None`` as a command of ``group``.

    Parameters
    ----------
    group : typer.Typer
        The app (or a sub-app such as ``validate``).
    options_class : type
        A class made by :func:`options`; its fields become the command's options.
    name : str, optional
        The command's name (default: the body's name, ``_`` as ``-``).
    outputs : tuple of str
        Fields holding output files, or folders when written ``"name/"``, to check in this
        order before the body runs.
    interrupted : str, optional
        Message for Ctrl-C (exit 130); without it Ctrl-C takes the app's own path.
    **typer_kwargs
        Passed to :meth:`typer.Typer.command`.
    """
    hints = typing.get_type_hints(options_class, include_extras=True)
    parameters = [
        inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, annotation=hints[f.name],
                          default=(inspect.Parameter.empty
                                   if f.default is dataclasses.MISSING else f.default))
        for f in dataclasses.fields(options_class)]
    checked = [(n.rstrip("/"), n.endswith("/")) for n in outputs]
    unknown = [n for n, _ in checked if n not in hints]
    if unknown:
        raise TypeError(f"{options_class.__name__} has no field {', '.join(unknown)}")

    def register(body: Callable) -> Callable:
        @functools.wraps(body)
        def callback(**values):
            from copterlab.errors import CopterlabError

            opts = options_class(**values)
            try:
                check_outputs(*((getattr(opts, n), folder) for n, folder in checked))
                code = body(opts)
            except CopterlabError as error:
                typer.echo(message_line(error), err=True)
                raise typer.Exit(EXIT_BAD_INPUT) from None
            except KeyboardInterrupt:
                if interrupted is None:
                    raise
                typer.echo(interrupted, err=True)
                raise typer.Exit(EXIT_INTERRUPTED) from None
            if code:
                raise typer.Exit(code)

        del callback.__wrapped__  # Typer reads the signature below, not the body's
        callback.__signature__ = inspect.Signature(parameters)
        callback.__annotations__ = {p.name: p.annotation for p in parameters}
        group.command(name, **typer_kwargs)(callback)
        return body

    return register


def comma_floats(text: str, what: str) -> list[float]:
    """``--what 0.5,0.75,1`` as floats (the number grammar of
    :func:`copterlab.numbers.parse_real`); an empty list or a bad number is a one-line
    :class:`~copterlab.errors.CopterlabError` naming ``--what``."""
    from copterlab.errors import CopterlabError
    from copterlab.numbers import NumberError, parse_real

    try:
        values = [parse_real(v) for v in text.split(",") if v.strip()]
    except NumberError:
        raise CopterlabError(f"--{what}: {text!r} is not a comma-separated list of numbers"
                             ) from None
    if not values:
        raise CopterlabError(f"--{what}: no values given")
    return values
