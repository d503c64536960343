"""The flyable vehicle of ``--build`` / ``--design`` for ``fly`` and ``sitl``.

The notation itself is parsed in one place, :mod:`copterlab.design.builds`.
"""

from pathlib import Path


def flight_vehicle(build: str | None, design: Path | None, by: str | None,
                   rotors: int | None, catalog_path: Path | None):
    """(Vehicle, one-line description) of the build, or None when neither ``--build`` nor
    ``--design`` is given (the command flies the thesis vehicle)."""
    from copterlab.design.builds import resolve_build

    picked = resolve_build(build, design, by, rotors)
    if picked is None:
        return None
    from copterlab.catalog import load_catalog
    from copterlab.mission.vehicle_from_build import vehicle_from_build

    ids, note = picked
    bv = vehicle_from_build(load_catalog(catalog_path), ids["battery"], ids["esc"],
                            ids["motor"], ids["propeller"], ids["rotors"])
    return bv.vehicle, f"build {bv.label} ({note}): m = {bv.vehicle.mass_kg:.3f} kg"
