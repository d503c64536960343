"""``copterlab calibrate FILE``: fit motor, propeller and ESC throttle map to a thrust-stand
sweep and write them as catalog rows."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli import app
from copterlab.cli._stand import CommandMaxOption, CommandMinOption, StandAirDensityOption
from copterlab.physics.constants import SEA_LEVEL_AIR_DENSITY


@app.command()
def calibrate(
    files: Annotated[list[Path], typer.Argument(
        help="Thrust-stand sweep file(s): whitespace rcbenchmark text or an RCbenchmark/Tyto "
        "CSV export. Several sweeps of the same motor, propeller and ESC (e.g. at two supply "
        "voltages) are fitted together.")],
    voltage: Annotated[str | None, typer.Option(
        "--voltage", help="Supply voltage in V during the test, one value or one per file "
        "(comma-separated); needed for files without a voltage column.")] = None,
    kv: Annotated[float | None, typer.Option(
        "--kv", help="Motor K_V under load in rpm/V: fixes the motor constant instead of "
        "taking the highest command as full throttle.")] = None,
    esc_switching: Annotated[float | None, typer.Option(
        "--esc-switching", help="ESC switching-loss coefficient k_sw (P = k_sw·U_b·I_m); "
        "default: fitted when the supply voltage varies, else 0.")] = None,
    format: Annotated[str | None, typer.Option(
        "--format", help="rcbenchmark (whitespace, no header) or csv (named columns); "
        "default: detected.")] = None,
    diameter_in: Annotated[float | None, typer.Option(
        "--diameter-in", help="Propeller diameter in inches (default: from a DxP in the file "
        "name).")] = None,
    pitch_in: Annotated[float | None, typer.Option(
        "--pitch-in", help="Propeller pitch in inches (default: from the file name).")] = None,
    blades: Annotated[int, typer.Option("--blades", help="Propeller blades.")] = 2,
    air_density: StandAirDensityOption = SEA_LEVEL_AIR_DENSITY,
    command_min: CommandMinOption = 1000.0,
    command_max: CommandMaxOption = 2000.0,
    full_throttle_command: Annotated[float | None, typer.Option(
        "--full-throttle-command", help="Commands at or above this (µs) pass the full supply "
        "voltage; default: the highest command of the sweep.")] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Write a catalog folder: the base catalog plus the calibrated motor, "
        "ESC and propeller.")] = None,
    catalog: Annotated[Path | None, typer.Option(
        "--catalog", help="Base catalog for --out (default: the thesis catalog).")] = None,
    name: Annotated[str, typer.Option(
        "--name", help="Name stem of the catalog rows.")] = "calibrated",
    esc_resistance: Annotated[float, typer.Option(
        "--esc-resistance", help="Part of the fitted series resistance that is the ESC's, "
        "in ohm.")] = 0.0,
    motor_mass_kg: Annotated[float | None, typer.Option("--motor-mass-kg")] = None,
    motor_cost_usd: Annotated[float | None, typer.Option("--motor-cost-usd")] = None,
    propeller_mass_kg: Annotated[float | None, typer.Option("--propeller-mass-kg")] = None,
    propeller_cost_usd: Annotated[float | None, typer.Option("--propeller-cost-usd")] = None,
    esc_mass_kg: Annotated[float | None, typer.Option("--esc-mass-kg")] = None,
    esc_cost_usd: Annotated[float | None, typer.Option("--esc-cost-usd")] = None,
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="PNG of the fit.")] = Path("calibration.png"),
    no_plot: Annotated[bool, typer.Option("--no-plot", help="Do not write the plot.")] = False,
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the fit and its residuals as JSON to this file.")] = None,
) -> None:
    """Fit the motor's effective constants (K_V under load, resistance, no-load current),
    the propeller's C_T and C_M and the ESC's throttle-to-voltage map to a sweep."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    from copterlab.errors import CopterlabError

    console = Console()
    try:
        from copterlab.catalog.schema import MAX_BLADES, MIN_BLADES
        from copterlab.io import check_writable, write_json
        from copterlab.measured.catalog_rows import write_calibrated_catalog
        from copterlab.measured.motor_fit import calibrate as fit
        from copterlab.measured.thrust_stand import propeller_size_from_name, read_thrust_stand
        from copterlab.units import INCH

        if not MIN_BLADES <= blades <= MAX_BLADES:
            raise CopterlabError(f"--blades {blades}: a propeller has {MIN_BLADES} to "
                                 f"{MAX_BLADES} blades (the catalog's rule)")
        # the catalog-row options, checked even without --out (never silently unused)
        from copterlab.catalog.schema import SCHEMAS
        from copterlab.numbers import check_range

        for option, value, table, column in (
                ("--esc-resistance", esc_resistance, "escs", "resistance_ohm"),
                ("--motor-mass-kg", motor_mass_kg, "motors", "mass_kg"),
                ("--motor-cost-usd", motor_cost_usd, "motors", "cost_usd"),
                ("--propeller-mass-kg", propeller_mass_kg, "propellers", "mass_kg"),
                ("--propeller-cost-usd", propeller_cost_usd, "propellers", "cost_usd"),
                ("--esc-mass-kg", esc_mass_kg, "escs", "mass_kg"),
                ("--esc-cost-usd", esc_cost_usd, "escs", "cost_usd")):
            if value is not None:
                col = SCHEMAS[table].column(column)
                check_range(value, option, *col.plausible, col.unit)
        if out is not None:
            check_writable(out, folder=True)
        if plot is not None and not no_plot:
            check_writable(plot)
        if json_path is not None:
            check_writable(json_path)
        file = files[0]
        sweeps = [read_thrust_stand(f, format) for f in files]
        volts = None
        if voltage is not None:
            from copterlab.cli.bench import _floats

            volts = _floats(voltage, "voltage")
            if len(volts) == 1:
                volts = volts * len(files)
            elif len(volts) != len(files):
                raise CopterlabError(f"--voltage: {len(volts)} values for {len(files)} files; "
                                     f"give one, or one per file")
        size = propeller_size_from_name(str(file))
        if diameter_in is None or pitch_in is None:
            if size is None:
                raise CopterlabError(f"{file}: no DxP propeller size in the file name; give "
                                     f"--diameter-in and --pitch-in")
        d = diameter_in * INCH if diameter_in is not None else size[0]
        h = pitch_in * INCH if pitch_in is not None else size[1]
        cal = fit(sweeps if len(sweeps) > 1 else sweeps[0], d, h, volts, blades, air_density,
                  command_min, command_max, full_throttle_command, name, kv, esc_switching)
        m = cal.motor
        for sweep in sweeps:
            console.print(f"{sweep.source}: {len(sweep)} rows ({sweep.format}), "
                          f"{int(sweep.running.sum())} with the rotor turning, "
                          f"{'with' if sweep.has_torque else 'no'} torque, "
                          f"{'per-point' if sweep.voltage_v is not None else 'given'} "
                          f"voltage", highlight=False)
        if cal.excluded_lines:
            console.print(f"excluded rows: lines {', '.join(map(str, cal.excluded_lines))}",
                          highlight=False)
        for note in cal.notes:
            style = "yellow" if note.startswith("warning") else None
            console.print(note, style=style, highlight=False, markup=False)
        volts_used = cal.points.loc[cal.used, "supply_voltage_v"]
        volts_text = (f"{cal.supply_voltage_v:g} V" if volts_used.min() == volts_used.max()
                      else f"{volts_used.min():.3g}-{volts_used.max():.3g} V (mean "
                           f"{cal.supply_voltage_v:.3g} V)")
        t = Table(title=f"fit at {volts_text}, ρ = {air_density:g} kg/m³, "
                        f"{d / INCH:g}×{h / INCH:g} in", title_justify="left")
        t.add_column("quantity")
        t.add_column("value", justify="right")
        t.add_column("unit")
        for row in (
            (f"K_V under load 1/K_E (from {cal.kv_source})", f"{m.kv_rpm_per_v:.1f}",
             "rpm/V"),
            ("K_E = K_T", f"{m.back_emf_constant_v_s_rad:.6f}", "V·s/rad"),
            ("series resistance R_m + R_e", f"{1000 * m.resistance_ohm:.1f}", "mΩ"),
            ("no-load current I_m0", f"{m.no_load_current_a:.3f}", "A"),
            ("no-load torque K_T·I_m0", f"{1000 * cal.no_load_torque_nm:.3f}", "mN·m"),
            ("C_T (constant)", f"{cal.propeller.thrust_coeff:.5f}", "-"),
            ("C_M (constant) = C_P/2π" + ("" if cal.torque_measured else
                                          ", fitted from power"),
             f"{cal.propeller.torque_coeff:.6f}", "-"),
            ("ESC switching loss k_sw", f"{cal.esc_switching_coeff:.4f}", "-"),
            ("full-throttle command", f"{cal.full_throttle_command_us:g}", "µs"),
        ):
            t.add_row(*row)
        console.print(t)
        tm = Table(title="throttle map σ(u)", title_justify="left")
        tm.add_column("command [µs]", justify="right")
        tm.add_column("throttle u [%]", justify="right")
        tm.add_column("σ [%]", justify="right")
        for u, s in zip(cal.throttle_map.throttle, cal.throttle_map.voltage_fraction,
                        strict=True):
            tm.add_row(f"{command_min + u * (command_max - command_min):g}", f"{100 * u:.1f}",
                       f"{100 * s:.1f}")
        console.print(tm)
        res = Table(title="residuals per point at its own supply voltage U, model/measured − 1 "
                          "[%] (T thrust, I current; @ω at the measured speed, tab with the "
                          "C_T(ω), C_M(ω) table, @cmd through the throttle map)",
                    title_justify="left")
        for col in ("line", "µs", "U [V]", "rpm", "T@ω", "I@ω", "T@ω tab", "I@ω tab", "ω@cmd",
                    "T@cmd", "I@cmd"):
            res.add_column(Text(col), justify="right")
        for _, r in cal.points.iterrows():
            if r.excluded:
                res.add_row(str(r.line), f"{r.command_us:g}", f"{r.supply_voltage_v:.2f}",
                            f"{r.speed_rpm:.0f}", "excluded", r.excluded, *[""] * 5)
                continue
            res.add_row(str(r.line), f"{r.command_us:g}", f"{r.supply_voltage_v:.2f}",
                        f"{r.speed_rpm:.0f}",
                        *(f"{100 * r[c]:+.1f}" for c in (
                            "thrust_at_speed_error", "current_at_speed_error",
                            "thrust_at_speed_table_error", "current_at_speed_table_error",
                            "speed_at_command_error", "thrust_at_command_error",
                            "current_at_command_error")))
        console.print(res)
        rms = cal.rms_errors()
        console.print("RMS errors: " + ", ".join(f"{k.replace('_', ' ')} {100 * v:.1f} %"
                                                 for k, v in rms.items()), highlight=False)
        written = None
        if out is not None:
            written = write_calibrated_catalog(
                cal, out, catalog, name, esc_resistance, motor_mass_kg, motor_cost_usd,
                propeller_mass_kg, propeller_cost_usd, esc_mass_kg, esc_cost_usd)
            console.print(f"wrote catalog {written.directory}: motor id {written.motor_id} "
                          f"({written.motor_name!r}), ESC id {written.esc_id} "
                          f"({written.esc_name!r}), propeller id {written.propeller_id} "
                          f"({written.propeller_name!r})", highlight=False)
            if written.placeholders:
                console.print(f"[yellow]placeholders (not measured): "
                              f"{', '.join(written.placeholders)}[/]")
        if plot is not None and not no_plot:
            from copterlab.report.measured_plots import plot_calibration

            console.print(f"wrote {plot_calibration(cal, plot)}")
        if json_path is not None:
            doc = cal.summary()
            if written is not None:
                doc["catalog"] = str(written.directory)
                doc["catalog_ids"] = {"motor": written.motor_id, "esc": written.esc_id,
                                      "propeller": written.propeller_id}
            doc["points"] = cal.points.to_dict(orient="records")
            write_json(json_path, doc, default=float)
            console.print(f"wrote {json_path}")
    except CopterlabError as e:
        typer.echo(str(e), err=True)
        raise typer.Exit(2) from None
