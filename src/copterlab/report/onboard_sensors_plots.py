"""Plots of the onboard sensor chain: estimated against true roll and pitch, and their
errors. PNG, matplotlib with the Agg backend, written atomically."""

from __future__ import annotations

from pathlib import Path

from copterlab.io import save_figure


def _save(fig, path) -> Path:
    return save_figure(fig, path, dpi=110)


def plot_sensor_chain(results: dict, path, title: str = "") -> Path:
    """Roll and pitch, true and estimated, and the estimation errors, for one or more
    :class:`~copterlab.onboard.sim.synthetic.ChainResult` (keyed by estimator name).

    Returns
    -------
    Path
        The PNG written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from copterlab.units import DEG

    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    first = next(iter(results.values()))
    for i, name in enumerate(("roll", "pitch")):
        axes[i].plot(first.time_s, first.euler_true[:, i] / DEG, "k-", lw=1.5,
                     label=f"{name} true")
    for label, r in results.items():
        for i, name in enumerate(("roll", "pitch")):
            axes[i].plot(r.time_s, r.euler_est[:, i] / DEG, lw=0.9,
                         label=f"{name} {label} (RMS error {getattr(r, name + '_rms_deg'):.2f}°)")
            axes[2].plot(r.time_s, (r.euler_est[:, i] - r.euler_true[:, i]) / DEG, lw=0.8,
                         label=f"{name} error, {label}")
    for ax, ylabel in zip(axes, ("roll φ [°]", "pitch θ [°]", "error [°]"), strict=True):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    out = _save(fig, Path(path))
    plt.close(fig)
    return out
