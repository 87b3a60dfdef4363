"""The compensator contract shared by every control law (docs/architecture.md).

A compensator is a constant parameter object (frozen dataclass, validated on
construction), a separate small mutable state, ``reset``, ``step`` and ``signals``.
``step`` runs one sample at the fixed period ``params.dt`` (s) and returns the trajectory
perturbation ``x_f``. The same code runs elementwise when its inputs (and, if wanted,
its parameters) are numpy arrays: a batch of independent loops.

Two modes (docs/equations.md, sections 2 and 3):

- ``"admittance"`` (explicit force control): ``x_c = x_r + x_f``, input ``e = F_r - F``;
- ``"compliance"`` (implicit force control): ``x_c = x_r - x_f``, input ``F``.

A wrapper (:class:`Wrapper`: collision avoidance, the supervisor) is a compensator
around another and forwards the contract to it once, here.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any, ClassVar

__all__ = ["Compensator", "Wrapper"]


class Compensator:
    """Base class: holds ``params`` and ``state``, provides ``reset`` and ``signals``.

    Subclasses set ``mode``, ``inputs`` (the names of ``step``'s arguments, in order),
    ``signal_names`` (state fields worth logging, by their paper symbols), ``integrals``
    (the state fields that integrate), ``gains`` (the adapted gains among the signals),
    and implement ``_initial_state`` and ``step``.
    """

    mode: ClassVar[str]
    inputs: ClassVar[tuple[str, ...]]
    signal_names: ClassVar[tuple[str, ...]]
    #: State fields that integrate (what conditional integration may hold: anti-windup).
    integrals: ClassVar[tuple[str, ...]] = ()
    #: The adapted gains among ``signal_names`` (summarised and drawn for every run).
    gains: ClassVar[tuple[str, ...]] = ()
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

    def snapshot(self, names: tuple[str, ...]) -> dict[str, Any]:
        """The values of the state fields ``names``, for :meth:`restore`."""
        state = self.state
        return {name: getattr(state, name) for name in names}

    def restore(self, values: dict[str, Any]) -> None:
        """Put back state fields saved by :meth:`snapshot` (integration held: anti-windup)."""
        state = self.state
        for name, value in values.items():
            setattr(state, name, value)

    def retuned(self, params: Any) -> Compensator:
        """A compensator of the same kind with ``params``, continuing from this state."""
        new = type(self)(params)
        new.reset(self.state)
        return new

    @property
    def signals(self) -> dict[str, Any]:
        """The internal quantities worth logging, keyed by the paper's symbols."""
        return {name: getattr(self.state, name) for name in self.signal_names}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"


class Wrapper(Compensator):
    """A compensator around ``inner``: parameters, state, signals, integrals, gains,
    reset, snapshot/restore and retuning are the inner compensator's."""

    def __init__(self, inner: Compensator) -> None:
        self.inner = inner
        self.mode = inner.mode  # type: ignore[misc]
        self.signal_names = inner.signal_names  # type: ignore[misc]
        self.integrals = inner.integrals  # type: ignore[misc]
        self.gains = inner.gains  # type: ignore[misc]

    @property
    def params(self) -> Any:
        return self.inner.params

    @property
    def state(self) -> Any:
        return self.inner.state

    def reset(self, state: Any = None) -> None:
        self.inner.reset(state)

    def snapshot(self, names: tuple[str, ...]) -> dict[str, Any]:
        return self.inner.snapshot(names)

    def restore(self, values: dict[str, Any]) -> None:
        self.inner.restore(values)

    def retuned(self, params: Any) -> Compensator:
        new = copy.copy(self)
        new.inner = self.inner.retuned(params)
        return new

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.inner!r})"
