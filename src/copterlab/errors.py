"""Exceptions of copterlab. The command line turns any :class:`CopterlabError` into a
one-line message and exit code 2; everything else is a bug."""


class CopterlabError(Exception):
    """Base class of the errors a user can cause (bad input, impossible request)."""


class CatalogError(CopterlabError):
    """A component table is malformed. The message names the file, the row (component id
    where there is one) and the column."""


class InfeasibleError(CopterlabError):
    """A requested computation has no physical solution (e.g. a build that cannot hover)."""
