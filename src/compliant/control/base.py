"""The compensator contract shared by every control law (DESIGN.md).

A compensator is a constant parameter object (frozen dataclass, validated on
construction), a separate small mutable state, ``reset``, ``step`` and ``signals``.
``step`` runs one sample at the fixed period ``params.dt`` and returns the trajectory
perturbation ``x_f``. The same code runs elementwise when its inputs (and, if wanted,
its parameters) are numpy arrays: a batch of independent loops.

Two modes (SPEC sections 2 and 3):

- ``"admittance"`` (explicit force control): ``x_c = x_r + x_f``, input ``e = F_r - F``;
- ``"compliance"`` (implicit force control): ``x_c = x_r - x_f``, input ``F``.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any, ClassVar

__all__ = ["Compensator"]


class Compensator:
    """Base class: holds ``params`` and ``state``, provides ``reset`` and ``signals``.

    Subclasses set ``mode``, ``inputs`` (the names of ``step``'s arguments, in order),
    ``signal_names`` (state fields worth logging, by their paper symbols), ``integrals``
    (the state fields that integrate), and implement ``_initial_state`` and ``step``.
    """

    mode: ClassVar[str]
    inputs: ClassVar[tuple[str, ...]]
    signal_names: ClassVar[tuple[str, ...]]
    #: State fields that integrate (what conditional integration may hold: anti-windup).
    integrals: ClassVar[tuple[str, ...]] = ()
    #: ``step(*inputs) -> x_f``: one sample, arguments named by ``inputs``.
    step: Callable[..., Any]

    def __init__(self, params: Any) -> None:
        self.params = params
        self.state: Any = self._initial_state()

    def _initial_state(self) -> Any:
        raise NotImplementedError

    def reset(self, state: Any = None) -> None:
        """Return to the initial state (``state=None``) or to a copy of ``state``.

        The initial state is "not started": the first ``step`` seeds filters from its
        input, so that activation in contact causes no jump, and integrals start at 0.
        """
        self.state = self._initial_state() if state is None else copy.deepcopy(state)

    @property
    def signals(self) -> dict[str, Any]:
        """The internal quantities worth logging, keyed by the paper's symbols."""
        return {name: getattr(self.state, name) for name in self.signal_names}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"
