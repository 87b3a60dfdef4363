"""Cartesian compliant motion: one compensator per force-controlled task axis (Section 2).

Section 2 models each Cartesian coordinate of a position-controlled arm as an independent
servo, which is what lets one scalar compensator act on each axis. A
:class:`CartesianCompliance` holds a control stage (:class:`compliant.control.ControlStage`)
for each selected axis of the task frame and leaves the others position-controlled: its
``step`` turns the force measured in the task frame into the commanded position ``X_c``:
``x_r + x_f`` on an admittance axis, ``x_r - x_f`` on a compliance axis, ``x_r`` elsewhere.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .base import Compensator
from .stage import ControlStage

__all__ = ["AXES", "CartesianCompliance"]

#: The translational axes of the task frame, in order.
AXES = ("x", "y", "z")


class CartesianCompliance:
    """Control stages on a selection of task axes; the others follow their reference.

    >>> from compliant.control import AdaptivePI, AdaptivePIParams
    >>> c = CartesianCompliance({"y": AdaptivePI(AdaptivePIParams(0.001, 0.004, 0.1, 1e-4))})
    >>> c.selection
    (False, True, False)
    >>> c.step(np.array([0.0, 4.0, 0.0]), np.zeros(3), F_r=np.array([0.0, 10.0, 0.0])
    ...        ).round(4).tolist()
    [0.0, 0.0456, 0.0]
    """

    def __init__(self, stages: Mapping[str, ControlStage | Compensator]) -> None:
        unknown = set(stages) - set(AXES)
        if unknown or not stages:
            raise ValueError(
                f"CartesianCompliance: axes must be some of {AXES}, got {sorted(stages)}"
            )
        self.stages = {
            a: s if isinstance(s, ControlStage) else ControlStage(s)
            for a in AXES
            if (s := stages.get(a)) is not None
        }
        self.selection = tuple(a in stages for a in AXES)
        self._index = tuple((AXES.index(a), s) for a, s in self.stages.items())
        self._needs_F_r = [a for a, s in self.stages.items() if "F_r" in s.law.inputs]
        self._zero = np.zeros(3)

    def reset(self) -> None:
        """Reset every axis's stage."""
        for s in self.stages.values():
            s.reset()

    def step(
        self,
        F: np.ndarray,
        X_r: np.ndarray,
        *,
        F_r: np.ndarray | None = None,
        X_e: np.ndarray | None = None,
        V: np.ndarray | None = None,
        X: np.ndarray | None = None,
        counter: int | None = None,
    ) -> np.ndarray:
        """One sample: the commanded position ``X_c`` (3,) in the task frame.

        ``F``: measured force (3,), task frame; ``X_r``: reference position (3,);
        ``F_r``: force setpoints (admittance axes); ``X_e``: where the surface is along
        each axis (laws with a target model); ``V``: measured velocity (3,); ``X``: measured
        position (3,) (laws that estimate the surface).
        """
        if F_r is None:
            if self._needs_F_r:
                raise ValueError(f"CartesianCompliance: the {self._needs_F_r[0]} axis needs F_r")
            F_r = self._zero
        X_e = self._zero if X_e is None else X_e
        V = self._zero if V is None else V
        X = X_r if X is None else X
        X_c = np.array(X_r, dtype=float)
        if np.ndim(F) == 1:  # one loop: the laws step floats (their scalar path), not numpy's
            F, F_r, X_r, V, X_e, X = (
                np.asarray(a, dtype=float).tolist() for a in (F, F_r, X_r, V, X_e, X)
            )
        for i, stage in self._index:
            X_c[i] = stage.step(
                F[i], F_r=F_r[i], x_r=X_r[i], v=V[i], x_e=X_e[i], x=X[i], counter=counter
            )
        return X_c

    @property
    def signals(self) -> dict[str, Any]:
        """Each axis's signals, keyed ``axis.symbol`` (``y.k_p``)."""
        return {f"{a}.{k}": v for a, s in self.stages.items() for k, v in s.signals.items()}
