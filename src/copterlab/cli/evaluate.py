"""``copterlab evaluate``: performance and feasibility of one build, as a table and JSON."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import app
from copterlab.cli._build import CatalogOption, build_or_components
from copterlab.cli._command import JsonOption, command, options
from copterlab.cli._propeller import (
    FallbackOption,
    MassModelOption,
    PropellerModelOption,
    models_in_force,
    propeller_model_summary,
)
from copterlab.design.builds import BUILD_HELP

PAYLOAD_PNG = "endurance_vs_payload.png"
BATTERIES_PNG = "endurance_vs_batteries.png"


def _usd(value: float) -> str:
    """A price, or "unknown" for a part without one (NaN)."""
    return "unknown" if value != value else f"{value:.2f}"


def _component_table(catalog, perf):
    from rich.table import Table

    from copterlab.units import GRAM, INCH

    b = catalog.batteries.loc[perf.battery]
    e = catalog.escs.loc[perf.esc]
    m = catalog.motors.loc[perf.motor]
    p = catalog.propellers.loc[perf.propeller]
    table = Table(title=f"Build: {perf.rotors} rotors", title_justify="left")
    table.add_column("component")
    table.add_column("id", justify="right")
    table.add_column("key specifications")
    table.add_column("mass \\[g]", justify="right", min_width=8)
    table.add_column("cost \\[USD]", justify="right", min_width=10)
    table.add_row("battery", str(perf.battery),
                  f"{b.capacity_mah:g} mAh, {b.voltage_v:g} V, {b.max_discharge_c:g} C, "
                  f"{b.resistance_ohm:g} Ω", f"{b.mass_kg / GRAM:.1f}", _usd(b.cost_usd))
    table.add_row("ESC", str(perf.esc),
                  f"{e.max_current_a:g} A max, {e.resistance_ohm:g} Ω",
                  f"{e.mass_kg / GRAM:.1f}", _usd(e.cost_usd))
    table.add_row("motor", str(perf.motor),
                  f"{m.kv_rpm_per_v:g} rpm/V, {m.max_current_a:g} A max, "
                  f"{m.max_speed_rpm:,.0f} rpm max, I0 {m.no_load_current_a:g} A, "
                  f"{m.resistance_ohm:g} Ω", f"{m.mass_kg / GRAM:.1f}", _usd(m.cost_usd))
    table.add_row("propeller", str(perf.propeller),
                  f"{p.diameter_m / INCH:g}×{p.pitch_m / INCH:g} in "
                  f"({p.diameter_m:.4f}×{p.pitch_m:.4f} m), {p.blades:g} blades",
                  f"{p.mass_kg / GRAM:.1f}", _usd(p.cost_usd))
    return table


def _metric_table(perf, band: dict | None = None):
    from rich.table import Table

    from copterlab.units import DEG

    def b(name: str, fmt: str, scale: float = 1.0) -> str:
        """The band of a metric, formatted like its value ('' without a band)."""
        if band is None or name not in band:
            return ""
        low, high = band[name]
        return f"{format(scale * low, fmt)}–{format(scale * high, fmt)}"

    rows = [
        ("hover", "endurance", f"{perf.hover_endurance_min:.2f}", "min",
         b("hover_endurance_min", ".2f")),
        ("", "rotor speed", f"{perf.hover_speed_rpm:,.0f}", "rpm", b("hover_speed_rpm", ",.0f")),
        ("", "torque per rotor", f"{perf.hover_torque_nm:.4f}", "N·m",
         b("hover_torque_nm", ".4f")),
        ("", "battery current", f"{perf.hover_current_a:.2f}", "A", b("hover_current_a", ".2f")),
        ("", "motor current", f"{perf.hover_motor_current_a:.2f}", "A", ""),
        ("", "throttle", f"{100 * perf.hover_throttle:.1f}", "%",
         b("hover_throttle", ".1f", 100.0)),
        ("full throttle", "rotor speed", f"{perf.full_throttle_speed_rpm:,.0f}", "rpm",
         b("full_throttle_speed_rpm", ",.0f")),
        ("", "thrust per rotor", f"{perf.max_thrust_per_rotor_n:.2f}", "N",
         b("max_thrust_per_rotor_n", ".2f")),
        ("", "efficiency", f"{100 * perf.efficiency:.2f}", "%", b("efficiency", ".2f", 100.0)),
        ("", "battery current", f"{perf.full_throttle_current_a:.2f}", "A",
         b("full_throttle_current_a", ".2f")),
        ("", "motor current", f"{perf.full_throttle_motor_current_a:.2f}", "A", ""),
        ("flight", "payload", f"{perf.payload_kg:.3f}", "kg", b("payload_kg", ".3f")),
        ("", "maximum pitch", f"{perf.max_pitch_rad:.4f} ({perf.max_pitch_deg:.2f}°)", "rad",
         b("max_pitch_rad", ".4f")),
        ("", "maximum forward speed", f"{perf.max_speed_m_s:.2f}", "m/s",
         b("max_speed_m_s", ".2f")),
        ("", "maximum flight distance", f"{perf.max_distance_m:,.1f}", "m",
         b("max_distance_m", ",.1f")),
        ("", "pitch of max distance",
         f"{perf.max_distance_pitch_rad:.2f} ({perf.max_distance_pitch_rad / DEG:.2f}°)",
         "rad", b("max_distance_pitch_rad", ".2f")),
        ("build", "mass (no payload)", f"{perf.mass_kg:.4f}", "kg", ""),
        ("", "airframe mass", f"{perf.airframe_mass_kg:.4f}", "kg", ""),
        ("", "frontal area", f"{perf.frontal_area_m2:.4f}", "m²", ""),
        ("", "cost", _usd(perf.cost_usd), "USD", ""),
        ("air", "density", f"{perf.air_density_kg_m3:.5f}", "kg/m³", ""),
    ]
    table = Table(title="Performance", title_justify="left")
    table.add_column("")
    table.add_column("metric")
    table.add_column("value", justify="right")
    if band is not None:
        table.add_column("p10–p90", justify="right")
    table.add_column("unit")
    for section, metric, value, unit, text in rows:
        if band is not None:
            table.add_row(section, metric, value, text, unit)
        else:
            table.add_row(section, metric, value, unit)
    return table


def band_note(result, samples: int) -> str:
    """One line saying what a band (:class:`copterlab.design.uncertainty.BuildBand`) holds."""
    from copterlab.design.uncertainty import CatalogTolerances

    t = CatalogTolerances()
    model = (f"the {result.source} model's leave-one-propeller-out C_T, C_M error"
             if result.source in ("formula", "refit", "fitted", "fitted-series")
             else f"no propeller error ({result.source} coefficients)")
    return (f"band p10–p90 of {samples} perturbed evaluations: {model}, K_V ±"
            f"{100 * t.kv_fraction:g} %, R_m ±{100 * t.motor_resistance_fraction:g} %, "
            f"capacity ±{100 * t.capacity_fraction:g} %; "
            f"{100 * result.feasible_fraction:.0f} % of them feasible")


@options
class EvaluateOptions:
    rotors: Annotated[int | None, typer.Option(
        "--rotors", help="Number of rotors n (≥ 3) (default 4).")] = None
    battery: Annotated[int | None, typer.Option(
        "--battery", help="Battery id (1-based) (default 32).")] = None
    esc: Annotated[int | None, typer.Option("--esc", help="ESC id (default 1).")] = None
    motor: Annotated[int | None, typer.Option("--motor", help="Motor id (default 37).")] = None
    propeller: Annotated[int | None, typer.Option(
        "--propeller", help="Propeller id (default 20).")] = None
    build: Annotated[str | None, typer.Option(
        "--build", help=BUILD_HELP + " Instead of --battery, --esc, --motor, --propeller.")] \
        = None
    design_path: Annotated[Path | None, typer.Option(
        "--design", help="Evaluate the build that this 'copterlab design --json' file "
                         "chose.")] = None
    by: Annotated[str | None, typer.Option(
        "--by", help="With --design: the objective whose pick to take (default "
                     "best_criterion).")] = None
    catalog_path: CatalogOption = None
    mode: Annotated[str, typer.Option(
        "--mode", help="thesis: exactly the thesis program; default: also reject builds "
        "that cannot hover.")] = "default"
    mass_model: MassModelOption = "program"
    propeller_model: PropellerModelOption = None
    fallback: FallbackOption = None
    altitude_m: Annotated[float, typer.Option(
        "--altitude-m", help="Design altitude h [m].")] = 200.0
    temperature_c: Annotated[float, typer.Option(
        "--temperature-c", help="Air temperature [°C].")] = 40.0
    bmcf: Annotated[float, typer.Option(
        "--bmcf", help="Battery minimum-charge fraction BMCF [-].")] = 0.20
    other_current_a: Annotated[float, typer.Option(
        "--other-current-a", help="Avionics and other current I_other [A].")] = 1.0
    json_path: JsonOption = None
    plots: Annotated[Path | None, typer.Option(
        "--plots", help="Folder for the endurance-vs-payload and -batteries PNGs.")] = None
    max_batteries: Annotated[int, typer.Option(
        "--max-batteries", help="Largest number of parallel batteries in the curve.")] = 50
    band: Annotated[bool | None, typer.Option(
        "--band/--no-band", help="Uncertainty band (p10–p90) of every metric from the "
        "propeller model's validated error and catalog tolerances (default: on in default "
        "mode, off in thesis mode).", show_default=False)] = None
    samples: Annotated[int, typer.Option(
        "--samples", help="Perturbed evaluations of the band (seeded).")] = 256
    frame: Annotated[str, typer.Option(
        "--frame", help="Airframe mass: formula (eqs 3.6, 3.7, 3.8, 3.9) or generated (the "
        "parametric frame of 'copterlab frame', sized from D and n; default mode only).")] \
        = "formula"


DEFAULT_BUILD = {"rotors": 4, "battery": 32, "esc": 1, "motor": 37, "propeller": 20}
"""The build ``evaluate`` takes with no build options: the thesis's best quadrotor by P."""


@command(app, EvaluateOptions, outputs=("json_path", "plots/"))
def evaluate(o: EvaluateOptions) -> None:
    """Evaluate one build: hover, full throttle, payload, speed, distance, mass, cost and
    every feasibility check."""
    from rich.console import Console
    from rich.markup import escape

    from copterlab.catalog import load_catalog
    from copterlab.design.evaluate import evaluate_build
    from copterlab.design.options import DesignOptions, propeller_model_options

    console = Console()
    options = DesignOptions(mode=o.mode, mass_model=o.mass_model, altitude_m=o.altitude_m,
                            temperature_c=o.temperature_c, min_charge_fraction=o.bmcf,
                            other_current_a=o.other_current_a, frame=o.frame,
                            **propeller_model_options(o.propeller_model, o.fallback))
    model, fallback = models_in_force(o.propeller_model, o.fallback, options.mode)
    given = {"battery": o.battery, "esc": o.esc, "motor": o.motor, "propeller": o.propeller}
    picked = build_or_components(o, given)
    if picked is None:
        ids = {k: (d if given.get(k) is None else given[k]) for k, d in DEFAULT_BUILD.items()}
        if o.rotors is not None:
            ids["rotors"] = o.rotors
    else:
        ids, note = picked
    cat = load_catalog(o.catalog_path)
    perf = evaluate_build(cat, battery=ids["battery"], esc=ids["esc"], motor=ids["motor"],
                          propeller=ids["propeller"], rotors=ids["rotors"], options=options)
    if picked is not None and o.design_path is not None:
        console.print(f"build: {escape(note)}", highlight=False)
    bands = None
    if o.band if o.band is not None else not options.thesis_mode:
        from copterlab.design.uncertainty import build_band

        bands = build_band(cat, ids["battery"], ids["esc"], ids["motor"], ids["propeller"],
                           ids["rotors"], options, samples=o.samples)
    console.print(_component_table(cat, perf))
    console.print(_metric_table(perf, None if bands is None else bands.band()))
    if bands is not None:
        console.print(band_note(bands, o.samples), highlight=False)
    for line in _option_lines(options, model, fallback, perf):
        console.print(line, highlight=False)
    _print_checks(console, perf)
    if o.json_path is not None:
        from copterlab.io import write_json

        write_json(o.json_path, _json_doc(perf, bands, o.samples))
        console.print(f"wrote {escape(str(o.json_path))}")
    if o.plots is not None:
        _plots(console, cat, perf, o.plots, o.max_batteries)


def _option_lines(options, model: str, fallback: str | None, perf) -> list[str]:
    """The options in force and the propeller coefficients the build used."""
    return [f"options: mode {options.mode}, mass model {options.mass_model}, "
            f"frame {options.frame}, propeller model {model}, h = {options.altitude_m:g} m, "
            f"T = {options.temperature_c:g} °C, BMCF = {options.min_charge_fraction:g}, "
            f"I_other = {options.other_current_a:g} A",
            propeller_model_summary(model, fallback, {perf.propeller_coefficients: 1})
            + f"; propeller {perf.propeller} uses the {perf.propeller_coefficients} "
            f"coefficients, at hover C_T = {perf.hover_thrust_coeff:.5f}, "
            f"C_M = {perf.hover_torque_coeff:.6f}"]


def _print_checks(console, perf) -> None:
    from rich.markup import escape

    if perf.feasible:
        console.print("[bold green]feasible[/]: every check passes")
        return
    console.print(f"[bold red]infeasible[/]: {len(perf.failed_checks)} failed check(s)")
    for check in perf.failed_checks:
        console.print(f"  - {check.name}: {escape(check.message)}", highlight=False)


def _json_doc(perf, bands, samples: int) -> dict:
    doc = perf.to_dict()
    if bands is not None:
        doc["metrics_band"] = {k: list(v) for k, v in bands.band().items()}
        doc["band"] = {"probabilities": list(bands.probabilities), "samples": samples,
                       "source": bands.source, "feasible_fraction": bands.feasible_fraction}
    return doc


def _plots(console, cat, perf, folder: Path, max_batteries: int) -> None:
    from rich.markup import escape

    from copterlab.design.curves import endurance_vs_batteries, endurance_vs_payload
    from copterlab.report.design_plots import battery_curve_end

    payload_png = endurance_vs_payload(cat, perf).plot(folder / PAYLOAD_PNG)
    curve = endurance_vs_batteries(cat, perf, max_batteries=max_batteries)
    batteries_png = curve.plot(folder / BATTERIES_PNG)
    console.print(f"wrote {escape(str(payload_png))} and {escape(str(batteries_png))}")
    if len(curve.batteries):
        console.print(f"  batteries in parallel: the curve {battery_curve_end(curve)}",
                      highlight=False)
