"""Writing output files atomically: one implementation for text, JSON, figures and tables.

Every output of copterlab (JSON results, CSV catalogs, PNG plots) is written to a temporary
file in the target's folder and then renamed over the target with :func:`os.replace`, so a
reader never sees a half-written file and an interrupted run leaves the old file intact.
An existing FIFO or character device (``--json /dev/stdout``, a named pipe) is written in
place, never replaced; a block device or socket is refused. Temporary files are named
``.NAME.PID.XXXX.tmp``; the next write of ``NAME`` removes those a killed run left.
A path that cannot be written (its folder is a file, no permission, disk full) raises a
:class:`~copterlab.errors.CopterlabError` ``"cannot write PATH: reason"``, which the command
line shows as a one-line message. :func:`check_writable` makes the same check up front, so a
command can refuse a bad output path before it starts long work.
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from copterlab.errors import CopterlabError

__all__ = ["check_writable", "save_figure", "write_file", "write_json", "write_text"]


def _reason(error: BaseException) -> str:
    if isinstance(error, (FileExistsError, NotADirectoryError)) and error.filename:
        blocker = _file_in_the_way(Path(error.filename))
        if blocker is not None:
            return f"{blocker} is a file, not a folder"
    if isinstance(error, OSError) and error.strerror:
        where = f" ({error.filename})" if error.filename else ""
        return f"{error.strerror}{where}"
    return str(error) or type(error).__name__


def _file_in_the_way(path: Path) -> Path | None:
    """The first existing non-folder among ``path`` and its parents (None if none)."""
    for candidate in (path, *path.parents):
        if candidate.exists():
            return None if candidate.is_dir() else candidate
    return None


def _folder(target: Path) -> None:
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        is_folder = target.is_dir()  # may raise too (a name over 255 bytes)
    except (OSError, ValueError) as e:
        raise CopterlabError(f"cannot write {target}: {_reason(e)}") from None
    if is_folder:
        raise CopterlabError(f"cannot write {target}: it is a folder")


def write_file(path, write: Callable[[Path], None]) -> Path:
    """Write a file atomically with ``write(temporary_path)``, then rename it to ``path``.

    Parameters
    ----------
    path : str or Path
        Target file; missing parent folders are created.
    write : callable
        Writes the whole content to the path it is given (e.g. a pandas ``to_csv``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    CopterlabError
        ``"cannot write PATH: reason"`` for any OSError or ValueError while writing; the
        temporary file is removed and an existing target is left unchanged.
    """
    target = Path(path)
    _folder(target)
    if _special(target):
        try:
            write(target)  # a FIFO or character device: written, never replaced
        except (OSError, ValueError) as e:
            raise CopterlabError(f"cannot write {target}: {_reason(e)}") from None
        return target
    _clean_stale(target)
    tmp: Path | None = None
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=_tmp_prefix(target), suffix=".tmp",
                                        dir=target.parent)
        os.close(fd)
        tmp = Path(tmp_name)
        write(tmp)
        os.chmod(tmp, _new_file_mode())  # mkstemp makes 0600; give the usual umask mode
        os.replace(tmp, target)
        tmp = None
    except (OSError, ValueError) as e:
        raise CopterlabError(f"cannot write {target}: {_reason(e)}") from None
    finally:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
    return target


_STARTED = time.time()
"""When this process imported copterlab.io [s since the epoch]: a temporary file older than
that and not owned by a live process is a leftover of a killed run."""


def _tmp_prefix(target: Path) -> str:
    """``.NAME.PID.``: the temporary file of ``target`` names the process writing it."""
    return f".{target.name}.{os.getpid()}."


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return pid > 0  # exists (another user's) / not a pid at all
    return True


def _clean_stale(target: Path) -> None:
    """Remove ``.NAME.*.tmp`` left beside ``target`` by a killed run (SIGKILL skips the
    cleanup of :func:`write_file`): those whose writer's pid is not alive, and those without
    a pid (older releases) that are older than this process. Never raises."""
    prefix, folder = f".{target.name}.", target.parent
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        name = entry.name
        if not (name.startswith(prefix) and name.endswith(".tmp")):
            continue
        middle = name[len(prefix):-len(".tmp")]
        pid_text, dot, _ = middle.partition(".")
        try:
            if dot and pid_text.isdigit() and pid_text.isascii():
                stale = not _pid_alive(int(pid_text))
            else:
                stale = entry.stat(follow_symlinks=False).st_mtime < _STARTED
            if stale and entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
        except OSError:
            continue


def _special(target: Path) -> bool:
    """Whether ``target`` exists and is a FIFO or character device (``/dev/stdout``,
    ``/dev/null``, a named pipe): written in place, never replaced by a regular file. A
    block device or socket is refused."""
    try:
        mode = target.stat().st_mode
    except (OSError, ValueError):
        return False
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return False
    if stat.S_ISFIFO(mode) or stat.S_ISCHR(mode):
        return True
    raise CopterlabError(f"cannot write {target}: not a regular file, FIFO or character "
                         "device")


def _new_file_mode() -> int:
    """Permission bits of a newly created file under the process umask (0o666 & ~umask)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8, line endings as given) to ``path`` atomically.

    Raises :class:`CopterlabError` when the path cannot be written (see
    :func:`write_file`)."""
    def write(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)

    return write_file(path, write)


def write_json(path, data, indent: int = 2, default=None) -> Path:
    """Write ``data`` as JSON (one trailing newline) to ``path`` atomically.

    NaN and infinities are refused (``allow_nan=False``: they are not JSON and copterlab
    results never hold them); that and an unwritable path raise :class:`CopterlabError`.
    ``default`` converts objects JSON does not know (as in :func:`json.dumps`).
    """
    try:
        text = json.dumps(data, indent=indent, allow_nan=False, default=default) + "\n"
    except ValueError as e:
        raise CopterlabError(f"cannot write {path}: {e}") from None
    return write_text(path, text)


def save_figure(fig, path, tight: bool = False, dpi: float | None = None) -> Path:
    """Save a matplotlib figure as PNG to ``path`` atomically and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        Target ``.png`` file; missing folders are created.
    tight : bool
        Apply ``fig.tight_layout()`` first.
    dpi : float, optional
        Resolution [dots per inch]; None: matplotlib's ``savefig.dpi`` setting.
    """
    import matplotlib.pyplot as plt

    try:
        if tight:
            fig.tight_layout()
        kwargs = {} if dpi is None else {"dpi": dpi}
        return write_file(path, lambda tmp: fig.savefig(tmp, format="png", **kwargs))
    finally:
        plt.close(fig)


def check_writable(path, folder: bool = False) -> Path:
    """Check, before long work, that ``path`` can be written; create missing folders.

    Parameters
    ----------
    path : str or Path
        A file to be written (``folder=False``) or a folder to write files into.
    folder : bool
        Whether ``path`` is a folder.

    Raises
    ------
    CopterlabError
        ``"cannot write PATH: reason"`` when the folder cannot be created or written to, or
        when a file target is an existing folder.
    """
    target = Path(path)
    if not folder and _special(target):
        if not os.access(target, os.W_OK):
            raise CopterlabError(f"cannot write {target}: Permission denied")
        return target
    where = target if folder else target.parent
    try:
        where.mkdir(parents=True, exist_ok=True)
        if not where.is_dir():
            raise NotADirectoryError(20, "Not a directory", str(where))
        fd, tmp = tempfile.mkstemp(prefix=".copterlab-check.", dir=where)
        os.close(fd)
        os.unlink(tmp)
        is_folder = not folder and target.is_dir()  # may raise (a name over 255 bytes)
    except (OSError, ValueError) as e:
        raise CopterlabError(f"cannot write {target}: {_reason(e)}") from None
    if is_folder:
        raise CopterlabError(f"cannot write {target}: it is a folder")
    return target
