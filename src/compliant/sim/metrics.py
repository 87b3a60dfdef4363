"""Figures of merit of one run: stability, rise, settling, overshoot, steady error, IAE;
and the verdict every run's summary carries (stable, physically sane, faulted)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._numeric import namespace

__all__ = [
    "SANITY_CRITERION",
    "STABILITY_CRITERION",
    "Streaming",
    "chatter",
    "judge",
    "metrics",
    "verdict",
]

STABILITY_CRITERION = (
    "unstable if a signal is non-finite, if |F| exceeds 10 times the largest target (times "
    "the factor by which the surface's own changes that do not keep the force multiply it "
    "at once: a tool sliding onto a 100 times stiffer material meets 100 times the force "
    "before any controller can answer), if the "
    "force is 0 (contact lost) at any sample of the last 20% of the run while the target is "
    "positive, or if the peak-to-peak of F - F_target over the last 20% is above 5% of the "
    "final target and more than 0.95 times that over the 20% before it, and the error "
    "crosses its mean there at least 3 times (an oscillation that grows or persists; a "
    "steady offset is not one). An error that grows without oscillating there is "
    "undecided (a transient still under way, or a slow drift), which a campaign does not "
    "count as stable"
)

REACHED_CRITERION = (
    "reached if the force is within 5% of its final target at every sample of the last 10% "
    "of the run (a stable run that never gets there has not done its task); not judged "
    "where the target still moves there by more than 5%"
)

SANITY_CRITERION = (
    "nonsensical if the tool's position ever differs from its command by more than 100 "
    "times the whole range the command, the reference and the start span (a servo left "
    "far behind: a model or numbers out of their range), or if the force is negative "
    "(a surface only pushes; a measured force, a robot's, by more than 5% of the largest "
    "target: its noise)"
)


def judge(
    F: np.ndarray, F_target: np.ndarray, *, contact: bool = True, jump: float = 1.0
) -> bool | None:
    """``STABILITY_CRITERION``: True, False, or None where the error neither settles nor
    oscillates in the judged window (a transient still under way, or a slow drift: the
    run is too short to tell). A campaign counts only True as stable. ``jump``: the
    surface's :func:`compliant.models.force_jump`."""
    n = len(F)
    target = float(F_target[-1])
    bound = 10 * jump * max(np.max(np.abs(F_target)), 1e-12)
    if not np.all(np.isfinite(F)) or np.max(np.abs(F)) > bound:
        return False
    tail, before = slice(int(0.8 * n), n), slice(int(0.6 * n), int(0.8 * n))
    if contact and target > 0 and bool(np.any(F[tail] <= 0.0)):
        return False  # contact lost
    error = F - F_target
    late = np.ptp(error[tail])  # the oscillation's size, not a steady offset
    if not (late > 0.05 * abs(target) and late > 0.95 * np.ptp(error[before])):
        return True
    centred = error[tail] - np.mean(error[tail])
    crossings = int(np.count_nonzero(np.diff(np.signbit(centred))))
    return False if crossings >= 3 else None


#: The window over which :func:`chatter` counts (s).
CHATTER_WINDOW = 0.1


def chatter(x_f: np.ndarray, dt: float, accel_max: float) -> float:
    """The command's bang-bang: in the worst ``CHATTER_WINDOW`` of the run, the fraction of
    samples where the acceleration of ``x_f`` (its second difference over ``dt^2``) is at
    its limit (within 5 % of ``accel_max``) and of the other sign than at the sample
    before. 0 for a command that never works its acceleration limit back and forth (a
    time-optimal move, full on then full off, counts once)."""
    a = np.diff(np.asarray(x_f, dtype=float), 2) / (dt * dt)
    if len(a) < 2 or not math.isfinite(accel_max):
        return 0.0
    flips = (np.abs(a[1:]) >= 0.95 * accel_max) & (np.signbit(a[1:]) != np.signbit(a[:-1]))
    flips &= a[:-1] != 0.0
    width = min(len(flips), max(1, round(CHATTER_WINDOW / dt)))
    counts = np.convolve(flips.astype(float), np.ones(width), mode="valid")
    return float(np.max(counts) / width)


def metrics(
    t: np.ndarray,
    F: np.ndarray,
    F_target: np.ndarray,
    *,
    contact: bool = True,
    jump: float = 1.0,
) -> dict[str, Any]:
    """The metrics of one run (``STABILITY_CRITERION`` states the stability test).

    ``contact=False`` for a force that may rightly vanish (collision avoidance: no
    object near): then a zero force at the end is no loss of contact. ``jump``: the
    surface's :func:`compliant.models.force_jump`.

    Rise time: 10% to 90% of the final target; settling: the last time ``F`` leaves the
    2% band of the final target (``inf`` if it is outside at the end); overshoot: the
    largest excess over the final target, in % of it; steady error: mean ``F - F_target``
    over the last 10%; IAE: the integral of ``|F - F_target|``; reached: the force within
    5% of the final target at every sample of the last 10% (``REACHED_CRITERION``; False
    where the verdict does not judge it: no target to reach, or one still moving).
    """
    n = len(t)
    target = float(F_target[-1])
    out: dict[str, Any] = {}
    finite = bool(np.all(np.isfinite(F)))
    error = F - F_target
    out["stable"] = judge(F, F_target, contact=contact, jump=jump) is True
    steady = slice(int(0.9 * n), n)
    out["reached"] = finite and _reached(F, F_target) is True
    if not finite:
        return {
            **out,
            "rise_time": math.nan,
            "settling_time": math.nan,
            "overshoot": math.nan,
            "steady_state_error": math.nan,
            "peak_force": math.nan,
            "iae": math.nan,
        }
    above10 = np.flatnonzero(0.1 * target <= F)
    above90 = np.flatnonzero(0.9 * target <= F)
    out["rise_time"] = (
        float(t[above90[0]] - t[above10[0]]) if len(above10) and len(above90) else math.inf
    )
    outside = np.flatnonzero(np.abs(F - target) > 0.02 * abs(target))
    if not len(outside):
        out["settling_time"] = 0.0
    elif outside[-1] == n - 1:
        out["settling_time"] = math.inf
    else:
        out["settling_time"] = float(t[outside[-1] + 1])
    out["overshoot"] = (
        float(max(0.0, (np.max(F) - target) / abs(target) * 100.0)) if target else 0.0
    )
    out["steady_state_error"] = float(np.mean(error[steady]))
    out["peak_force"] = float(np.max(F))
    out["iae"] = float(np.sum(np.abs(error[1:]) + np.abs(error[:-1])) * (t[1] - t[0]) / 2)
    return out


def verdict(columns: dict[str, np.ndarray], meta: dict[str, Any]) -> dict[str, Any]:
    """The verdict of one recorded run: ``stable`` (``STABILITY_CRITERION`` on ``F``
    against ``F_target``; ``None``, undecided, where the criterion would flag a target
    that is still changing at the end of the run), ``sane`` (``SANITY_CRITERION``),
    ``faulted`` (the supervisor stopped the compensator), ``reached``
    (``REACHED_CRITERION``; None where the target is 0), and ``ok``: sane, not unstable,
    not stopped, and not settled short of its setpoint (stable, not reached): the task
    done as asked (every command exits 1 where it is not: one
    rule). ``problems`` says what is wrong."""
    t, F, x, x_c = columns["t"], columns["F"], columns["x"], columns["x_c"]
    target = columns["F_target"]
    contact = meta.get("proximity") != "avoid"
    jump = float(meta.get("force_jump", 1.0))
    stable = judge(F, target, contact=contact, jump=jump) if len(t) else False
    judged = target[int(0.6 * len(t)) :]
    if stable is False and np.ptp(judged) > 0.05 * max(abs(float(target[-1])), 1e-12):
        stable = None  # the target still moves where the criterion looks: no verdict
    if meta.get("diverged"):  # the loop stopped at a non-finite signal: what it recorded
        stable = False
    problems = [] if stable is not False else [f"unstable: {STABILITY_CRITERION}"]
    if meta.get("diverged"):
        problems.insert(0, f"diverged: {meta['diverged']}")
    if stable is None:
        problems.append("undecided: the run ends in a transient (or the target still moves)")
    reach = float(np.ptp(np.concatenate([x_c, columns["x_r"], x[:1]])))
    far = float(np.max(np.abs(x - x_c)))
    sane = bool(np.all(np.isfinite(x))) and far <= 100.0 * max(reach, 1e-12)
    if not sane:
        problems.append(
            f"nonsensical: the tool was {far:.3g} from its command, which spans {reach:.3g} "
            f"(a model or numbers out of their range)"
        )
    # a surface only pushes; a measured force (a robot's, tared) may dip below 0 by noise
    floor = -0.05 * float(np.max(np.abs(target), initial=0.0)) if meta.get("measured") else 0.0
    if np.any(floor > F):
        sane = False
        problems.append(f"nonsensical: a negative contact force ({float(np.min(F)):.3g})")
    faulted = bool(meta.get("faults"))
    if faulted:
        problems.append("faulted: the supervisor stopped the task (see faults)")
    reached = _reached(F, target) if contact and len(t) else None
    short = reached is False and stable is True  # settled, but not on its setpoint
    if reached is False and stable is not False and not faulted:
        problems.append(f"not reached: {REACHED_CRITERION}")
    return {
        "stable": stable,
        "reached": reached,
        "sane": sane,
        "faulted": faulted,
        "ok": sane and stable is not False and not faulted and not short,
        "problems": problems,
        "stability_criterion": STABILITY_CRITERION,
        "reached_criterion": REACHED_CRITERION,
        "sanity_criterion": SANITY_CRITERION,
    }


def _reached(F: np.ndarray, target: np.ndarray) -> bool | None:
    """``REACHED_CRITERION``; None where the final target is not a force to reach (0), or
    where it still moves by more than 5% over the last 10% (a ramp not yet at its end)."""
    final = float(target[-1])
    start = int(0.9 * len(F))
    if not final > 0.0 or np.ptp(target[start:]) > 0.05 * final:
        return None
    return bool(np.all(np.abs(F[start:] - final) <= 0.05 * final))


class Streaming:
    """:func:`metrics` of ``n`` runs of ``samples`` samples, kept one sample at a time.

    For an engine that keeps no traces: :meth:`update` folds one sample of every run (and
    :meth:`fold` a block of samples) into a few numbers per run (peaks, first and last
    band crossings, running sums of the steady error and the IAE, the error's range in
    the two windows the stability test judges), so memory grows with the runs, not with
    runs x samples. ``target_final``: each run's target at its last sample, known before
    the run (it is carried in the state). The state is a dict of arrays (numpy, or JAX
    inside a compiled loop). :func:`metrics` reports ``stable`` as ``judge(...) is
    True``, which needs no count of the error's crossings, so none is kept.
    ``tests/compiled_test.py`` checks :meth:`finish` against :func:`metrics`.
    """

    def __init__(
        self,
        samples: int,
        dt: float,
        target_final: Any,
        *,
        contact: bool = True,
        jump: Any = 1.0,
    ):
        self.samples, self.dt, self.contact = samples, dt, contact
        self.target_final = np.asarray(target_final, dtype=float)
        self.jump = np.asarray(jump, dtype=float)  # each run's force_jump
        self.before = int(0.6 * samples)  # the windows of judge()
        self.tail = int(0.8 * samples)
        self.steady = int(0.9 * samples)  # the steady error's window

    def start(self) -> dict[str, np.ndarray]:
        """The state before the first sample."""
        n = self.target_final.shape[0]
        inf, never = np.full(n, np.inf), np.full(n, self.samples)
        zero = np.zeros(n)
        return {
            "target_final": self.target_final,
            "finite": np.ones(n, dtype=bool),
            "peak_abs_F": zero,
            "peak_abs_target": zero,
            "peak_F": -inf,
            "first10": never,
            "first90": never,
            "last_out": np.full(n, -1),
            "steady_sum": zero,
            "steady_dev": zero,
            "steady_target_min": inf,
            "steady_target_max": -inf,
            "iae_sum": zero,
            "abs_error": zero,
            "lost": np.zeros(n, dtype=bool),
            "tail_min": inf,
            "tail_max": -inf,
            "before_min": inf,
            "before_max": -inf,
        }

    def update(self, acc: dict[str, Any], i: Any, F: Any, target: Any) -> dict[str, Any]:
        """The state after sample ``i``: force ``F`` and target of every run."""
        xp = namespace(F, i)
        T, never = acc["target_final"], self.samples
        error = F - target
        abs_error = xp.abs(error)
        tail, before = i >= self.tail, (i >= self.before) & (i < self.tail)

        def first(name: str, reached: Any) -> Any:
            return xp.where((acc[name] == never) & reached, i, acc[name])

        def window(inside: Any, name: str) -> dict[str, Any]:
            low, high = acc[f"{name}_min"], acc[f"{name}_max"]
            return {
                f"{name}_min": xp.where(inside, xp.minimum(low, error), low),
                f"{name}_max": xp.where(inside, xp.maximum(high, error), high),
            }

        return {
            "target_final": T,
            "finite": acc["finite"] & xp.isfinite(F),
            "peak_abs_F": xp.maximum(acc["peak_abs_F"], xp.abs(F)),
            "peak_abs_target": xp.maximum(acc["peak_abs_target"], xp.abs(target)),
            "peak_F": xp.maximum(acc["peak_F"], F),
            "first10": first("first10", 0.1 * T <= F),
            "first90": first("first90", 0.9 * T <= F),
            "last_out": xp.where(xp.abs(F - T) > 0.02 * xp.abs(T), i, acc["last_out"]),
            "steady_sum": acc["steady_sum"] + xp.where(i >= self.steady, error, 0.0),
            "steady_dev": xp.where(
                i >= self.steady, xp.maximum(acc["steady_dev"], xp.abs(F - T)), acc["steady_dev"]
            ),
            "steady_target_min": xp.where(
                i >= self.steady,
                xp.minimum(acc["steady_target_min"], target),
                acc["steady_target_min"],
            ),
            "steady_target_max": xp.where(
                i >= self.steady,
                xp.maximum(acc["steady_target_max"], target),
                acc["steady_target_max"],
            ),
            "iae_sum": acc["iae_sum"] + xp.where(i > 0, abs_error + acc["abs_error"], 0.0),
            "abs_error": abs_error,
            "lost": acc["lost"] | (tail & (F <= 0.0)),
            **window(tail, "tail"),
            **window(before, "before"),
        }

    def fold(self, acc: dict[str, Any], i: Any, F: Any, target: Any) -> dict[str, Any]:
        """The state after samples ``i`` to ``i + rows - 1``: :meth:`update` with each row
        of ``F`` and ``target`` (``(rows, n)``, or ``(rows,)`` for a target the same for
        every run) in turn. A compiled loop folds in a block of periods this way: each
        figure's chain over the rows compiles to one operation a block, not one a period."""
        for row in range(F.shape[0]):
            acc = self.update(acc, i + row, F[row], target[row])
        return acc

    def finish(self, acc: dict[str, Any]) -> dict[str, np.ndarray]:
        """The metrics of every run (arrays of ``n``) from the state after the last sample."""
        a = {k: np.asarray(v) for k, v in acc.items()}
        T, n, dt = a["target_final"], self.samples, self.dt
        finite = a["finite"]
        blown = a["peak_abs_F"] > 10 * self.jump * np.maximum(a["peak_abs_target"], 1e-12)
        lost = self.contact & (T > 0) & a["lost"]
        late = a["tail_max"] - a["tail_min"]
        moving = (late > 0.05 * np.abs(T)) & (late > 0.95 * (a["before_max"] - a["before_min"]))
        found = (a["first10"] < n) & (a["first90"] < n)
        last = a["last_out"]
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            values = {
                "rise_time": np.where(found, a["first90"] * dt - a["first10"] * dt, np.inf),
                "settling_time": np.where(
                    last < 0, 0.0, np.where(last == n - 1, np.inf, (last + 1) * dt)
                ),
                "overshoot": np.where(
                    T != 0, np.maximum(0.0, (a["peak_F"] - T) / np.abs(T) * 100.0), 0.0
                ),
                "steady_state_error": a["steady_sum"] / (n - self.steady),
                "peak_force": a["peak_F"],
                "iae": a["iae_sum"] * dt / 2,
            }
        out: dict[str, np.ndarray] = {"stable": finite & ~blown & ~lost & ~moving}
        still = a["steady_target_max"] - a["steady_target_min"] <= 0.05 * T  # not a ramp
        out["reached"] = finite & (T > 0) & still & (a["steady_dev"] <= 0.05 * T)
        out.update({name: np.where(finite, v, np.nan) for name, v in values.items()})
        return out
