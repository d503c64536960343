"""``copterlab bench``: virtual thrust stand, the table of a manufacturer's test report."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli import app
from copterlab.physics.constants import SEA_LEVEL_AIR_DENSITY


def _floats(text: str, what: str) -> list[float]:
    from copterlab.errors import CopterlabError
    from copterlab.numbers import NumberError, parse_real

    try:
        values = [parse_real(v) for v in text.split(",") if v.strip()]
    except NumberError:
        raise CopterlabError(f"--{what}: {text!r} is not a comma-separated list of numbers"
                             ) from None
    if not values:
        raise CopterlabError(f"--{what}: no values given")
    return values


@app.command()
def bench(
    motor: Annotated[int, typer.Option("--motor", help="Motor id.")],
    propeller: Annotated[int, typer.Option("--propeller", help="Propeller id.")],
    voltage: Annotated[float, typer.Option("--voltage", help="Supply voltage U_b in V.")],
    esc: Annotated[int | None, typer.Option(
        "--esc", help="ESC id (its resistance and calibrated throttle map); default: an ideal "
        "ESC with σ = throttle.")] = None,
    throttle: Annotated[str, typer.Option(
        "--throttle", help="Comma-separated throttle fractions in 0..1.")
    ] = "0.5,0.65,0.75,0.85,1",
    speeds: Annotated[str | None, typer.Option(
        "--speeds", help="Comma-separated rotor speeds in rpm: tabulate at these speeds "
        "instead of at throttle settings.")] = None,
    catalog: Annotated[Path | None, typer.Option(
        "--catalog", help="Catalog folder (default: the thesis catalog).")] = None,
    propeller_model: Annotated[str, typer.Option(
        "--propeller-model", help="auto (measured table if the catalog has one, else "
        "fitted), formula, refit, fitted or measured.")] = "auto",
    air_density: Annotated[float, typer.Option(
        "--air-density", help="Air density in kg/m³ (ISA sea level).")
    ] = SEA_LEVEL_AIR_DENSITY,
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the table as JSON to this file.")] = None,
) -> None:
    """Predict a thrust-stand table: speed, thrust, current, power and efficiency per
    throttle for one motor, propeller and ESC on a supply voltage."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    from copterlab.errors import CopterlabError

    console = Console()
    try:
        from copterlab.catalog import load_catalog
        from copterlab.design.bench import bench_catalog
        from copterlab.io import check_writable
        from copterlab.units import RPM

        if json_path is not None:
            check_writable(json_path)
        cat = load_catalog(catalog)
        speed_values = None if speeds is None else [s * RPM for s in _floats(speeds, "speeds")]
        result = bench_catalog(cat, motor, propeller, voltage, esc_id=esc,
                               throttle=_floats(throttle, "throttle"),
                               propeller_model=propeller_model,
                               air_density_kg_m3=air_density, speeds_rad_s=speed_values,
                               directory=catalog)
        table = Table(title=f"{result.motor}, {result.propeller} ({result.propeller_model} "
                            f"coefficients), {result.esc}, {voltage:g} V, "
                            f"ρ = {air_density:g} kg/m³", title_justify="left")
        for name in ("throttle\n[%]", "σ\n[%]", "speed\n[rpm]", "thrust\n[N]", "thrust\n[g]",
                     "current\n[A]", "power\n[W]", "efficiency\n[g/W]"):
            table.add_column(Text(name), justify="right")
        frame = result.to_dataframe()
        for _, r in frame.iterrows():
            table.add_row(f"{100 * r.throttle:.1f}", f"{100 * r.voltage_fraction:.1f}",
                          f"{r.speed_rpm:.0f}", f"{r.thrust_n:.3f}", f"{r.thrust_g:.1f}",
                          f"{r.current_a:.3f}", f"{r.power_w:.2f}",
                          f"{r.efficiency_g_per_w:.2f}")
        console.print(table)
        if (frame["voltage_fraction"] > 1.0 + 1e-9).any():
            console.print("[yellow]σ above 100 %: that speed is out of reach on this supply[/]")
        if json_path is not None:
            result.write_json(json_path)
            console.print(f"wrote {json_path}")
    except CopterlabError as e:
        typer.echo(str(e), err=True)
        raise typer.Exit(2) from None
