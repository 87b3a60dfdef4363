"""Cartesian compliant motion: one compensator per force-controlled task axis (Section 2).

Section 2 models each Cartesian coordinate of a position-controlled arm as an independent
servo, which is what lets one scalar compensator act on each axis. A
:class:`CartesianCompliance` holds a compensator for each selected axis of the task frame
and leaves the others position-controlled: its ``step`` turns the force measured in the
task frame into the offset of the commanded position from the reference,
``X_c = X_r + offset`` (``+x_f`` for an admittance axis, ``-x_f`` for a compliance axis).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .base import Compensator

__all__ = ["AXES", "CartesianCompliance"]

#: The translational axes of the task frame, in order.
AXES = ("x", "y", "z")


class CartesianCompliance:
    """Compensators on a selection of task axes; the others follow their reference.

    >>> from compliant.control import AdaptivePI, AdaptivePIParams
    >>> c = CartesianCompliance({"y": AdaptivePI(AdaptivePIParams(0.001, 0.004, 0.1, 1e-4))})
    >>> c.selection
    (False, True, False)
    >>> c.step(np.array([0.0, 4.0, 0.0]), F_r=np.array([0.0, 10.0, 0.0]),
    ...        x_r=np.zeros(3)).round(4).tolist()
    [0.0, 0.0456, 0.0]
    """

    def __init__(self, compensators: Mapping[str, Compensator]) -> None:
        unknown = set(compensators) - set(AXES)
        if unknown or not compensators:
            raise ValueError(
                f"CartesianCompliance: axes must be some of {AXES}, got {sorted(compensators)}"
            )
        for axis, c in compensators.items():
            if c.inputs not in (("F_r", "F"), ("F",), ("F", "x_r")):
                raise TypeError(f"CartesianCompliance: the {axis} compensator takes {c.inputs}")
        self.compensators = {a: compensators[a] for a in AXES if a in compensators}
        self.selection = tuple(a in compensators for a in AXES)
        self._index = {a: AXES.index(a) for a in self.compensators}
        self._offset = np.zeros(3)

    def reset(self) -> None:
        """Reset every compensator."""
        for c in self.compensators.values():
            c.reset()

    def step(
        self, F: np.ndarray, *, F_r: np.ndarray | None = None, x_r: np.ndarray | None = None
    ) -> np.ndarray:
        """One sample: task-frame force ``F`` (3,) in, the command offset (3,) out.

        ``F_r``: force setpoints (admittance axes); ``x_r``: reference penetrations, the
        reference measured from the nominal surface (compliance axes with a target model).
        """
        offset = self._offset
        for axis, c in self.compensators.items():
            i = self._index[axis]
            if c.inputs == ("F_r", "F"):
                if F_r is None:
                    raise ValueError(f"CartesianCompliance: the {axis} axis needs F_r")
                x_f = c.step(F_r[i], F[i])
            elif c.inputs == ("F",):
                x_f = c.step(F[i])
            else:
                if x_r is None:
                    raise ValueError(f"CartesianCompliance: the {axis} axis needs x_r")
                x_f = c.step(F[i], x_r[i])
            offset[i] = x_f if c.mode == "admittance" else -x_f
        return offset.copy()

    @property
    def signals(self) -> dict[str, Any]:
        """Each compensator's signals, keyed ``axis.symbol`` (``y.k_p``)."""
        return {f"{a}.{k}": v for a, c in self.compensators.items() for k, v in c.signals.items()}
