"""``copterlab frame``: the printable airframe of a build (docs/airframe.md)."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import app
from copterlab.design.builds import BUILD_HELP


@app.command()
def frame(
    build: Annotated[str | None, typer.Option(
        "--build", help=BUILD_HELP + " Default: the thesis's best by P, 32,1,37,20.")] = None,
    design_path: Annotated[Path | None, typer.Option(
        "--design", help="The build that this 'copterlab design --json' file chose.")] = None,
    by: Annotated[str | None, typer.Option(
        "--by", help="With --design: the objective whose pick to take.")] = None,
    rotors: Annotated[int | None, typer.Option("--rotors", help="Rotor count (default 4).")
                      ] = None,
    catalog: Annotated[Path | None, typer.Option(
        "--catalog", help="Catalog folder (default: the thesis catalog).")] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Folder for parts/*.stl and *.3mf, bom.csv, assembly.png, "
                      "exploded.png and frame.json.")] = None,
    layout: Annotated[str, typer.Option("--layout", help="x or +.")] = "x",
    arm_section: Annotated[str, typer.Option(
        "--arm-section", help="box (printed hollow arm) or tube (carbon tube between "
                              "printed root block and motor pad).")] = "box",
    material: Annotated[str, typer.Option(
        "--material", help="Printed material: petg, pla or cf-nylon.")] = "petg",
    clearance: Annotated[float, typer.Option(
        "--clearance", help="Gap between propeller tips, and tip to body, as a fraction "
                            "of D.")] = 0.10,
    infill: Annotated[float, typer.Option(
        "--infill", help="Infill fraction (thesis Table 29: 0.20 cubic).")] = 0.20,
) -> None:
    """Generate the printable airframe of a build: geometry sized from the propeller,
    structural checks, mass and inertia compared with the formula's (eqs 3.6, 3.7, 3.8,
    3.9), and with --out the files for making it."""
    from rich.console import Console
    from rich.markup import escape

    from copterlab.errors import CopterlabError

    console = Console()
    try:
        from dataclasses import replace

        from copterlab.airframe.build import frame_for_build
        from copterlab.airframe.geometry import FrameSpec
        from copterlab.catalog import load_catalog
        from copterlab.design.builds import resolve_build
        from copterlab.io import check_writable

        if out is not None:
            check_writable(out, folder=True)
        picked = resolve_build(build, design_path, by, rotors)
        ids = ({"rotors": 4 if rotors is None else rotors, "battery": 32, "esc": 1,
                "motor": 37, "propeller": 20} if picked is None else picked[0])
        spec = FrameSpec(layout=layout, arm_section=arm_section, material=material,
                         tip_clearance_ratio=clearance)
        spec = replace(spec, print_settings=replace(spec.print_settings, infill=infill))
        cat = load_catalog(catalog)
        fb = frame_for_build(cat, ids["battery"], ids["esc"], ids["motor"], ids["propeller"],
                             ids["rotors"], spec=spec)
        g = fb.geometry
        console.print(
            f"frame of build {ids['battery']},{ids['esc']},{ids['motor']},{ids['propeller']} "
            f"(n = {g.rotors}, {g.spec.layout}, D = {g.diameter_m * 1e3:.1f} mm), "
            f"{g.spec.material}, {g.arm_section['kind']} arms", highlight=False)
        console.print(
            f"  arm length R {g.arm_length_m * 1e3:.1f} mm (eq 3.6: "
            f"{fb.formula_arm_length_m * 1e3:.1f} mm); body "
            f"{' × '.join(f'{x * 1e3:.0f}' for x in g.body_outer_m)} mm", highlight=False)
        j = fb.frame.inertia_kg_m2
        console.print(
            f"  frame mass {fb.frame_mass_kg:.4f} kg (eqs 3.7, 3.8, 3.9: {fb.formula_mass_kg:.4f} "
            f"kg); frame inertia diag ({j[0, 0]:.3e}, {j[1, 1]:.3e}, {j[2, 2]:.3e}) kg·m²",
            highlight=False)
        jv = fb.vehicle.inertia_kg_m2
        console.print(
            f"  vehicle (frame + components) {fb.vehicle.mass_kg:.4f} kg, inertia diag "
            f"({jv[0, 0]:.3e}, {jv[1, 1]:.3e}, {jv[2, 2]:.3e}) kg·m², centre of mass "
            f"z = {fb.vehicle.centre_m[2] * 1e3:.1f} mm", highlight=False)
        for c in fb.checks:
            mark = "ok  " if c.passed else ("WARN" if c.severity == "warning" else "FAIL")
            console.print(f"  {mark} {c.name}: {c.value:.4g} {c.unit} (limit {c.limit:.4g}, "
                          f"margin {c.margin:+.0%}) {escape(c.note)}", highlight=False)
        hours = sum(p.print_time_s for p in fb.pieces) / 3600.0
        grams = sum(p.mass_kg for p in fb.pieces if p.piece.printed) * 1e3
        console.print(f"  {len(fb.pieces)} pieces, print estimate {hours:.1f} h and "
                      f"{grams:.0f} g of filament (an estimate from volume and slicing "
                      f"settings, not a slicer's)", highlight=False)
        console.print("[bold green]passes its checks[/]" if fb.passed
                      else "[bold red]fails a check[/]")
        if out is not None:
            from copterlab.airframe.writers import write_all

            files = write_all(fb, out)
            console.print(f"wrote {len(files['meshes'])} meshes, bom.csv, assembly.png, "
                          f"exploded.png, frame.json in {escape(str(out))}", highlight=False)
    except CopterlabError as e:
        typer.echo(str(e), err=True)
        raise typer.Exit(2) from None
