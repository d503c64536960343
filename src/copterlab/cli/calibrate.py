"""``copterlab calibrate FILE``: fit motor, propeller and ESC throttle map to a thrust-stand
sweep and write them as catalog rows."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import app
from copterlab.cli._command import comma_floats, command, options
from copterlab.cli._stand import CommandMaxOption, CommandMinOption, StandAirDensityOption
from copterlab.physics.constants import SEA_LEVEL_AIR_DENSITY


@options
class CalibrateOptions:
    files: Annotated[list[Path], typer.Argument(
        help="Thrust-stand sweep file(s): whitespace rcbenchmark text or an RCbenchmark/Tyto "
        "CSV export. Several sweeps of the same motor, propeller and ESC (e.g. at two supply "
        "voltages) are fitted together.")]
    voltage: Annotated[str | None, typer.Option(
        "--voltage", help="Supply voltage in V during the test, one value or one per file "
        "(comma-separated); needed for files without a voltage column.")] = None
    kv: Annotated[float | None, typer.Option(
        "--kv", help="Motor K_V under load in rpm/V: fixes the motor constant instead of "
        "taking the highest command as full throttle.")] = None
    esc_switching: Annotated[float | None, typer.Option(
        "--esc-switching", help="ESC switching-loss coefficient k_sw (P = k_sw·U_b·I_m); "
        "default: fitted when the supply voltage varies, else 0.")] = None
    format: Annotated[str | None, typer.Option(
        "--format", help="rcbenchmark (whitespace, no header) or csv (named columns); "
        "default: detected.")] = None
    diameter_in: Annotated[float | None, typer.Option(
        "--diameter-in", help="Propeller diameter in inches (default: from a DxP in the file "
        "name).")] = None
    pitch_in: Annotated[float | None, typer.Option(
        "--pitch-in", help="Propeller pitch in inches (default: from the file name).")] = None
    blades: Annotated[int, typer.Option("--blades", help="Propeller blades.")] = 2
    air_density: StandAirDensityOption = SEA_LEVEL_AIR_DENSITY
    command_min: CommandMinOption = 1000.0
    command_max: CommandMaxOption = 2000.0
    full_throttle_command: Annotated[float | None, typer.Option(
        "--full-throttle-command", help="Commands at or above this (µs) pass the full supply "
        "voltage; default: the highest command of the sweep.")] = None
    out: Annotated[Path | None, typer.Option(
        "--out", help="Write a catalog folder: the base catalog plus the calibrated motor, "
        "ESC and propeller.")] = None
    catalog: Annotated[Path | None, typer.Option(
        "--catalog", help="Base catalog for --out (default: the thesis catalog).")] = None
    name: Annotated[str, typer.Option(
        "--name", help="Name stem of the catalog rows.")] = "calibrated"
    esc_resistance: Annotated[float, typer.Option(
        "--esc-resistance", help="Part of the fitted series resistance that is the ESC's, "
        "in ohm.")] = 0.0
    motor_mass_kg: Annotated[float | None, typer.Option("--motor-mass-kg")] = None
    motor_cost_usd: Annotated[float | None, typer.Option("--motor-cost-usd")] = None
    propeller_mass_kg: Annotated[float | None, typer.Option("--propeller-mass-kg")] = None
    propeller_cost_usd: Annotated[float | None, typer.Option("--propeller-cost-usd")] = None
    esc_mass_kg: Annotated[float | None, typer.Option("--esc-mass-kg")] = None
    esc_cost_usd: Annotated[float | None, typer.Option("--esc-cost-usd")] = None
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="PNG of the fit.")] = Path("calibration.png")
    no_plot: Annotated[bool, typer.Option("--no-plot", help="Do not write the plot.")] = False
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the fit and its residuals as JSON to this file.")] = None


_ROW_OPTIONS = (("--esc-resistance", "esc_resistance", "escs", "resistance_ohm"),
                ("--motor-mass-kg", "motor_mass_kg", "motors", "mass_kg"),
                ("--motor-cost-usd", "motor_cost_usd", "motors", "cost_usd"),
                ("--propeller-mass-kg", "propeller_mass_kg", "propellers", "mass_kg"),
                ("--propeller-cost-usd", "propeller_cost_usd", "propellers", "cost_usd"),
                ("--esc-mass-kg", "esc_mass_kg", "escs", "mass_kg"),
                ("--esc-cost-usd", "esc_cost_usd", "escs", "cost_usd"))
"""The catalog-row options: (option, field, catalog table, column of its plausible range)."""


@command(app, CalibrateOptions)
def calibrate(o: CalibrateOptions) -> None:
    """Fit the motor's effective constants (K_V under load, resistance, no-load current),
    the propeller's C_T and C_M and the ESC's throttle-to-voltage map to a sweep."""
    from rich.console import Console

    from copterlab.cli._command import check_outputs
    from copterlab.measured.motor_fit import calibrate as fit
    from copterlab.measured.thrust_stand import read_thrust_stand

    console = Console()
    _check_row_options(o)
    plot = None if o.no_plot else o.plot
    check_outputs((o.out, True), (plot, False), (o.json_path, False))
    sweeps = [read_thrust_stand(f, o.format) for f in o.files]
    volts = _voltages(o)
    d, h = _propeller_size(o)
    cal = fit(sweeps if len(sweeps) > 1 else sweeps[0], d, h, volts, o.blades,
              o.air_density, o.command_min, o.command_max, o.full_throttle_command, o.name,
              o.kv, o.esc_switching)
    _print_inputs(console, sweeps, cal)
    console.print(_fit_table(cal, o.air_density, d, h))
    console.print(_throttle_table(cal, o.command_min, o.command_max))
    console.print(_residual_table(cal))
    rms = cal.rms_errors()
    console.print("RMS errors: " + ", ".join(f"{k.replace('_', ' ')} {100 * v:.1f} %"
                                             for k, v in rms.items()), highlight=False)
    written = None if o.out is None else _write_catalog(console, o, cal)
    if plot is not None:
        from copterlab.report.measured_plots import plot_calibration

        console.print(f"wrote {plot_calibration(cal, plot)}")
    if o.json_path is not None:
        _write_json(o.json_path, cal, written)
        console.print(f"wrote {o.json_path}")


def _check_row_options(o: CalibrateOptions) -> None:
    """--blades and the catalog-row options, checked even without --out (never silently
    unused)."""
    from copterlab.catalog.schema import MAX_BLADES, MIN_BLADES, SCHEMAS
    from copterlab.errors import CopterlabError
    from copterlab.numbers import check_range

    if not MIN_BLADES <= o.blades <= MAX_BLADES:
        raise CopterlabError(f"--blades {o.blades}: a propeller has {MIN_BLADES} to "
                             f"{MAX_BLADES} blades (the catalog's rule)")
    for option, field, table, column in _ROW_OPTIONS:
        value = getattr(o, field)
        if value is not None:
            col = SCHEMAS[table].column(column)
            check_range(value, option, *col.plausible, col.unit)


def _voltages(o: CalibrateOptions) -> list[float] | None:
    """--voltage: one supply voltage per file (None: from the files)."""
    from copterlab.errors import CopterlabError

    if o.voltage is None:
        return None
    volts = comma_floats(o.voltage, "voltage")
    if len(volts) == 1:
        return volts * len(o.files)
    if len(volts) != len(o.files):
        raise CopterlabError(f"--voltage: {len(volts)} values for {len(o.files)} files; "
                             f"give one, or one per file")
    return volts


def _propeller_size(o: CalibrateOptions) -> tuple[float, float]:
    """(D, H) [m] from --diameter-in/--pitch-in or the first file's name."""
    from copterlab.errors import CopterlabError
    from copterlab.measured.thrust_stand import propeller_size_from_name
    from copterlab.units import INCH

    file = o.files[0]
    size = propeller_size_from_name(str(file))
    if (o.diameter_in is None or o.pitch_in is None) and size is None:
        raise CopterlabError(f"{file}: no DxP propeller size in the file name; give "
                             f"--diameter-in and --pitch-in")
    d = o.diameter_in * INCH if o.diameter_in is not None else size[0]
    h = o.pitch_in * INCH if o.pitch_in is not None else size[1]
    return d, h


def _print_inputs(console, sweeps, cal) -> None:
    """One line per sweep, the excluded rows and the fit's notes."""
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


def _fit_table(cal, air_density: float, d: float, h: float):
    from rich.table import Table

    from copterlab.units import INCH

    m = cal.motor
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
        (f"K_V under load 1/K_E (from {cal.kv_source})", f"{m.kv_rpm_per_v:.1f}", "rpm/V"),
        ("K_E = K_T", f"{m.back_emf_constant_v_s_rad:.6f}", "V·s/rad"),
        ("series resistance R_m + R_e", f"{1000 * m.resistance_ohm:.1f}", "mΩ"),
        ("no-load current I_m0", f"{m.no_load_current_a:.3f}", "A"),
        ("no-load torque K_T·I_m0", f"{1000 * cal.no_load_torque_nm:.3f}", "mN·m"),
        ("C_T (constant)", f"{cal.propeller.thrust_coeff:.5f}", "-"),
        ("C_M (constant) = C_P/2π" + ("" if cal.torque_measured else ", fitted from power"),
         f"{cal.propeller.torque_coeff:.6f}", "-"),
        ("ESC switching loss k_sw", f"{cal.esc_switching_coeff:.4f}", "-"),
        ("full-throttle command", f"{cal.full_throttle_command_us:g}", "µs"),
    ):
        t.add_row(*row)
    return t


def _throttle_table(cal, command_min: float, command_max: float):
    from rich.table import Table

    tm = Table(title="throttle map σ(u)", title_justify="left")
    tm.add_column("command [µs]", justify="right")
    tm.add_column("throttle u [%]", justify="right")
    tm.add_column("σ [%]", justify="right")
    for u, s in zip(cal.throttle_map.throttle, cal.throttle_map.voltage_fraction, strict=True):
        tm.add_row(f"{command_min + u * (command_max - command_min):g}", f"{100 * u:.1f}",
                   f"{100 * s:.1f}")
    return tm


_RESIDUALS = ("thrust_at_speed_error", "current_at_speed_error", "thrust_at_speed_table_error",
              "current_at_speed_table_error", "speed_at_command_error",
              "thrust_at_command_error", "current_at_command_error")


def _residual_table(cal):
    from rich.table import Table
    from rich.text import Text

    res = Table(title="residuals per point at its own supply voltage U, model/measured − 1 "
                      "[%] (T thrust, I current; @ω at the measured speed, tab with the "
                      "C_T(ω), C_M(ω) table, @cmd through the throttle map)",
                title_justify="left")
    for col in ("line", "µs", "U [V]", "rpm", "T@ω", "I@ω", "T@ω tab", "I@ω tab", "ω@cmd",
                "T@cmd", "I@cmd"):
        res.add_column(Text(col), justify="right")
    for _, r in cal.points.iterrows():
        head = (str(r.line), f"{r.command_us:g}", f"{r.supply_voltage_v:.2f}",
                f"{r.speed_rpm:.0f}")
        if r.excluded:
            res.add_row(*head, "excluded", r.excluded, *[""] * 5)
        else:
            res.add_row(*head, *(f"{100 * r[c]:+.1f}" for c in _RESIDUALS))
    return res


def _write_catalog(console, o: CalibrateOptions, cal):
    """--out: the base catalog plus the calibrated rows."""
    from copterlab.measured.catalog_rows import CatalogRowValues, write_calibrated_catalog

    written = write_calibrated_catalog(cal, o.out, o.catalog, o.name, CatalogRowValues(
        o.esc_resistance, o.motor_mass_kg, o.motor_cost_usd, o.propeller_mass_kg,
        o.propeller_cost_usd, o.esc_mass_kg, o.esc_cost_usd))
    console.print(f"wrote catalog {written.directory}: motor id {written.motor_id} "
                  f"({written.motor_name!r}), ESC id {written.esc_id} "
                  f"({written.esc_name!r}), propeller id {written.propeller_id} "
                  f"({written.propeller_name!r})", highlight=False)
    if written.placeholders:
        console.print(f"[yellow]placeholders (not measured): "
                      f"{', '.join(written.placeholders)}[/]")
    return written


def _write_json(path: Path, cal, written) -> None:
    from copterlab.io import write_json

    doc = cal.summary()
    if written is not None:
        doc["catalog"] = str(written.directory)
        doc["catalog_ids"] = {"motor": written.motor_id, "esc": written.esc_id,
                              "propeller": written.propeller_id}
    doc["points"] = cal.points.to_dict(orient="records")
    write_json(path, doc, default=float)
