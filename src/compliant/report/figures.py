"""Figures from recorded runs (matplotlib, Agg backend: the library never opens a window)."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..models import MM_PER_IN
from ..sim import Result
from . import anatomy
from .labels import axis_label, signal_label
from .labels import title as wrap

__all__ = [
    "plot_adaptive_pid",
    "plot_compare",
    "plot_force",
    "plot_gains",
    "plot_proximity",
    "plot_root_locus",
    "plot_run",
    "plot_sampled_limit",
    "plot_torques",
    "plot_tracking",
    "stiffness_changes",
    "write_analysis_figures",
]


def _units(result: Result) -> str:
    return str(result.meta.get("units", ""))


def stiffness_changes(result: Result) -> list[tuple[float, float, float]]:
    """``(t, k_e before, k_e after)`` for each sample where the stiffness changes."""
    k_e, t = result["k_e"], result.t
    idx = np.flatnonzero(np.diff(k_e)) + 1
    return [(float(t[i]), float(k_e[i - 1]), float(k_e[i])) for i in idx]


def _mark_changes(ax: Any, result: Result) -> None:
    for t, before, after in stiffness_changes(result):
        ax.axvline(t, color="0.5", linestyle=":", linewidth=1.0)
        ax.annotate(
            f"$k_e$: {before:g} → {after:g}",
            xy=(t, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(4, -12),
            textcoords="offset points",
            fontsize=8,
            color="0.35",
        )


def _save(fig: Any, path: str | Path) -> Path:
    """Write the figure with nothing clipped (titles and legends outside included)."""
    path = Path(path)
    fig.tight_layout()
    anatomy.save(fig, path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_force(
    result: Result,
    path: str | Path,
    *,
    title: str,
    target_label: str,
    label: str = "$F$ (contact force)",
    others: Sequence[tuple[str, Result]] = (),
) -> Path:
    """Contact force ``F`` against its setpoint or target, stiffness changes marked.

    ``others``: ``(label, run)`` pairs drawn beneath, e.g. the one-axis curve under the arm's.
    """
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    ax.plot(result.t, result["F_target"], color="tab:orange", linestyle="--", label=target_label)
    for other_label, other in others:
        ax.plot(other.t, other["F"], color="tab:blue", alpha=0.7, label=other_label)
    ax.plot(result.t, result["F"], color="k" if others else "tab:blue", label=label)
    _mark_changes(ax, result)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(axis_label("force", "{F}", _units(result)))
    ax.set_title(wrap(title), fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def plot_gains(
    result: Result,
    path: str | Path,
    *,
    title: str,
    names: Sequence[str],
    expected: dict[str, list[tuple[float, float, float, str]]] | None = None,
) -> Path:
    """One panel per adapted gain; ``expected[name]``: ``(t0, t1, value, label)`` segments,
    each drawn in its own style. Legends stand beside the panels, off the data."""
    units = _units(result)
    fig, axes = plt.subplots(len(names), 1, figsize=(7.6, 2.4 + 1.6 * len(names)), sharex=True)
    axes = np.atleast_1d(axes)
    styles = (("k", "--"), ("tab:purple", "-."), ("tab:brown", ":"))
    for ax, name in zip(axes, names, strict=True):
        label = signal_label(name, units)
        ax.plot(result.t, result[name], color="tab:green", label=label.split(" (")[0])
        segments = (expected or {}).get(name, [])
        for (t0, t1, value, text), (colour, style) in zip(segments, styles, strict=False):
            ax.hlines(value, t0, t1, colors=colour, linestyles=style, linewidth=1.2, label=text)
        _mark_changes(ax, result)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    axes[0].set_title(wrap(title), fontsize=10)
    axes[-1].set_xlabel("time (s)")
    return _save(fig, path)


#: The uniform law's estimated and scheduled stiffness (docs/uniformity.md).
_STIFFNESS = ("k_e_hat", "k_s")


def _plot_stiffness(ax: Any, result: Result, units: str) -> None:
    """The surface's true stiffness, its estimate and the scheduled one, on a log axis."""
    ax.semilogy(result.t, result["k_e"], ":", color="black", label="true $k_e$")
    estimate = np.where(result["k_e_hat"] > 0, result["k_e_hat"], np.nan)
    ax.semilogy(result.t, estimate, color="tab:green", label=r"estimate $\hat k_e$")
    ax.semilogy(result.t, result["k_s"], "--", color="tab:red", label="scheduled $k_s$ (U2)")
    ax.set_ylabel(axis_label("stiffness", "{F}/{L}", units))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)


def plot_run(result: Result, path: str | Path, *, title: str) -> Path:
    """The figure ``compliant run`` writes: force against target, and any adapted gains."""
    gains, units = result.gains, _units(result)
    stiffness = all(name in gains for name in _STIFFNESS)  # (U2): one log panel
    if stiffness:
        gains = [name for name in gains if name not in _STIFFNESS] + ["k_s"]
    fig, axes = plt.subplots(1 + len(gains), 1, figsize=(7.6, 3.2 + 1.8 * len(gains)), sharex=True)
    axes = np.atleast_1d(axes)
    target = "setpoint $F_r$" if result.meta.get("mode") == "admittance" else "target"
    if "F_m" in result.columns:
        target = "target $F_m$ (62)"
    axes[0].plot(result.t, result["F_target"], "--", color="tab:orange", label=target)
    axes[0].plot(result.t, result["F"], color="tab:blue", label="contact force $F$")
    axes[0].set_ylabel(axis_label("force", "{F}", units))
    axes[0].set_title(wrap(title), fontsize=10)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    for ax, name in zip(axes[1:], gains, strict=True):
        if stiffness and name == "k_s":
            _plot_stiffness(ax, result, units)
            continue
        ax.plot(result.t, result[name], color="tab:green")
        ax.set_ylabel(signal_label(name, units))
    for ax in axes:
        _mark_changes(ax, result)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    return _save(fig, path)


def plot_adaptive_pid(
    cases: Sequence[tuple[float, Result]], path: str | Path, *, title: str
) -> Path:
    """Force error ``e`` against the reference-model error ``e_m`` (17), one colour per ``k_e``."""
    fig, (ax, ax_d) = plt.subplots(2, 1, figsize=(7.0, 5.4), sharex=True)
    for (k_e, result), colour in zip(
        cases, plt.cm.viridis(np.linspace(0.0, 0.85, len(cases))), strict=True
    ):
        rms = float(np.sqrt(np.mean((result["e"] - result["e_m"]) ** 2)))
        ax.plot(result.t, result["e"], color=colour, label=f"$e$, $k_e$ = {k_e:g} lb/in")
        ax_d.plot(
            result.t,
            result["e"] - result["e_m"],
            color=colour,
            label=f"$k_e$ = {k_e:g}: RMS {rms:.3f} lb",
        )
    ax.plot(
        cases[0][1].t, cases[0][1]["e_m"], "k--", linewidth=1.0, label="$e_m$ (reference model)"
    )
    ax.set_ylabel("force error (lb)")
    ax.set_title(wrap(title), fontsize=10)
    ax.legend(fontsize=8)
    ax_d.set_ylabel("$e - e_m$ (lb)")
    ax_d.set_xlabel("time (s)")
    ax_d.legend(fontsize=8)
    for a in (ax, ax_d):
        a.grid(True, alpha=0.3)
    return _save(fig, path)


def plot_root_locus(locus: Any, path: str | Path, *, title: str) -> Path:
    """Closed-loop poles over ``k_e`` (colour: log10 k_e), as the paper's Figures 8, 10, 13.

    Open-loop poles (``k_e -> 0``) as crosses, zeros (``k_e -> inf``) as circles, the
    asymptotes dashed from their centre.
    """
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    colour = np.repeat(np.log10(locus.k_e)[:, None], locus.loci.shape[1], axis=1)
    points = ax.scatter(locus.loci.real, locus.loci.imag, c=colour, s=4, cmap="viridis")
    fig.colorbar(points, ax=ax, label=r"$\log_{10} k_e$")
    ax.plot(
        locus.open_loop_poles.real,
        locus.open_loop_poles.imag,
        "kx",
        markersize=8,
        label="poles at $k_e \\to 0$",
    )
    if len(locus.zeros):
        ax.plot(
            locus.zeros.real,
            locus.zeros.imag,
            "ko",
            mfc="none",
            markersize=8,
            label="zeros ($k_e \\to \\infty$)",
        )
    ends = np.concatenate([locus.open_loop_poles, locus.zeros, [locus.centre or 0.0]])
    reach = 2.5 * max(float(np.max(np.abs(ends))), 1.0)  # the region where the locus turns
    if locus.centre is not None:
        angles = ", ".join(f"{a:g}°" for a in locus.angles)
        for angle in locus.angles:
            direction = np.exp(1j * np.deg2rad(angle))
            end = locus.centre + 3 * reach * direction
            ax.plot([locus.centre, end.real], [0.0, end.imag], "--", color="tab:red", lw=0.8)
        ax.plot(
            [],
            [],
            "--",
            color="tab:red",
            label=f"asymptotes {angles} through {locus.centre:.3g}",
        )
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xlim(-1.2 * reach, 0.6 * reach)
    ax.set_ylim(-reach, reach)
    ax.set_xlabel("Re s (1/s)")
    ax.set_ylabel("Im s (1/s)")
    ax.set_title(wrap(title, 70), fontsize=10)
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(True, alpha=0.3)
    return _save(fig, path)


def plot_sampled_limit(
    periods: np.ndarray,
    limits: list[float | None],
    continuous: float | None,
    path: str | Path,
    *,
    title: str,
    units: str = "in, s, lbf",
) -> Path:
    """``k_e,max`` of the sampled loop against the control period, beside the continuous one."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    values = np.array([np.nan if v is None else v for v in limits], dtype=float)
    ax.loglog(periods, values, "o-", color="tab:blue", ms=3, label="$k_{e,max}$ sampled")
    if continuous is not None:
        ax.axhline(continuous, color="tab:orange", ls="--", label="$k_{e,max}$ continuous")
    ax.set_xlabel("control period T (s)")
    ax.set_ylabel(axis_label("$k_{e,max}$", "{F}/{L}", units))
    ax.set_title(wrap(title, 70), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_tracking(results: dict[str, Result], path: str | Path, *, title: str) -> Path:
    """Tangent tracking error (in) and orientation error (degrees) of arm runs."""
    fig, (ax, ax_o) = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True)
    for name, r in results.items():
        ax.plot(r.t, r["s_error"], label=name)
        ax_o.plot(r.t, r["orientation_error"], label=name)
    ax.set_ylabel("tangent error $x - x_r$ (in)")
    ax_o.set_ylabel("orientation error (deg)")
    ax_o.set_xlabel("time (s)")
    ax.set_title(wrap(title), fontsize=10)
    for a in (ax, ax_o):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    return _save(fig, path)


def plot_torques(result: Result, limits: Sequence[float], path: str | Path, *, title: str) -> Path:
    """Each joint's torque as a fraction of its limit (the dashed lines at +/-1)."""
    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    for i, limit in enumerate(limits):
        ax.plot(result.t, result[f"tau_{i + 1}"] / limit, label=f"joint {i + 1} ({limit:g} N m)")
    ax.axhline(1.0, color="tab:red", linestyle="--", linewidth=1.0)
    ax.axhline(-1.0, color="tab:red", linestyle="--", linewidth=1.0)
    _mark_changes(ax, result)
    ax.set_ylim(-1.1, 1.1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("torque / its limit (1)")
    ax.set_title(wrap(title), fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=4, loc="lower center")
    return _save(fig, path)


def plot_proximity(result: Result, path: str | Path, *, title: str, margin: float = 0.0) -> Path:
    """Proximity control: the path against the surface, distance or clearance, ``F_v``.

    The sensed surface (follow: ``x`` plus the distance) or the object's real surface
    (avoid: ``x`` plus the clearance) along the normal at each sample, and for avoidance
    the fictitious surface ``margin`` (in) before it.
    """
    follow = "distance" in result.columns
    if follow:
        surface, fictitious = result["x"] + result["distance"] / MM_PER_IN, None
    else:
        surface = result["x"] + result["clearance"]
        fictitious = surface - margin
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.4), sharex=not follow)
    ax_path, ax_gap, ax_force = axes
    if follow:
        ax_path.plot(result["s"], surface, color="tab:brown", lw=2, label="surface")
        ax_path.plot(result["s"], result["x"], color="tab:blue", label="end-effector")
        ax_path.set_xlabel("tangent position x (in)")
        ax_gap.plot(result.t, result["distance"], color="tab:blue", label="distance")
        ax_gap.plot(result.t, result["distance_target"], "--", color="tab:orange", label="target")
        blind = result["in_range"] < 0.5
        if blind.any():
            ax_gap.fill_between(
                result.t,
                0,
                1,
                where=blind,
                color="tab:red",
                alpha=0.15,
                transform=ax_gap.get_xaxis_transform(),
                label="sensor blind",
            )
        ax_gap.set_ylabel("distance (mm)")
        ax_force.plot(result.t, result["F_v"], color="tab:green", label="$F_v$ (sensor current)")
        ax_force.plot(result.t, result["F_target"], "--", color="tab:orange", label="$F_r$")
        ax_force.set_ylabel("virtual force (mA)")
    else:
        ax_path.plot(result.t, surface, color="tab:brown", lw=2, label="object's surface")
        if fictitious is not None:
            ax_path.plot(result.t, fictitious, ":", color="tab:brown", label="fictitious surface")
        ax_path.plot(result.t, result["x"], color="tab:blue", label="end-effector")
        ax_path.plot(result.t, result["x_r"], "--", color="0.4", label="reference")
        ax_path.set_xlabel("time (s)")
        ax_gap.plot(
            result.t, result["clearance"], color="tab:blue", label="clearance to the object"
        )
        ax_gap.axhline(0.0, color="tab:red", lw=0.8)
        ax_gap.set_ylabel("clearance (in)")
        ax_force.plot(result.t, result["F_v"], color="tab:green", label="$F_v$ (fictitious force)")
        ax_force.plot(result.t, result["F_T"], "--", color="tab:orange", label="$F_T$ (threshold)")
        ax_force.set_ylabel("virtual force (lb)")
    ax_path.set_ylabel("normal position y (in)")
    ax_path.set_title(wrap(title), fontsize=10)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax_force.set_xlabel("time (s)")
    return _save(fig, path)


def write_analysis_figures(
    folder: Path,
    name: str,
    axis: Any,
    K: Any,
    *,
    delay: int = 0,
    rigid: bool = False,
    units: str = "in, s, lbf",
) -> None:
    """``rlocus.png`` (the root locus over ``k_e``) and ``sampled-limit.png`` (the sampled
    loop's stiffness limit against the period, ``delay`` samples late) in ``folder``."""
    from ..analysis import k_e_max_continuous, k_e_max_sampled, root_locus_map
    from .outputs import write_atomic

    locus = root_locus_map(axis, K, rigid=rigid)
    servo = "b' = b" if rigid else "b' = b + k_e/J_m"
    title = f"{name}: root locus over k_e ({K.note}; {servo})"
    write_atomic(folder / "rlocus.png", functools.partial(plot_root_locus, locus, title=title))
    periods = np.geomspace(1e-4, 1e-1, 25)
    limits = [k_e_max_sampled(axis, K, float(p), delay, rigid=rigid) for p in periods]
    continuous = k_e_max_continuous(axis, K, rigid=rigid)
    draw = functools.partial(
        plot_sampled_limit,
        periods,
        limits,
        continuous,
        title=f"{name}: stiffness limit of the sampled loop",
        units=units,
    )
    write_atomic(folder / "sampled-limit.png", draw)


def plot_compare(runs: dict[str, Result], path: str | Path, *, title: str) -> Path:
    """The force of several runs from their contact, in newtons: a robot's run from the
    start of its force phase, a simulated one from ``t = 0`` (it starts in contact); a
    run in inch and pound-force is converted (1 lbf = 4.4482 N) so that they share axes."""
    from ..arm.units import LBF

    fig, ax = plt.subplots(figsize=(8.8, 3.8))
    for i, (label, result) in enumerate(runs.items()):
        c = result.columns
        start = 0
        if "phase" in c:
            pressing = np.flatnonzero(c["phase"] == 2)
            start, stop = (pressing[0], pressing[-1] + 1) if len(pressing) else (0, 0)
        else:
            stop = len(c["t"])
        scale = LBF if _units(result).startswith("in") else 1.0
        t = c["t"][start:stop] - c["t"][start]
        colour = f"C{i}"
        ax.plot(t, c["F"][start:stop] * scale, color=colour, lw=1.4, label=f"{label}: F")
        ax.plot(
            t,
            c["F_target"][start:stop] * scale,
            color=colour,
            lw=1.0,
            ls="--",
            label=f"{label}: target",
        )
    ax.set_xlabel("time from contact (s)")
    ax.set_ylabel("force along the normal (N)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_title(wrap(title, 70), fontsize=10)
    return _save(fig, path)


def plot_wipe(result: Result, surface: Any, path: Any, out: str | Path, *, title: str) -> Path:
    """A robot's wipe (a scenario with a ``[path]``), against the path length done (mm):
    the normal force and its setpoint with the 10% band; the speed along the path and the
    feed-rate override; the distance from the path; with the moments controlled
    (``robot.selection``), the moments about the tangent axes and the tool's turn about
    them. Shaded: the material under the tool (``surface``'s strips, along the task
    frame's x, at the point of ``path`` reached)."""
    c = result.columns
    moving = (c["phase"] == 2) & (c["s"] > 0.0)
    s = c["s"][moving] * 1e3
    dt = float(result.meta.get("dt", c["t"][1] - c["t"][0]))
    speed = np.gradient(c["s"], dt)[moving] * 1e3
    turned = "M_t_peak" in result.meta
    rows = 4 if turned else 3
    fig, axes = plt.subplots(rows, 1, figsize=(7.6, 2.27 * rows), sharex=True)
    ax_f, ax_v, ax_d = axes[:3]
    ax_f.set_title(wrap(title), fontsize=10)
    if not moving.any():
        ax_f.text(
            0.5,
            0.5,
            "the tool never moved along the path (see the faults)",
            ha="center",
            va="center",
            transform=ax_f.transAxes,
        )
    target = c["F_target"][moving]
    ax_f.fill_between(s, 0.9 * target, 1.1 * target, color="tab:orange", alpha=0.15, lw=0)
    ax_f.plot(s, target, "--", color="tab:orange", label="setpoint, 10% band")
    ax_f.plot(s, c["F"][moving], color="tab:blue", label="normal force $F_n$")
    ax_f.set_ylabel("normal force (N)")
    ax_v.plot(s, speed, color="tab:green", label="speed along the path")
    ax_v.set_ylabel("speed (mm/s)")
    feed = ax_v.twinx()
    feed.plot(s, c["feed"][moving] * 100.0, color="tab:purple", lw=0.8, label="feed override")
    feed.set_ylabel("feed override (%)")
    feed.set_ylim(0.0, 110.0)
    ax_d.plot(s, c["d_lat"][moving] * 1e3, color="tab:red")
    ax_d.set_ylabel("distance from the path (mm)")
    if turned:
        ax_m = axes[3]
        for axis, color in (("t1", "tab:blue"), ("t2", "tab:orange")):
            ax_m.plot(s, c[f"M_{axis}"][moving], color=color, lw=0.8, label=f"moment about {axis}")
        ax_m.set_ylabel("moment (N m)")
        turn = ax_m.twinx()
        for axis, color in (("t1", "tab:blue"), ("t2", "tab:orange")):
            degrees = np.degrees(c[f"theta_{axis}"][moving])
            turn.plot(s, degrees, "--", color=color, lw=0.8, label=f"tool's turn about {axis}")
        turn.set_ylabel("tool's turn (degrees)")
        handles = [*ax_m.get_legend_handles_labels()[0], *turn.get_legend_handles_labels()[0]]
        ax_m.legend(handles=handles, loc="lower right", fontsize=7, frameon=False, ncol=2)
    axes[-1].set_xlabel("path length done (mm)")
    along = np.array([path.point(v)[0] for v in c["s"][moving]])  # task x under the tool
    material = np.full(along.shape, -1)
    for i, (s_min, s_max, _) in reversed(list(enumerate(surface.strips))):
        material[(along >= s_min) & (along < s_max)] = i  # the first strip that holds wins
    shades = plt.cm.Greys(np.linspace(0.15, 0.45, max(len(surface.strips), 1)))
    edges = np.flatnonzero(np.diff(material)) + 1
    for lo, hi in zip([0, *edges], [*edges, len(s)], strict=True):
        if len(s) == 0 or material[lo] < 0:
            continue
        k = surface.strips[material[lo]][2]
        for ax in axes:
            ax.axvspan(s[lo], s[hi - 1], color=shades[material[lo]], alpha=0.3, lw=0)
        ax_f.text(
            s[lo], 1.0, f" {k:,.0f} N/m", va="top", fontsize=7, transform=ax_f.get_xaxis_transform()
        )
    for ax in axes:
        ax.grid(True, alpha=0.3)
    handles = [*ax_v.get_legend_handles_labels()[0], *feed.get_legend_handles_labels()[0]]
    ax_v.legend(handles=handles, loc="lower right", fontsize=8, frameon=False)
    ax_f.legend(loc="lower right", fontsize=8, frameon=False)
    return _save(fig, out)
