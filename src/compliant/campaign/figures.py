"""Campaign figures: metrics against stiffness, one curve per controller; a stability map."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..report.labels import axis_label, quantity

__all__ = ["plot_metrics", "plot_stability_map"]


def plot_metrics(
    results: pd.DataFrame, axis: str, path: str | Path, *, title: str, units: str = "in, s, lbf"
) -> Path:
    """Settling time, overshoot, steady-state error and IAE against ``axis`` (log scale);
    unstable runs are left out of the curves."""
    fig, axes = plt.subplots(2, 2, figsize=(10.0, 7.0), sharex=True)
    panels = (
        ("settling_time", "2% settling time (s)"),
        ("overshoot", "overshoot (%)"),
        ("steady_state_error", axis_label("steady-state error", "{F}", units)),
        ("iae", axis_label("IAE", "{F} s", units)),
    )
    for (name, label), ax in zip(panels, axes.flat, strict=True):
        for controller, group in results.groupby("controller", sort=False):
            g = group.sort_values(axis)
            y = np.where(g["stable"], g[name], np.nan)
            ax.plot(g[axis], y, label=str(controller))
        ax.set_xscale("log")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(quantity(axis, units))
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"{title}: metrics of the stable runs", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return Path(path)


def plot_stability_map(
    results: pd.DataFrame, axis: str, path: str | Path, *, title: str, units: str = "in, s, lbf"
) -> Path:
    """Stable (green) and unstable (red) runs: controllers against ``axis``."""
    controllers = list(dict.fromkeys(results["controller"]))
    fig, ax = plt.subplots(figsize=(9.0, 0.6 * len(controllers) + 1.6))
    for i, controller in enumerate(controllers):
        g = results[results["controller"] == controller]
        ax.scatter(
            g[axis],
            np.full(len(g), i),
            c=np.where(g["stable"], "tab:green", "tab:red"),
            s=12,
            marker="s",
        )
    ax.set_yticks(range(len(controllers)), controllers)
    ax.set_xscale("log")
    ax.set_xlabel(quantity(axis, units))
    ax.set_title(f"{title} (green: stable, red: unstable)", fontsize=10)
    ax.grid(True, axis="x", which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return Path(path)
