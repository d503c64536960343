"""Plots of a simulated delivery mission: the path, altitude, battery voltage and state of
charge against time. PNG files, matplotlib with the Agg backend, written atomically."""

from __future__ import annotations

from pathlib import Path

from copterlab.io import save_figure


def _save(fig, path) -> Path:
    return save_figure(fig, path, dpi=110)


def _phase_lines(ax, result, label: bool = False):
    """Thin vertical lines at the phase starts; ``label``: the phase names above the axis,
    centred on each phase."""
    from matplotlib.transforms import blended_transform_factory

    end = result.flight_time_s
    for p in result.plan.phases[1:]:
        if p.start_s <= end:
            ax.axvline(p.start_s, color="0.8", lw=0.8, zorder=0)
    if not label:
        return
    above = blended_transform_factory(ax.transData, ax.transAxes)
    for q, p in enumerate(result.plan.phases):
        if p.start_s > end:
            continue
        mid = 0.5 * (p.start_s + min(p.end_s, end))
        ax.text(mid, 1.02 + 0.07 * (q % 2), p.name.replace("_", " "), transform=above,
                ha="center", va="bottom", fontsize=7, color="0.3", clip_on=False)


def _legend_outside(ax, *axes):
    """One legend for ``ax`` (and its twins) to the right of the axes, off the curves."""
    handles, labels = [], []
    for a in (ax, *axes):
        h, lab = a.get_legend_handles_labels()
        handles += h
        labels += lab
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.12 if axes else 1.01, 1.0),
              fontsize=8, borderaxespad=0.0)


def plot_mission(result, directory, prefix: str = "mission") -> list[Path]:
    """Write the figures of a :class:`~copterlab.mission.simulate.MissionResult`.

    Files (in ``directory``): ``{prefix}_path.png`` (ground track, east/north, with home,
    destination and where the flight ended) and ``{prefix}_timeseries.png`` (altitude
    against its reference; the battery's open-circuit voltage U_oc(SoC), terminal voltage and
    the nominal U_b, with the current; state of charge with the minimum-charge line; against
    time; thin vertical lines mark the phases).

    Returns
    -------
    list of Path
    """
    import textwrap

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory = Path(directory)
    title = result.build_label + "\n" + "\n".join(textwrap.wrap(result.reason, 80))
    spec = result.plan.spec
    paths = []

    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(result.reference_position_e[:, 0], result.reference_position_e[:, 1], "--",
            color="0.5", label="planned path")
    ax.plot(result.position_e[:, 0], result.position_e[:, 1], label="flown path")
    dest = spec.destination_e
    ax.plot([0.0], [0.0], "ks", label="home")
    ax.plot([dest[0]], [dest[1]], "g^", label="destination (release)")
    ax.plot([result.exit_position_e[0]], [result.exit_position_e[1]], "rx", ms=10,
            label=f"end: {result.status.value}")
    w = spec.wind_e
    if w[0] or w[1]:
        ax.annotate("", xy=(0.12 + 0.06 * w[0] / max(abs(w[0]), abs(w[1])),
                            0.88 + 0.06 * w[1] / max(abs(w[0]), abs(w[1]))),
                    xytext=(0.12, 0.88), xycoords="axes fraction",
                    arrowprops={"arrowstyle": "->"})
        ax.text(0.05, 0.95, f"wind {(w[0]**2 + w[1]**2) ** 0.5:.1f} m/s",
                transform=ax.transAxes, fontsize=8)
    ax.set_xlabel("east x [m]")
    ax.set_ylabel("north y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    paths.append(_save(fig, directory / f"{prefix}_path.png"))
    plt.close(fig)

    t = result.time_s
    fig, axes = plt.subplots(3, 1, figsize=(11, 9.5), sharex=True, layout="constrained")
    ax = axes[0]
    ax.plot(t, result.reference_position_e[:, 2], "--", color="0.5", label="reference")
    ax.plot(t, result.position_e[:, 2], label="altitude")
    ax.set_ylabel("altitude z (up) [m]")
    _legend_outside(ax)
    ax = axes[1]
    if result.open_circuit_series_v is not None:
        ax.plot(t, result.open_circuit_series_v, color="tab:green", ls="--", lw=1.0,
                label=("open-circuit U_oc(SoC)\n(LiPo charge curve)" if result.voltage_curve
                       else "open-circuit U_oc = U_b\n(constant, thesis battery)"))
    ax.plot(t, result.terminal_voltage_v, color="tab:blue",
            label="terminal U_t = U_oc − R_b·I_b")
    if result.open_circuit_voltage_v is not None and (result.voltage_curve
                                                      or result.open_circuit_series_v is None):
        ax.axhline(result.open_circuit_voltage_v, color="0.5", ls=":", lw=1.0,
                   label=f"nominal U_b = {result.open_circuit_voltage_v:g} V")
    ax.set_ylabel("battery voltage [V]")
    ax2 = ax.twinx()
    ax2.plot(t, result.battery_current_a, color="tab:orange", lw=0.8,
             label="current I_b")
    ax2.set_ylabel("battery current [A]")
    _legend_outside(ax, ax2)
    ax = axes[2]
    ax.plot(t, 100.0 * result.state_of_charge, label="state of charge")
    bmcf = result.min_charge_fraction
    ax.axhline(100.0 * bmcf, color="r", ls=":", label="minimum charge (BMCF)")
    ax.set_ylabel("state of charge [%]")
    ax.set_xlabel("time [s]")
    _legend_outside(ax)
    for q, ax in enumerate(axes):
        _phase_lines(ax, result, label=q == 0)
        ax.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=9)
    paths.append(_save(fig, directory / f"{prefix}_timeseries.png"))
    plt.close(fig)
    return paths
