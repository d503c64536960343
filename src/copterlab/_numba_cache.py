"""Where numba keeps copterlab's compiled kernels.

numba's ``cache=True`` keys a cached kernel on the source file of the function itself,
not on the files of the functions it inlines: after an edit of ``copterlab.physics`` a
search or flight kernel would silently run the old physics. copterlab therefore points
numba at a cache folder named after a fingerprint of every source file of the package
(path, size and modification time): any change to the package gives a fresh cache, and
the folders of older fingerprints of the same installation are removed (each
installation, i.e. each package folder, has its own set).

Set ``NUMBA_CACHE_DIR`` yourself to take over (copterlab then leaves it alone).
"""

import hashlib
import os
import shutil
import sys
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def source_fingerprint() -> str:
    """A short digest of the package's Python sources (path, size, mtime)."""
    digest = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*.py")):
        stat = path.stat()
        digest.update(f"{path.relative_to(_PACKAGE)}:{stat.st_size}:{stat.st_mtime_ns};".encode())
    return digest.hexdigest()[:16]


def configure() -> None:
    """Set ``NUMBA_CACHE_DIR`` to this source tree's cache folder, unless the user set it.

    Called once from ``copterlab/__init__.py`` before any kernel module imports numba. A
    folder that cannot be created leaves numba's own default in place.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "copterlab" / "numba"
    base = root / hashlib.sha256(str(_PACKAGE).encode()).hexdigest()[:12]
    folder = base / source_fingerprint()
    try:
        if not folder.is_dir():
            if base.is_dir():
                for old in base.iterdir():
                    shutil.rmtree(old, ignore_errors=True)
            folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    numba = sys.modules.get("numba")
    if numba is not None:  # numba imported before copterlab: tell its config too
        numba.config.CACHE_DIR = str(folder)


KERNELS = {
    "design": (("design", "_kernels.search_blocks"),),
    "fly": (("flight", "simulate.run_kernel"),),
    "montecarlo": (("flight", "batch._tiled_kernel"), ("flight", "batch._batch_kernel")),
    "mission": (("mission", "simulate.mission_kernel"),),
    "sitl": (("sitl", "plant.nb_plant_step"), ("sitl", "harness._nb_world_steps")),
}
"""Per command, the (subpackage, ``module.function``) of the kernels whose compilation
takes the time of a first run."""

FIRST_RUN_S = {"design": 30, "fly": 25, "montecarlo": 45, "mission": 15, "sitl": 25}
"""Rough first-run compile times per command [s] (issue 11: montecarlo 45 s, fly 26 s,
sitl 23 s, mission 12 s on a 2-core machine; session 7: design 33 s), for the notice
only."""


def cold_kernels(command: str) -> bool:
    """True when a kernel of ``command`` has no entry in the numba cache yet, so that the
    command will compile first (cheap: a directory listing of the cache folder, no numba
    import). False for an unknown command or when the cache folder is not copterlab's."""
    folder = os.environ.get("NUMBA_CACHE_DIR")
    kernels = KERNELS.get(command)
    if not folder or not kernels:
        return False
    root = Path(folder)
    try:
        for package, name in kernels:
            if not any(any(sub.glob(f"{name}-*.nbi"))
                       for sub in root.glob(f"{package}_*") if sub.is_dir()):
                return True
    except OSError:
        return False
    return False


def compile_notice(command: str) -> str | None:
    """``"compiling kernels (once, ~25 s)"`` when :func:`cold_kernels`, else None."""
    if not cold_kernels(command):
        return None
    return f"compiling kernels (once, ~{FIRST_RUN_S.get(command, 20)} s)"
