"""Build the built-in market catalog (src/copterlab/catalog/data/market/) from the sources.

Usage::

    python scripts/build_market_catalog.py [--sources DIR] [--out DIR] [--check]

``--sources`` is the folder of ../shared/data/market-sources (its README.md describes the
files), ``--out`` the catalog folder written (default: the package's ``market`` folder).
``--check`` writes nothing and exits 1 when the files in ``--out`` differ from what the
sources give (the build is reproducible: same sources, same bytes).

Every upstream row of the four component classes ends up either in a table (possibly with
a fix or an assumed value, both stated in its ``note``) or in ``excluded.csv`` with the
reason; the script prints every exclusion and fix. See SOURCE.md (written with the data)
for where each column comes from and the rules used.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SOURCES = REPO.parent / "shared" / "data" / "market-sources"
DEFAULT_OUT = REPO / "src" / "copterlab" / "catalog" / "data" / "market"

INCH = 0.0254  # m, as copterlab.units.INCH (the script does not import the package units)
MOHM = 1e-3

SWRI = "symbench-athens-client"
CWRU = "cwru-vtol-motordatabase"
TURBEYE = "turbeye"
SOURCE_PRIORITY = (CWRU, SWRI, TURBEYE)
"""Dedup rule: a part listed by several sources is kept once, from the first source of this
order that lists it (the newest manufacturer spec sheet first); the others are excluded as
duplicates, naming the kept row."""

ASSUMED_ESC_RESISTANCE_OHM = 0.01
"""No source gives an ESC resistance; the thesis catalog's placeholder value is used."""

LIPO_FULL_CELL_V = 4.2
LIPO_NOMINAL_CELL_V = 3.7
LIFE_NOMINAL_CELL_V = 3.3

COLUMNS = {
    "propellers": ["id", "diameter_m", "pitch_m", "blades", "mass_kg", "cost_usd", "name",
                   "series", "source", "source_key", "note"],
    "motors": ["id", "kv_rpm_per_v", "max_current_a", "no_load_current_a",
               "no_load_voltage_v", "resistance_ohm", "mass_kg", "cost_usd", "max_speed_rpm",
               "min_cells", "max_cells", "min_propeller_diameter_m",
               "max_propeller_diameter_m", "name", "source", "source_key", "note"],
    "escs": ["id", "max_current_a", "resistance_ohm", "mass_kg", "cost_usd", "max_voltage_v",
             "name", "source", "source_key", "note"],
    "batteries": ["id", "capacity_mah", "resistance_ohm", "voltage_v", "max_discharge_c",
                  "mass_kg", "cost_usd", "cells", "name", "source", "source_key", "note"],
}

UPSTREAM = {
    SWRI: ("github.com/symbench/symbench-athens-client",
           "122b1345dad5350fe8ad18e0dad7b41c8b8f403b",
           "symbench_athens_client/data/all_uav_components.json", "Apache-2.0"),
    CWRU: ("github.com/CWRU-VTOL/MotorDatabase", "5103935f8f28b30034dc2e7ccc691e9491d88f01",
           "scripts/data_acquisition/brand_specific/KDE/motor_specs/*.csv, "
           "scripts/data_acquisition/brand_specific/KDE/temp/gridData.csv", "MIT"),
    TURBEYE: ("github.com/enesbkoca/TurbEye", "517910ede201f73ec1c9462a3c0db8c0ddadbf3a",
              "datasets/motor.json, datasets/propeller.json, datasets/esc.json", "MIT"),
}
LICENSE_NAMES = {SWRI: "LICENSE-symbench-Apache-2.0", CWRU: "LICENSE-cwru-vtol-MIT",
                 TURBEYE: "LICENSE-turbeye-MIT"}


class SourceError(Exception):
    """A source file that cannot be read at all (named with file and entry)."""


@dataclass
class Part:
    """One candidate row: the table columns, where it came from and its notes."""

    table: str
    key: str  # upstream key (model name or file)
    source: str
    values: dict
    notes: list = field(default_factory=list)

    @property
    def dedup_key(self) -> str:
        return normalized(self.table, self.values["name"])


@dataclass
class Exclusion:
    table: str
    source: str
    key: str
    reason: str


def normalized(table: str, name: str) -> str:
    """Name reduced to letters and digits, without maker prefixes (the duplicate test)."""
    text = name.lower()
    for prefix in ("t-motor", "tmotor", "t motor", "kde direct", "antigravity", "turnigy",
                   "apc"):
        text = text.replace(prefix, "")
    text = re.sub(r"[^a-z0-9]", "", text)
    return f"{table}:{text}"


def number(text, what: str) -> float:
    """A finite float from an upstream string; SourceError naming ``what`` otherwise."""
    try:
        value = float(str(text).strip())
    except (TypeError, ValueError):
        raise SourceError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise SourceError(f"{what}: {text!r} is not finite")
    return value


# --------------------------------------------------------------------------------------
# SwRI corpus (symbench)


def _swri(sources: Path, parts: list, excluded: list) -> None:
    path = sources / SWRI / "all_uav_components.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise SourceError(f"{path}: {e}") from None
    readers = {"Motor": _swri_motor, "Battery": _swri_battery, "ESC": _swri_esc,
               "Propeller": _swri_propeller}
    for key in sorted(data):
        entry = data[key]
        cls = entry.get("Classification")
        if cls not in readers:
            continue  # wings, servos, sensors ...: not parts of this catalog
        table = {"Motor": "motors", "Battery": "batteries", "ESC": "escs",
                 "Propeller": "propellers"}[cls]
        try:
            part = readers[cls](key, entry)
        except SourceError as e:
            excluded.append(Exclusion(table, SWRI, key, str(e)))
            continue
        if isinstance(part, Exclusion):
            excluded.append(part)
        else:
            parts.append(part)


def _swri_motor(key: str, e: dict) -> Part:
    kv = number(e.get("KV"), "KV")
    model = str(e.get("MODEL", key))
    maker = "KDE Direct" if key.startswith("kde") else "T-Motor"
    notes = []
    named = None
    for pattern in (r"KV(\d+)$", r"(\d+)KV$", r"XF_?(\d+)$"):
        found = re.search(pattern, model)
        if found is not None:
            named = found.group(1)
            break
    if named is not None and not named.endswith(str(int(kv))):
        raise SourceError(f"KV {kv:g} disagrees with the model name {model}")
    lo, hi = (number(x, "PROP_SIZE_REC.") for x in str(e["PROP_SIZE_REC."]).split(","))
    cells = (int(number(e["Min # of Cells"], "Min # of Cells")),
             int(number(e["Max # of Cells"], "Max # of Cells")))
    values = {
        "kv_rpm_per_v": kv,
        "max_current_a": number(e.get("MAX_CURRENT"), "MAX_CURRENT"),
        "no_load_current_a": number(e.get("IO_IDLE_CURRENT@10V"), "IO_IDLE_CURRENT@10V"),
        "no_load_voltage_v": 10.0,
        "resistance_ohm": number(e.get("INTERNAL_RESISTANCE"), "INTERNAL_RESISTANCE") * MOHM,
        "mass_kg": number(e.get("WEIGHT"), "WEIGHT"),
        "cost_usd": number(e.get("COST"), "COST"),
        "min_cells": cells[0], "max_cells": cells[1],
        "min_propeller_diameter_m": lo * INCH, "max_propeller_diameter_m": hi * INCH,
        "name": f"{maker} {_motor_name(model)}",
    }
    _max_speed(values, notes)
    return Part("motors", key, SWRI, values, notes)


def _motor_name(model: str) -> str:
    model = model.replace("_", "-")
    return re.sub(r"^(KDE\d+XF)(\d+)$", r"\1-\2", model)


def _max_speed(values: dict, notes: list) -> None:
    """N_max = KV·(max cells × 4.2 V): no source gives a maximum speed (assumption)."""
    if values.get("max_cells") is not None:
        values["max_speed_rpm"] = values["kv_rpm_per_v"] * values["max_cells"] * LIPO_FULL_CELL_V
        notes.append("max_speed_rpm assumed: KV x max cells x 4.2 V (no-load speed at the "
                     "highest rated voltage)")
    else:
        values["max_speed_rpm"] = values["kv_rpm_per_v"] * 12 * LIPO_FULL_CELL_V
        notes.append("max_speed_rpm assumed: KV x 12 x 4.2 V (no rated voltage in the source; "
                     "no cell limits)")


def _swri_battery(key: str, e: dict) -> Part | Exclusion:
    voltage = number(e.get("VOLTAGE"), "VOLTAGE")
    capacity = number(e.get("CAPACITY"), "CAPACITY")
    if key.startswith("TurnigyReceiver"):
        return Exclusion("batteries", SWRI, key, "receiver pack (NiMH/LiFe for a radio "
                         "receiver, 10C), not a propulsion battery; no cell count given")
    notes = []
    cells_text = str(e.get("NUMBER_OF_CELLS", "-"))
    m = re.fullmatch(r"(\d+)S(\d+)P", cells_text)
    if m is not None:
        cells = int(m.group(1))
        chemistry = "LiPo"
        if int(m.group(2)) != 1:
            raise SourceError(f"NUMBER_OF_CELLS {cells_text}: parallel packs not supported")
        if abs(voltage - cells * LIPO_NOMINAL_CELL_V) > 0.05:
            raise SourceError(f"VOLTAGE {voltage:g} V is not {cells} x 3.7 V")
    elif abs(voltage / LIPO_NOMINAL_CELL_V - round(voltage / LIPO_NOMINAL_CELL_V)) < 0.01:
        cells = round(voltage / LIPO_NOMINAL_CELL_V)
        chemistry = "LiPo"
        notes.append(f"cells derived from VOLTAGE {voltage:g} V / 3.7 V (NUMBER_OF_CELLS "
                     f"missing)")
    elif abs(voltage / LIFE_NOMINAL_CELL_V - round(voltage / LIFE_NOMINAL_CELL_V)) < 0.01:
        cells = round(voltage / LIFE_NOMINAL_CELL_V)
        chemistry = "LiFe"
        notes.append(f"cells derived from VOLTAGE {voltage:g} V / 3.3 V (LiFePO4; "
                     f"NUMBER_OF_CELLS missing)")
    else:
        raise SourceError(f"VOLTAGE {voltage:g} V matches no whole number of cells")
    rate = number(e.get("CONT_DISCHARGE_RATE"), "CONT_DISCHARGE_RATE")
    named = re.search(r"(\d+)C$", key)
    if named is not None and key.endswith("S5C") and rate == 75:
        notes.append("the upstream key says 5C; CONT/PEAK_DISCHARGE_RATE say 75/150 C as every "
                     "Graphene pack: the rates are kept")
    resistance = e.get("PACK_RESISTANCE")
    try:
        r = number(resistance, "PACK_RESISTANCE") * MOHM
    except SourceError:
        r = None  # filled in by _assume_battery_resistance
    values = {
        "capacity_mah": capacity, "resistance_ohm": r, "voltage_v": voltage,
        "max_discharge_c": rate, "mass_kg": number(e.get("WEIGHT"), "WEIGHT"),
        "cost_usd": number(e.get("COST"), "COST"), "cells": cells,
        "name": _battery_name(key, capacity, cells, chemistry, e),
    }
    return Part("batteries", key, SWRI, values, notes)


def _battery_name(key: str, capacity: float, cells: int, chemistry: str, e: dict) -> str:
    cont = number(e.get("CONT_DISCHARGE_RATE"), "rate")
    peak = number(e.get("PEAK_DISCHARGE_RATE"), "rate")
    if "Graphene" in key:
        square = " Square" if key.endswith("Square") else ""
        return f"Turnigy Graphene {capacity:.0f}mAh {cells}S {cont:.0f}C{square} {chemistry}"
    return f"Turnigy nano-tech {capacity:.0f}mAh {cells}S {cont:.0f}-{peak:.0f}C {chemistry}"


def _swri_esc(key: str, e: dict) -> Part | Exclusion:
    if "debug" in key.lower():
        return Exclusion("escs", SWRI, key, "debugging stub, not a product (no CONT_AMPS; "
                         "PEAK_AMPS 31.4159 is a placeholder)")
    notes = []
    cont = number(e.get("CONT_AMPS"), "CONT_AMPS")
    named = re.search(r"_(\d+)A$", key)
    if named is not None and float(named.group(1)) != cont:
        notes.append(f"max_current_a fixed: CONT_AMPS {cont:g} A upstream contradicts the "
                     f"model's rating {named.group(1)} A (its name; PEAK_AMPS "
                     f"{number(e.get('PEAK_AMPS'), 'PEAK_AMPS'):g} A)")
        cont = float(named.group(1))
    maker = "KDE Direct" if key.startswith("kde") else "T-Motor"
    model = key.split("_", 2)[2] if key.count("_") >= 2 else key
    notes.append(f"resistance_ohm assumed {ASSUMED_ESC_RESISTANCE_OHM:g} ohm (no source gives "
                 "one; thesis placeholder)")
    values = {
        "max_current_a": cont, "resistance_ohm": ASSUMED_ESC_RESISTANCE_OHM,
        "mass_kg": number(e.get("WEIGHT"), "WEIGHT"), "cost_usd": number(e.get("COST"), "COST"),
        "max_voltage_v": number(e.get("MAX_VOLTAGE"), "MAX_VOLTAGE"),
        "name": f"{maker} {model.replace('_', ' ')}",
    }
    return Part("escs", key, SWRI, values, notes)


APC_SUFFIX_SERIES = {"": "apc-sport", "E": "apc-e", "SF": "apc-sf", "C": "apc-cf"}
"""APC name suffix -> propeller series (copterlab.physics.constants.PROPELLER_SERIES): only
the suffixes whose line the UIUC static set measured (apcsp, apce, apcsf, apccf). APC's own
naming: no suffix = Sport, E = thin electric, SF = slow flyer, C = carbon/composite; MR
(multirotor), W/WE (wide), N/NN, EC, SFR and R-RH match no UIUC family and get no series
(the pooled model); so do the pusher twins EP/SFP/MRP, which are excluded anyway."""


def apc_series(model: str) -> str:
    """Series of an APC propeller from its model text ("10x4.5MR" -> "" , "10x7E" ->
    "apc-e"); "" when the suffix maps to none."""
    m = re.fullmatch(r"\d+(?:\.\d+)?x\d+(?:\.\d+)?([A-Z][A-Z0-9-]*)?", model)
    if m is None:
        return ""
    return APC_SUFFIX_SERIES.get(m.group(1) or "", "")


def _swri_propeller(key: str, e: dict) -> Part:
    model = key.removeprefix("apc_propellers_")
    text = model.replace("_", ".")
    values = {
        "diameter_m": number(e.get("DIAMETER"), "DIAMETER") * 1e-3,
        "pitch_m": number(e.get("PITCH"), "PITCH") * 1e-3,
        "blades": 2,
        "mass_kg": number(e.get("Weight"), "Weight"),
        "cost_usd": None,
        "name": f"APC {text}",
        "series": apc_series(text),
        "_performance_file": str(e.get("Performance_File", "")),
    }
    return Part("propellers", key, SWRI, values, ["cost unknown (no price in the source)"])


# --------------------------------------------------------------------------------------
# KDE spec sheets (CWRU-VTOL)


def _cwru(sources: Path, parts: list, excluded: list) -> None:
    folder = sources / CWRU
    prices = _cwru_prices(folder / "gridData.csv")
    for path in sorted((folder / "motor_specs").glob("*.csv")):
        key = path.name
        try:
            parts.append(_cwru_motor(path, prices))
        except SourceError as e:
            excluded.append(Exclusion("motors", CWRU, key, str(e)))


def _cwru_prices(path: Path) -> dict:
    try:
        rows = list(csv.reader(path.open(encoding="utf-8")))
    except OSError as e:
        raise SourceError(f"{path}: {e}") from None
    out = {}
    for _url, name, price in zip(*rows[:3], strict=True):
        model = name.split(" ")[0]
        text = price.replace("$", "").replace(",", "").strip()
        out[normalized("motors", model)] = float(text) if text else None
    return out


def _cwru_motor(path: Path, prices: dict) -> Part:
    fields = {}
    for row in csv.reader(path.open(encoding="utf-8")):
        if len(row) >= 2:
            fields[row[0].rstrip("*").strip()] = row[1].strip()
    m = re.match(r"KDE-(KDE\d+XF)_(\d+)-table", path.name)
    if m is None:
        raise SourceError(f"{path.name}: file name is not KDE-<model>_<kv>-table-<date>.csv")
    model = f"{m.group(1)}-{m.group(2)}"

    def value(label: str, pattern: str) -> float:
        text = fields.get(label)
        if text is None:
            raise SourceError(f"no {label!r} line")
        found = re.search(pattern, text)
        if found is None:
            raise SourceError(f"{label} {text!r} not understood")
        return float(found.group(1))

    kv = value("Kv (Motor Velocity Constant)", r"([\d.]+)\s*RPM/V")
    if str(int(kv)) != m.group(2):
        raise SourceError(f"Kv {kv:g} disagrees with the model name {model}")
    voltage = fields.get("Voltage Range", "")
    cells = re.findall(r"\((\d+)S Li", voltage)
    if len(cells) != 2:
        raise SourceError(f"Voltage Range {voltage!r} not understood")
    notes = []
    values = {
        "kv_rpm_per_v": kv,
        "max_current_a": value("Maximum Continuous Current", r"([\d.]+)\s*A"),
        "no_load_current_a": value("Io (@10V)", r"([\d.]+)\s*A"),
        "no_load_voltage_v": 10.0,
        "resistance_ohm": value("Rm (Wind Resistance)", r"([\d.]+)\s*(?:\u03a9|\u2126|ohm)"),
        "mass_kg": value("Motor Weight", r"\(([\d.]+)\s*g with Wires") * 1e-3,
        "cost_usd": prices.get(normalized("motors", model)),
        "min_cells": int(cells[0]), "max_cells": int(cells[1]),
        "min_propeller_diameter_m": None,
        "max_propeller_diameter_m": None,
        "name": f"KDE Direct {model}",
    }
    blade = fields.get("Propeller Blade Size")
    if blade is not None:
        up_to = re.search(r"Up to\s*([\d.]+)\"", blade)
        if up_to is None:
            raise SourceError(f"Propeller Blade Size {blade!r} not understood")
        values["max_propeller_diameter_m"] = float(up_to.group(1)) * INCH
    if values["cost_usd"] is None:
        notes.append("cost unknown (no price in gridData.csv)")
    _max_speed(values, notes)
    return Part("motors", path.name, CWRU, values, notes)


# --------------------------------------------------------------------------------------
# TurbEye heavy-lift list


def _turbeye(sources: Path, parts: list, excluded: list) -> None:
    folder = sources / TURBEYE
    specs = {"motors": ("motor.json", 6), "propellers": ("propeller.json", 4),
             "escs": ("esc.json", 3)}
    for table, (file, width) in specs.items():
        try:
            data = json.loads((folder / file).read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise SourceError(f"{folder / file}: {e}") from None
        for key in sorted(data):
            row = data[key]
            try:
                if not isinstance(row, list) or len(row) != width:
                    raise SourceError(f"expected {width} values, got {row!r}")
                nums = [number(x, f"value {i + 1}") for i, x in enumerate(row)]
                parts.append(_turbeye_part(table, key, nums))
            except SourceError as e:
                excluded.append(Exclusion(table, TURBEYE, key, str(e)))


def _turbeye_part(table: str, key: str, v: list) -> Part:
    notes = ["cost unknown (no price in the source)"]
    if table == "motors":
        values = {"kv_rpm_per_v": v[0], "no_load_voltage_v": v[1], "no_load_current_a": v[2],
                  "resistance_ohm": v[3], "max_current_a": v[4], "mass_kg": v[5],
                  "cost_usd": None, "min_cells": None, "max_cells": None,
                  "min_propeller_diameter_m": None, "max_propeller_diameter_m": None,
                  "name": key}
        _max_speed(values, notes)
    elif table == "propellers":
        blades = v[2]
        if blades != round(blades):
            raise SourceError(f"blade count {blades:g} is not whole")
        values = {"diameter_m": v[0], "pitch_m": v[1], "blades": int(blades), "mass_kg": v[3],
                  "cost_usd": None, "name": key}
    else:
        notes.append(f"resistance_ohm assumed {ASSUMED_ESC_RESISTANCE_OHM:g} ohm (no source "
                     "gives one; thesis placeholder)")
        values = {"max_current_a": v[1], "resistance_ohm": ASSUMED_ESC_RESISTANCE_OHM,
                  "mass_kg": v[2], "cost_usd": None, "max_voltage_v": None, "name": key}
        if v[0] < v[1]:
            raise SourceError(f"burst current {v[0]:g} A below continuous {v[1]:g} A")
    return Part(table, key, TURBEYE, values, notes)


# --------------------------------------------------------------------------------------
# Assembly


def _assume_battery_resistance(parts: list) -> None:
    """A pack without PACK_RESISTANCE gets cells x the median per-cell resistance x
    capacity product of the packs that have one, divided by its capacity (assumption)."""
    known = [p.values for p in parts if p.table == "batteries"
             and p.values["resistance_ohm"] is not None]
    products = sorted(v["resistance_ohm"] / v["cells"] * v["capacity_mah"] for v in known)
    if not products:
        return
    mid = len(products) // 2
    median = (products[mid] if len(products) % 2 else
              0.5 * (products[mid - 1] + products[mid]))
    for p in parts:
        if p.table == "batteries" and p.values["resistance_ohm"] is None:
            v = p.values
            v["resistance_ohm"] = round(v["cells"] * median / v["capacity_mah"], 6)
            p.notes.append(f"resistance_ohm assumed: cells x {median:.4g} ohm*mAh / capacity "
                           "(median per-cell resistance x capacity of the packs that have a "
                           "PACK_RESISTANCE; none in the source)")


def _deduplicate(parts: list, excluded: list) -> list:
    """One row per part (:data:`SOURCE_PRIORITY`), and one per pusher/tractor propeller pair
    of identical geometry, mass and performance file (the model cannot tell them apart)."""
    rank = {s: q for q, s in enumerate(SOURCE_PRIORITY)}
    kept: dict = {}
    for p in sorted(parts, key=lambda p: (rank[p.source], p.table, p.key)):
        other = kept.get(p.dedup_key)
        if other is None:
            kept[p.dedup_key] = p
            continue
        excluded.append(Exclusion(p.table, p.source, p.key,
                                  f"duplicate of {other.values['name']} ({other.source} "
                                  f"{other.key}), which is kept (source priority)"))
        _fill_from(other, p)
    out = list(kept.values())
    twins: dict = {}
    final = []
    for p in sorted(out, key=lambda p: (p.table, p.source, p.key)):
        if p.table == "propellers" and p.source == SWRI:
            v = p.values
            sig = (v["diameter_m"], v["pitch_m"], v["mass_kg"], v["_performance_file"])
            base = twins.get(sig)
            if base is not None:
                pusher, tractor = (p, base) if p.key.endswith("P") else (base, p)
                keep = tractor
                drop = pusher
                if keep is not base:
                    final.remove(base)
                    final.append(keep)
                    twins[sig] = keep
                excluded.append(Exclusion("propellers", SWRI, drop.key,
                                          f"pusher/tractor twin of {keep.values['name']} "
                                          f"({keep.key}): same diameter, pitch, mass and "
                                          "performance file, one part for the model"))
                keep.notes.append(f"also sold as {drop.values['name']} (its twin)")
                continue
            twins[sig] = p
        final.append(p)
    return final


def _fill_from(kept: Part, other: Part) -> None:
    """Fields the kept row lacks are taken from a duplicate (e.g. the SwRI price and
    recommended propeller range of a KDE motor whose spec sheet has none)."""
    for name, value in other.values.items():
        if name.startswith("_"):
            continue
        if kept.values.get(name) is None and value is not None:
            kept.values[name] = value
            kept.notes.append(f"{name} from {other.source} {other.key}")


def _order(parts: list) -> dict:
    """Rows per table in id order: propellers by diameter, pitch and name; the other
    tables by name (ids 1..n in that order)."""
    tables = {name: [] for name in COLUMNS}
    for p in parts:
        tables[p.table].append(p)
    tables["propellers"].sort(key=lambda p: (p.values["diameter_m"], p.values["pitch_m"],
                                             p.values["name"]))
    for name in ("motors", "escs", "batteries"):
        tables[name].sort(key=lambda p: (p.values["name"], p.source))
    return tables


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(round(value, 9)).removesuffix(".0") if value == round(value) else \
            repr(round(value, 9))
    return str(value)


def _csv_text(table: str, rows: list) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS[table])
    for i, p in enumerate(rows, start=1):
        v = dict(p.values, id=i, source=p.source, source_key=p.key, note="; ".join(p.notes))
        writer.writerow([_cell(v.get(c)) for c in COLUMNS[table]])
    return buf.getvalue()


def _excluded_text(excluded: list) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["table", "source", "source_key", "reason"])
    for x in sorted(excluded, key=lambda x: (x.table, x.source, x.key)):
        writer.writerow([x.table, x.source, x.key, x.reason])
    return buf.getvalue()


def _validate(texts: dict) -> dict:
    """Problems the package's catalog validation finds, by (table, id) → message."""
    sys.path.insert(0, str(REPO / "src"))
    from copterlab.catalog import inspect_catalog

    with tempfile.TemporaryDirectory() as tmp:
        for table in COLUMNS:
            (Path(tmp) / f"{table}.csv").write_text(texts[table], encoding="utf-8")
        (Path(tmp) / "catalog.toml").write_text(CATALOG_TOML, encoding="utf-8")
        inspection = inspect_catalog(tmp)
    out: dict = {}
    for p in inspection.problems:
        table = p.file.split(".")[0]
        out.setdefault((table, p.row_id), []).append(f"{p.column}: {p.message}")
    return out


CATALOG_TOML = """\
# Catalog settings read by copterlab's loader (docs/catalog.md).
# An empty cost_usd cell is an unknown price (not zero) in this catalog.
allow_unknown_cost = true
"""


def build(sources: Path) -> tuple[dict, list, list]:
    """The catalog files' text (name → text), the exclusions and the fixes (for printing)."""
    parts: list = []
    excluded: list = []
    _cwru(sources, parts, excluded)
    _swri(sources, parts, excluded)
    _turbeye(sources, parts, excluded)
    _assume_battery_resistance(parts)
    parts = _deduplicate(parts, excluded)
    # Validation by the package's own rules: a row with a problem is excluded, the rest
    # renumbered; repeated until clean.
    while True:
        tables = _order(parts)
        texts = {t: _csv_text(t, rows) for t, rows in tables.items()}
        problems = _validate(texts)
        if not problems:
            break
        if any(row_id is None for _, row_id in problems):
            raise SourceError(f"table-level problems: {problems}")
        bad = set()
        for (table, row_id), messages in problems.items():
            p = tables[table][row_id - 1]
            bad.add(id(p))
            excluded.append(Exclusion(table, p.source, p.key,
                                      "fails catalog validation: " + "; ".join(messages)))
        parts = [p for p in parts if id(p) not in bad]
    files = {f"{t}.csv": text for t, text in texts.items()}
    files["excluded.csv"] = _excluded_text(excluded)
    files["catalog.toml"] = CATALOG_TOML
    fixes = [(p.table, p.key, n) for rows in tables.values() for p in rows for n in p.notes
             if "fixed" in n]
    return files, excluded, fixes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sources", type=Path, default=DEFAULT_SOURCES)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--check", action="store_true",
                        help="compare with --out instead of writing; exit 1 if different")
    args = parser.parse_args(argv)
    try:
        files, excluded, fixes = build(args.sources)
    except SourceError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for x in sorted(excluded, key=lambda x: (x.table, x.source, x.key)):
        print(f"excluded {x.table} {x.source} {x.key}: {x.reason}")
    for table, key, note in fixes:
        print(f"fixed {table} {key}: {note}")
    counts = {name: text.count("\n") - 1 for name, text in files.items() if name != "catalog.toml"}
    print("rows: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if args.check:
        differ = [n for n, t in files.items()
                  if not (args.out / n).exists() or (args.out / n).read_text("utf-8") != t]
        if differ:
            print(f"{args.out}: differs from the sources in {', '.join(differ)}")
            return 1
        print(f"{args.out}: up to date")
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (args.out / name).write_text(text, encoding="utf-8")
    for source, license_name in LICENSE_NAMES.items():
        shutil.copyfile(args.sources / source / "LICENSE", args.out / license_name)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
