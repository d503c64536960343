"""Help text that fits an 80-column terminal.

Typer's help table cannot break a word, so one long word (``<formula|refit|measured|auto>``,
``rotors=4,battery=32,...``) squeezes every other column until option names are cut.
Choices are therefore listed with spaces, and help texts avoid long unbroken words.
"""


def choices(enum) -> str:
    """``<formula | refit | measured | auto>``: an Enum option's metavar that can wrap."""
    return "<" + " | ".join(str(e.value) for e in enum) + ">"


def _stderr_is_terminal() -> bool:
    import sys

    return sys.stderr.isatty()


def compile_notice(command: str) -> None:
    """Print "compiling kernels (once, ~N s)" on stderr when ``command``'s numba kernels
    are not in the cache yet (:func:`copterlab._numba_cache.compile_notice`), for a person
    at a terminal only: a script's stderr keeps its one-line errors."""
    import typer

    from copterlab._numba_cache import compile_notice as notice

    if not _stderr_is_terminal():
        return
    text = notice(command)
    if text is not None:
        typer.echo(text, err=True)
