"""PNG plots of one build's curves (hover endurance vs payload, vs batteries carried).

Matplotlib with the Agg backend; files are written atomically (temporary file in the
target folder, then rename).
"""

from __future__ import annotations

from pathlib import Path


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(7.0, 4.5), dpi=120)


def _save(fig, path) -> Path:
    from copterlab.io import save_figure

    return save_figure(fig, path, tight=False)


def _empty_note(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center")


def plot_endurance_vs_payload(curve, path) -> Path:
    """Hover endurance [min] against payload [kg] of a :class:`PayloadCurve` as a PNG.

    Points outside the hover limits (motor speed, ESC or battery current) are marked.
    """
    fig, ax = _figure()
    ax.plot(curve.payload_kg, curve.hover_endurance_min, "-", color="C0",
            label="hover endurance")
    outside = ~curve.within_limits
    if outside.any():
        ax.plot(curve.payload_kg[outside], curve.hover_endurance_min[outside], "x", color="C3",
                label="beyond a hover limit")
    if len(curve.payload_kg) <= 1:
        _empty_note(ax, "no payload capacity")
    ax.set_xlabel("payload [kg]")
    ax.set_ylabel("hover endurance [min]")
    ax.set_title(curve.title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def battery_curve_end(curve) -> str:
    """Why a :class:`BatteryCurve` ends where it does, in one line."""
    k = int(curve.batteries[-1]) if len(curve.batteries) else 0
    if curve.stop_reason == "cannot_hover":
        return (f"ends at {k}: with {k + 1} batteries the build cannot hover at full "
                f"throttle (thrust ≤ weight)")
    return f"ends at {k}: the largest number asked for (--max-batteries); not a limit"


def plot_endurance_vs_batteries(curve, path) -> Path:
    """Hover endurance [min] against batteries in parallel of a :class:`BatteryCurve`."""
    fig, ax = _figure()
    if len(curve.batteries):
        ax.plot(curve.batteries, curve.hover_endurance_min, "o-", color="C0",
                label="hover endurance")
        bad = ~curve.feasible
        if bad.any():
            ax.plot(curve.batteries[bad], curve.hover_endurance_min[bad], "x", color="C3",
                    markersize=10, label="infeasible")
        from matplotlib.ticker import MaxNLocator

        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.legend(loc="best", fontsize=8)
        ax.text(0.02, 0.02, battery_curve_end(curve), transform=ax.transAxes, fontsize=8,
                ha="left", va="bottom", color="0.3")
    else:
        _empty_note(ax, "the build cannot hover with one battery")
    ax.set_xlabel("batteries carried in parallel [-]")
    ax.set_ylabel("hover endurance [min]")
    ax.set_title(curve.title, fontsize=9)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)
