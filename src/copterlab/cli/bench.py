"""``copterlab bench``: virtual thrust stand, the table of a manufacturer's test report."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import app
from copterlab.cli._build import ByOption, CatalogOption, build_or_components
from copterlab.cli._command import comma_floats, command, options
from copterlab.design.builds import BUILD_HELP
from copterlab.physics.constants import SEA_LEVEL_AIR_DENSITY


@options
class BenchOptions:
    motor: Annotated[int | None, typer.Option("--motor", help="Motor id.")] = None
    propeller: Annotated[int | None, typer.Option("--propeller", help="Propeller id.")] = None
    voltage: Annotated[float | None, typer.Option(
        "--voltage", help="Supply voltage U_b in V (default with --build/--design: the "
        "battery's nominal voltage).")] = None
    build: Annotated[str | None, typer.Option(
        "--build", help=BUILD_HELP + " Its motor, propeller and ESC go on the stand, its "
        "battery gives the default --voltage.")] = None
    design_path: Annotated[Path | None, typer.Option(
        "--design", help="Bench the build that this 'copterlab design --json' file chose.")] \
        = None
    by: ByOption = None
    rotors: Annotated[int | None, typer.Option(
        "--rotors", help="With --design: the rotor count whose pick to take.")] = None
    esc: Annotated[int | None, typer.Option(
        "--esc", help="ESC id (its resistance and calibrated throttle map); default: an ideal "
        "ESC with σ = throttle.")] = None
    throttle: Annotated[str, typer.Option(
        "--throttle", help="Comma-separated throttle fractions in 0..1.")
    ] = "0.5,0.65,0.75,0.85,1"
    speeds: Annotated[str | None, typer.Option(
        "--speeds", help="Comma-separated rotor speeds in rpm: tabulate at these speeds "
        "instead of at throttle settings.")] = None
    catalog_path: CatalogOption = None
    propeller_model: Annotated[str, typer.Option(
        "--propeller-model", help="auto (measured table if the catalog has one, else "
        "fitted), formula, refit, fitted or measured.")] = "auto"
    air_density: Annotated[float, typer.Option(
        "--air-density", help="Air density in kg/m³ (ISA sea level).")
    ] = SEA_LEVEL_AIR_DENSITY
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the table as JSON to this file.")] = None


@command(app, BenchOptions, outputs=("json_path",))
def bench(o: BenchOptions) -> None:
    """Predict a thrust-stand table: speed, thrust, current, power and efficiency per
    throttle for one motor, propeller and ESC on a supply voltage."""
    from rich.console import Console
    from rich.markup import escape

    from copterlab.catalog import load_catalog
    from copterlab.design.bench import bench_catalog
    from copterlab.errors import CopterlabError
    from copterlab.units import RPM

    console = Console()
    motor, propeller, esc, voltage = o.motor, o.propeller, o.esc, o.voltage
    picked = build_or_components(o, {"motor": motor, "propeller": propeller, "esc": esc})
    if picked is not None:
        ids, note = picked
        motor, propeller, esc = ids["motor"], ids["propeller"], ids["esc"]
    missing = [f"--{k}" for k, v in (("motor", motor), ("propeller", propeller),
                                     ("voltage", voltage)) if v is None]
    if picked is None and missing:
        raise CopterlabError(f"bench needs {', '.join(missing)} (or --build/--design)")
    cat = load_catalog(o.catalog_path)
    from_battery = voltage is None
    if from_battery:
        if ids["battery"] not in cat.batteries.index:
            raise CopterlabError(f"--build: no battery with id {ids['battery']} in the "
                                 f"catalog")
        voltage = float(cat.batteries.loc[ids["battery"], "voltage_v"])
    if picked is not None:
        console.print(f"build {ids['battery']},{ids['esc']},{ids['motor']},"
                      f"{ids['propeller']} (b,e,m,p; {escape(note)})"
                      + (f": battery {ids['battery']} gives {voltage:g} V"
                         if from_battery else ""), highlight=False)
    speeds = None if o.speeds is None else [s * RPM for s in comma_floats(o.speeds, "speeds")]
    result = bench_catalog(cat, motor, propeller, voltage, esc_id=esc,
                           throttle=comma_floats(o.throttle, "throttle"),
                           propeller_model=o.propeller_model,
                           air_density_kg_m3=o.air_density, speeds_rad_s=speeds,
                           directory=o.catalog_path)
    console.print(_table(result, voltage, o.air_density))
    if (result.to_dataframe()["voltage_fraction"] > 1.0 + 1e-9).any():
        console.print("[yellow]σ above 100 %: that speed is out of reach on this supply[/]")
    if o.json_path is not None:
        result.write_json(o.json_path)
        console.print(f"wrote {o.json_path}")


def _table(result, voltage: float, air_density: float):
    """The stand's table, one row per throttle setting or speed."""
    from rich.table import Table
    from rich.text import Text

    table = Table(title=f"{result.motor}, {result.propeller} ({result.propeller_model} "
                        f"coefficients), {result.esc}, {voltage:g} V, "
                        f"ρ = {air_density:g} kg/m³", title_justify="left")
    for name in ("throttle\n[%]", "σ\n[%]", "speed\n[rpm]", "thrust\n[N]", "thrust\n[g]",
                 "current\n[A]", "power\n[W]", "efficiency\n[g/W]"):
        table.add_column(Text(name), justify="right")
    for _, r in result.to_dataframe().iterrows():
        table.add_row(f"{100 * r.throttle:.1f}", f"{100 * r.voltage_fraction:.1f}",
                      f"{r.speed_rpm:.0f}", f"{r.thrust_n:.3f}", f"{r.thrust_g:.1f}",
                      f"{r.current_a:.3f}", f"{r.power_w:.2f}", f"{r.efficiency_g_per_w:.2f}")
    return table
