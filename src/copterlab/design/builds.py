"""How a command names a build (n rotors and one battery, ESC, motor and propeller).

One parser for every command that takes a build (``evaluate``, ``bench``, ``mission``,
``fly``): ``--build`` accepts the notation design's tables print, ``"32,6,3,19"`` (battery,
ESC, motor, propeller, the order of the header "set (b,e,m,p)") with the rotor count from
``--rotors``, and the key=value form ``"rotors=4,battery=32,esc=6,motor=3,propeller=19"``.
``--design FILE`` takes the build that a ``copterlab design --json`` file chose
(:func:`build_from_design`).

Nothing here prints; bad input raises :class:`~copterlab.errors.CopterlabError` with one
line that names the option and the part at fault.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from copterlab.errors import CopterlabError

BUILD_KEYS = ("rotors", "battery", "esc", "motor", "propeller")
"""The keys of the key=value form; the positional form lists the last four in this order."""

COMPONENT_KEYS = BUILD_KEYS[1:]

DEFAULT_ROTORS = 4

BUILD_HELP = ("The build: its battery, ESC, motor and propeller ids as design's tables "
              "print them (e.g. 32,1,37,20, with --rotors), or key=value pairs (e.g. "
              "'rotors=4, battery=32, esc=1, motor=37, propeller=20').")

_ID = re.compile(r"^[0-9]+$", re.ASCII)


def parse_id(text: str, what: str) -> int:
    """An id or a rotor count as written on the command line: ASCII digits only.

    The one place where a build's numbers are read (``--build`` and the design JSON):
    ASCII digits, then the id range of :func:`copterlab.numbers.check_id` (1 to 2^53).

    Raises
    ------
    CopterlabError
        ``"{what} must be an integer, got '3.5'"``, or out of range.
    """
    from copterlab.numbers import check_id

    s = str(text).strip()
    if not _ID.match(s):
        raise CopterlabError(f"{what} must be an integer, got {s!r}")
    return check_id(s, what)


def parse_build(text: str, rotors: int | None = None) -> dict:
    """Parse ``--build`` into ``{"rotors", "battery", "esc", "motor", "propeller"}`` ints.

    Parameters
    ----------
    text : str
        ``"32,1,37,20"`` (battery, ESC, motor, propeller) or ``"rotors=4,battery=32,esc=1,
        motor=37,propeller=20"`` (any order, ``rotors`` optional). The two forms do not mix.
    rotors : int, optional
        The command's ``--rotors``; default 4. A ``rotors=`` key that disagrees with it is
        an error.

    Raises
    ------
    CopterlabError
        Naming the bad part: a wrong count of ids, an unknown or repeated key, a missing
        component, a number that is not an integer.
    """
    parts = [p.strip() for p in str(text).split(",")]
    if parts and not parts[-1]:
        parts.pop()  # a trailing comma
    if not parts or any(not p for p in parts):
        raise CopterlabError(f"--build: empty part in {text!r} (expected e.g. "
                             f"'32,1,37,20' or 'battery=32,esc=1,motor=37,propeller=20')")
    keyed = ["=" in p for p in parts]
    out: dict = {}
    if not any(keyed):
        if len(parts) != len(COMPONENT_KEYS):
            raise CopterlabError(f"--build: expected 4 ids battery,ESC,motor,propeller, got "
                                 f"{len(parts)} in {text!r}")
        for key, part in zip(COMPONENT_KEYS, parts, strict=True):
            out[key] = parse_id(part, f"--build: the {key} id")
    elif not all(keyed):
        bare = parts[keyed.index(False)]
        raise CopterlabError(f"--build: expected key=value, got {bare!r} (write all four ids "
                             f"as '32,1,37,20' or every part as key=value; keys: "
                             f"{', '.join(BUILD_KEYS)})")
    else:
        for part in parts:
            k, v = (s.strip() for s in part.split("=", 1))
            if k not in BUILD_KEYS:
                raise CopterlabError(f"--build: unknown key {k!r} (keys: "
                                     f"{', '.join(BUILD_KEYS)})")
            if k in out:
                raise CopterlabError(f"--build: {k} is given twice in {text!r}")
            out[k] = parse_id(v, f"--build: {k}")
        missing = [k for k in COMPONENT_KEYS if k not in out]
        if missing:
            raise CopterlabError(f"--build: missing {', '.join(missing)}")
    if "rotors" in out and rotors is not None and out["rotors"] != rotors:
        raise CopterlabError(f"--build says rotors={out['rotors']} but --rotors is {rotors}")
    out.setdefault("rotors", DEFAULT_ROTORS if rotors is None else rotors)
    return {k: out[k] for k in BUILD_KEYS}


def build_label(ids: dict) -> str:
    """``"n = 4, set 32,6,3,19 (b,e,m,p)"``."""
    return (f"n = {ids['rotors']}, set {ids['battery']},{ids['esc']},{ids['motor']},"
            f"{ids['propeller']} (b,e,m,p)")


def build_from_design(path: Path | str, by: str = "best_criterion",
                      rotors: int | None = None) -> tuple[dict, str]:
    """The build that a ``copterlab design --json`` file chose.

    Parameters
    ----------
    path : Path or str
        The design JSON.
    by : str
        The objective whose pick is taken (``best_criterion``: best by P; or e.g.
        ``max_distance``, ``min_cost``).
    rotors : int, optional
        The rotor count; default 4 when the file has it, else its only rotor count.

    Returns
    -------
    ids : dict
        As :func:`parse_build` returns.
    note : str
        How the build was chosen, for the command's output, e.g. ``"best by P of n = 4 in
        d.json (requirements: cost_usd<=100)"``.

    Raises
    ------
    CopterlabError
        Unreadable or foreign file, a rotor count or objective the file lacks (listing
        what it has), no admissible set for that objective.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CopterlabError(f"--design {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CopterlabError(f"--design {path}: cannot read it ({exc})") from None
    except json.JSONDecodeError as exc:
        raise CopterlabError(f"--design {path}: not JSON (line {exc.lineno}, column "
                             f"{exc.colno}: {exc.msg})") from None
    per_n = doc.get("rotors") if isinstance(doc, dict) else None
    if not isinstance(per_n, dict) or not per_n:
        raise CopterlabError(f"--design {path}: not a 'copterlab design --json' file (no "
                             f"'rotors' results)")
    have = sorted(per_n, key=lambda k: (len(k), k))
    if rotors is None:
        key = str(DEFAULT_ROTORS) if str(DEFAULT_ROTORS) in per_n else have[0]
        if len(have) > 1 and key != str(DEFAULT_ROTORS):
            raise CopterlabError(f"--design {path} has rotor counts {', '.join(have)}: "
                                 f"choose one with --rotors")
    else:
        key = str(rotors)
        if key not in per_n:
            raise CopterlabError(f"--design {path} has no results for {rotors} rotors (it "
                                 f"has {', '.join(have)})")
    best = per_n[key].get("best") if isinstance(per_n[key], dict) else None
    if not isinstance(best, dict):
        raise CopterlabError(f"--design {path}: rotors {key} has no 'best' picks")
    if by not in best:
        raise CopterlabError(f"--design {path}: unknown objective {by!r} for --by (the file "
                             f"has {', '.join(best)})")
    pick = best[by]
    label = "best by P" if by == "best_criterion" else f"the pick for {by}"
    if pick is None:
        raise CopterlabError(f"--design {path}: no set of n = {key} meets the requirements, "
                             f"so there is no {label}")
    s = pick.get("set") if isinstance(pick, dict) else None
    if not isinstance(s, dict):
        raise CopterlabError(f"--design {path}: the {label} of n = {key} has no 'set'")
    ids = {}
    for k in BUILD_KEYS:
        if k not in s:
            raise CopterlabError(f"--design {path}: the {label} of n = {key} has no {k!r}")
        ids[k] = parse_id(s[k], f"--design {path}: {k}")
    note = f"{label} of n = {key} in {path}"
    reqs = doc.get("requirements") or []
    note += f" (requirements: {', '.join(map(str, reqs))})" if reqs else " (no requirements)"
    if len(have) > 1:
        others = [h for h in have if h != key]
        note += f"; the file also has n = {', '.join(others)} (--rotors)"
    if doc.get("complete") is False:
        note += "; from an interrupted search"
    return ids, note


def resolve_build(build: str | None, design: Path | None, by: str | None,
                  rotors: int | None) -> tuple[dict, str] | None:
    """``--build`` / ``--design`` / ``--by`` / ``--rotors`` of a command → (ids, note).

    None when neither ``--build`` nor ``--design`` is given (the command's own default).
    ``--build`` and ``--design`` together, or ``--by`` without ``--design``, are errors.
    """
    if build is not None and design is not None:
        raise CopterlabError("give either --build or --design, not both")
    if by is not None and design is None:
        raise CopterlabError("--by picks an objective of a --design file: give --design")
    if design is not None:
        return build_from_design(design, by or "best_criterion", rotors)
    if build is not None:
        return parse_build(build, rotors), "as given"
    return None


def best_build(catalog, rotors: int, options=None, progress=None) -> tuple[dict, str]:
    """The best set by the criterion P of a new search of ``catalog`` for ``rotors``, with
    the default weights and no requirements (what ``copterlab mission`` flies when no build
    is named).

    Parameters
    ----------
    catalog : Catalog
    rotors : int
        The rotor count n.
    options : DesignOptions, optional
        The design options of the search (default: ``DesignOptions()``).
    progress : callable(done, total) or None
        Called by the search after each chunk.

    Returns
    -------
    ids : dict
        As :func:`parse_build` returns.
    note : str
        How the build was chosen, for the command's output.

    Raises
    ------
    CopterlabError
        No feasible set, or no set with a known price when P needs one.
    """
    from copterlab.design.options import SearchExecution
    from copterlab.design.search import search

    result = search(catalog, rotors=(rotors,), options=options,
                    execution=SearchExecution(progress=progress))
    r = result.rotors[rotors]
    best = r.best.get("best_criterion")
    if best is None:
        if r.unknown_cost_sets:
            raise CopterlabError(
                f"no set with {rotors} rotors has a criterion P: its cost term needs prices, "
                f"and {r.unknown_cost_sets:,} of the {r.admissible_sets:,} feasible sets have "
                f"a part of unknown price; give --build rotors=...,battery=...,esc=...,"
                f"motor=...,propeller=...")
        raise CopterlabError(f"the search found no feasible set with {rotors} rotors")
    ids = {"rotors": rotors, "battery": best.battery, "esc": best.esc, "motor": best.motor,
           "propeller": best.propeller}
    return ids, (f"best by the criterion P (P = {best.criterion:.4f}) of a new search of the "
                 f"catalog for n = {rotors} with the default weights and no requirements; "
                 f"to fly what 'copterlab design' chose, give --design FILE.json")
