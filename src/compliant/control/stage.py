"""The control stage: one sample in, one position command out, for every loop.

This is the only code that turns a sample into a command. The one-axis simulation, the
batch engine, each task axis of the arm (:class:`compliant.control.CartesianCompliance`)
and a robot loop all call :meth:`ControlStage.step` once per control period; they differ
only in where the sample comes from. Per sample:

1. the law's inputs are taken from the sample by the names in its ``inputs``: ``F`` (the
   measured force), ``F_r`` (the setpoint), ``v`` (the tool's measured velocity along
   the axis, for the velocity form (20) and the estimate of the surface), ``x_r`` (for a
   law with a target model, the reference penetration ``x_r - x_e``: reference position
   minus surface position) and ``x`` (for a law that estimates the surface, the tool's
   measured penetration ``x - x_e``);
2. the law (any compensator, or a wrapper of one) gives ``x_f``; a supervisor, if given,
   is its output stage (measurement faults, force stop, command limits, anti-windup);
3. the command is ``x_c = x_r + x_f`` (admittance) or ``x_c = x_r - x_f`` (compliance).

The stage owns the control period ``dt`` (s): the law's parameters were discretised for
it, and a loop takes it from here.
"""

from __future__ import annotations

import math
from functools import partial
from typing import Any

from .._numeric import NonFiniteInputError
from .base import Compensator
from .supervisor import Fault, Supervisor, SupervisorParams

__all__ = ["ControlStage", "as_stage"]

#: The input signatures a law may have, and how the stage feeds each.
_SIGNATURES = {
    ("F_r", "F"): 0,
    ("F_r", "F", "v"): 1,
    ("F",): 2,
    ("F", "x_r"): 3,
    ("F_r", "F", "x", "v"): 4,
}


class ControlStage:
    """A compensator (or wrapper), supervised or not, stepped one sample at a time.

    ``law``: the compensator; a :class:`Supervisor` given here is used as it is.
    ``supervisor``: limits to supervise ``law`` with (:class:`SupervisorParams`).

    >>> from compliant.control import AdaptivePI, AdaptivePIParams
    >>> stage = ControlStage(AdaptivePI(AdaptivePIParams(0.001, 0.004, 0.1, 1e-4)))
    >>> round(stage.step(4.0, F_r=10.0, x_r=-21.925), 4), round(stage.x_f, 4)  # in, in
    (-21.8794, 0.0456)
    """

    def __init__(self, law: Compensator, supervisor: SupervisorParams | None = None) -> None:
        if isinstance(law, Supervisor):
            if supervisor is not None:
                raise ValueError("ControlStage: the law is already supervised")
            self.supervisor: Supervisor | None = law
            law = law.inner
        else:
            self.supervisor = None if supervisor is None else Supervisor(law, supervisor)
        kind = _SIGNATURES.get(law.inputs)
        if kind is None:
            raise TypeError(f"ControlStage: {type(law).__name__} takes unsupported {law.inputs}")
        self.law = law
        self.dt: float = law.params.dt
        self.mode = law.mode
        self._kind = kind
        self._admittance = law.mode == "admittance"
        self._step = law.step if self.supervisor is None else self.supervisor.step
        self.x_f: Any = 0.0  # the last output of the law (or of its supervisor)

    @property
    def signal_names(self) -> tuple[str, ...]:
        return self.law.signal_names

    @property
    def gains(self) -> tuple[str, ...]:
        return self.law.gains

    @property
    def state(self) -> Any:
        return self.law.state

    @property
    def signals(self) -> dict[str, Any]:
        return self.law.signals

    @property
    def faults(self) -> list[Fault]:
        """The supervisor's faults (none without a supervisor)."""
        return [] if self.supervisor is None else self.supervisor.faults

    def reset(self) -> None:
        """The law (and the supervision) back to the initial state."""
        (self.supervisor or self.law).reset()
        self.x_f = 0.0

    def step(
        self,
        F: Any,
        *,
        F_r: Any = 0.0,
        x_r: Any = 0.0,
        v: Any = 0.0,
        x_e: Any = 0.0,
        x: Any = None,
        counter: int | None = None,
    ) -> Any:
        """One sample: the position command ``x_c`` (units of ``x_r``).

        ``F``: the measured force (``None``: a dropped sample, for a supervisor to bridge);
        ``F_r``: the force setpoint (admittance); ``x_r``: the reference position;
        ``v``: the measured velocity along the axis; ``x_e``: where the surface is, as far
        as the loop knows (the nominal surface); ``counter``: the sample counter of the
        measurement, if the source has one (a stale counter is a supervisor fault).
        Floats, or arrays of independent loops. A reference that is not
        finite (the loop's own, not a measurement) raises :class:`NonFiniteInputError`.
        """
        kind, step = self._kind, self._step
        if self.supervisor is not None:
            step = partial(step, counter=counter)
        if kind == 0:
            x_f = step(F_r, F)
        elif kind == 1:
            x_f = step(F_r, F, v)
        elif kind == 2:
            x_f = step(F)
        elif kind == 3:
            x_f = step(F, _difference(x_r, x_e))
        else:
            if x is None:
                raise ValueError(f"{type(self.law).__name__} needs the measured position x")
            x_f = step(F_r, F, _difference(x, x_e), v)
        self.x_f = x_f
        x_c = x_r + x_f if self._admittance else x_r - x_f
        if isinstance(x_c, float) and x_c - x_c != 0.0:  # the reference itself is not finite
            raise NonFiniteInputError(f"reference x_r = {x_r!r:.40}: the command is not finite")
        return x_c


def _difference(x_r: Any, x_e: Any) -> Any:
    """``x_r - x_e`` (the reference penetration); inf for integers beyond a float's range."""
    try:
        return x_r - x_e
    except OverflowError:
        return math.inf


def as_stage(controller: ControlStage | Compensator) -> ControlStage:
    """``controller`` if it is a stage, else an (unsupervised, or supervised if it is a
    :class:`Supervisor`) stage around it."""
    return controller if isinstance(controller, ControlStage) else ControlStage(controller)
