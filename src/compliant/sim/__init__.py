"""The simulation loop and its recorded results."""

from .loop import simulate
from .result import Result

__all__ = ["Result", "simulate"]
