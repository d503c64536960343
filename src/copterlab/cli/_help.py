"""Help text that fits an 80-column terminal.

Typer's help table cannot break a word, so one long word (``<formula|refit|measured|auto>``,
``rotors=4,battery=32,...``) squeezes every other column until option names are cut.
Choices are therefore listed with spaces, and help texts avoid long unbroken words.
"""


def choices(enum) -> str:
    """``<formula | refit | measured | auto>``: an Enum option's metavar that can wrap."""
    return "<" + " | ".join(str(e.value) for e in enum) + ">"
