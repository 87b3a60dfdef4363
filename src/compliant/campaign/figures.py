"""Campaign figures: metrics against stiffness, one curve per controller (and per value of
the campaign's other axes, one line style each); a stability map, a row per curve."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..report import anatomy
from ..report.labels import axis_label, quantity

__all__ = ["plot_metrics", "plot_stability_map"]

_STYLES = ("-", "--", ":", "-.")
#: A curve or row of more points than this is drawn thinned, in buckets of equal width
#: on the (log) axis: ``DRAWN // 3`` for a curve, ``DRAWN`` for a row of markers (a
#: figure about 1000 pixels wide shows no more).
DRAWN = 4000


def _buckets(x: np.ndarray, count: int) -> list[np.ndarray]:
    """The indices of ``x`` (sorted, > 0: a log axis draws no other) in ``count`` buckets
    of equal width in ``log x``, the empty ones left out."""
    drawn = np.flatnonzero(x > 0)
    if len(drawn) == 0:
        return []
    log = np.log(x[drawn])
    edges = np.searchsorted(log, np.linspace(log[0], log[-1], count + 1)[1:-1], side="right")
    return [b for b in np.split(drawn, edges) if len(b)]


def _thinned(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A curve (``x`` sorted) of more than ``DRAWN`` points as each bucket's lowest and
    highest point and its first gap (NaN), in order: the line drawn looks the same at the
    figure's resolution, extremes and gaps included."""
    if len(x) <= DRAWN:
        return x, y
    kept = []
    for b in _buckets(x, DRAWN // 3):
        finite = np.isfinite(y[b])
        chosen = set() if finite.all() else {int(np.argmin(finite))}
        if finite.any():
            chosen |= {
                int(np.argmin(np.where(finite, y[b], np.inf))),
                int(np.argmax(np.where(finite, y[b], -np.inf))),
            }
        kept += [b[k] for k in sorted(chosen)]
    return x[kept], y[kept]


#: A stability map's marks: not stable (unstable, or undecided: ``judge`` is not True),
#: stable but not settled within the run (the force outside its 2 % band at the end: a slow
#: transient, a drift or a steady offset), settled.
UNSTABLE, UNSETTLED, SETTLED = 0, 1, 2
MARK_COLOURS = np.array(["tab:red", "gold", "tab:green"])


def _marked(group: pd.DataFrame, axis: str) -> tuple[np.ndarray, np.ndarray]:
    """A row's runs: ``(x, mark)`` (``UNSTABLE``, ``UNSETTLED``, ``SETTLED``); of more
    than ``DRAWN`` runs, one marker a bucket (at its middle run), its worst run's mark."""
    g = group if len(group) <= DRAWN else group.sort_values(axis)
    x = g[axis].to_numpy()
    settling = g["settling_time"] if "settling_time" in g else pd.Series(0.0, index=g.index)
    settled = np.isfinite(settling.to_numpy(dtype=float))  # results without it: all settled
    mark = np.where(g["stable"].to_numpy(), np.where(settled, SETTLED, UNSETTLED), UNSTABLE)
    if len(group) <= DRAWN:
        return x, mark
    buckets = _buckets(x, DRAWN)
    return np.array([x[b[len(b) // 2]] for b in buckets]), np.array(
        [mark[b].min() for b in buckets]
    )


def _logarithmic(values: pd.Series) -> bool:
    """Whether the axis is drawn on a log scale: numbers all > 0 (stiffness over decades);
    other numbers on a linear one, names (strings, booleans) one tick each."""
    numeric = pd.api.types.is_numeric_dtype(values) and not pd.api.types.is_bool_dtype(values)
    return numeric and bool((values > 0).all())


def _shown(value: object) -> str:
    """A value of an axis in a label: three significant digits for a number (a log grid's
    ``0.00615848`` is ``0.00616``), else as it is."""
    return f"{value:.3g}" if isinstance(value, int | float | np.number) else str(value)


def _value_said(quantity_said: str, value: object) -> str:
    """``name = value unit`` from a quantity's ``name (unit)``."""
    name, _, unit = quantity_said.partition(" (")
    return f"{name} = {_shown(value)} {unit[:-1]}".rstrip()


def _series(
    results: pd.DataFrame, others: tuple[str, ...], units: str
) -> list[tuple[str, int, int, pd.DataFrame]]:
    """``(label, controller index, style index, runs)`` for each controller and each
    combination of the values of ``others`` (the campaign's other axes)."""
    out = []
    for c, (controller, group) in enumerate(results.groupby("controller", sort=False)):
        if not others:
            out.append((str(controller), c, 0, group))
            continue
        for s, (values, runs) in enumerate(group.groupby(list(others), sort=True)):
            values = values if isinstance(values, tuple) else (values,)
            said = ", ".join(
                _value_said(quantity(k, units), v) for k, v in zip(others, values, strict=True)
            )
            out.append((f"{controller} ({said})", c, s, runs))
    return out


def plot_metrics(
    results: pd.DataFrame,
    axis: str,
    path: str | Path,
    *,
    title: str,
    units: str = "in, s, lbf",
    others: tuple[str, ...] = (),
) -> Path:
    """Settling time, overshoot, steady-state error and IAE against ``axis`` (log scale),
    unstable runs left out of the curves; or, for arm runs, the peak force, settling time,
    peak joint torque and ripple of the runs that settle (a first contact's peak is far
    above the 10 times the target that the stability criterion allows)."""
    series = _series(results, others, units)
    fig, axes = plt.subplots(2, 2, figsize=(10.0, 7.0), sharex=True)
    panels: tuple[tuple[str, str], ...] = (
        ("settling_time", "2% settling time (s)"),
        ("overshoot", "overshoot (%)"),
        ("steady_state_error", axis_label("steady-state error", "{F}", units)),
        ("iae", axis_label("IAE", "{F} s", units)),
    )
    if "peak_torque_ratio" in results:
        panels = (
            ("peak_force", axis_label("peak force", "{F}", units)),
            ("settling_time", "2% settling time (s)"),
            ("peak_torque_ratio", "peak joint torque (fraction of its limit)"),
            ("ripple", axis_label("ripple, last 20% (peak-to-peak)", "{F}", units)),
        )
    arm = "peak_torque_ratio" in results
    for (name, ylabel), ax in zip(panels, axes.flat, strict=True):
        for label, c, s, group in series:
            g = group.sort_values(axis)
            kept = np.isfinite(g["settling_time"]) if arm else g["stable"]
            y = np.where(kept, g[name], np.nan)
            ax.plot(*_thinned(g[axis].to_numpy(), y), _STYLES[s % 4], color=f"C{c}", label=label)
        if _logarithmic(results[axis]):
            ax.set_xscale("log")
        if name == "peak_force":
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(quantity(axis, units))
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"{title}: metrics of the {'settled' if arm else 'stable'} runs", fontsize=10)
    more = max(0, -(-len(series) // 3) - 2)  # legend rows beyond two
    fig.set_figheight(7.0 + 0.18 * more)
    fig.tight_layout(rect=(0, (0.49 + 0.25 * more) / (7.0 + 0.18 * more), 1, 1))
    anatomy.save(fig, path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_stability_map(
    results: pd.DataFrame,
    axis: str,
    path: str | Path,
    *,
    title: str,
    units: str = "in, s, lbf",
    others: tuple[str, ...] = (),
) -> Path:
    """Settled (green), stable but not settled within the run (yellow) and not stable
    (red: unstable or undecided) runs: controllers (and the values of ``others``) against
    ``axis``."""
    series = _series(results, others, units)
    fig, ax = plt.subplots(figsize=(9.0, 0.6 * len(series) + 1.6))
    for i, (_, _, _, g) in enumerate(series):
        x, mark = _marked(g, axis)
        ax.scatter(x, np.full(len(x), i), c=MARK_COLOURS[mark], s=12, marker="s")
    ax.set_yticks(range(len(series)), [label for label, *_ in series])
    if _logarithmic(results[axis]):
        ax.set_xscale("log")
    ax.set_xlabel(quantity(axis, units))
    ax.set_title(title, fontsize=10)
    marks = ("unstable or undecided", "stable, not settled at the end", "settled within 2 %")
    for colour, label in zip(MARK_COLOURS, marks, strict=True):
        ax.scatter([], [], c=colour, s=12, marker="s", label=label)
    fig.legend(loc="upper center", ncol=3, fontsize=8, frameon=False)  # over the whole width
    ax.grid(True, axis="x", which="both", alpha=0.3)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.3 / fig.get_figheight()))
    anatomy.save(fig, path, dpi=110)
    plt.close(fig)
    return Path(path)
