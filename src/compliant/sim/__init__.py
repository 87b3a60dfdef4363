"""The simulation loop and its recorded results."""

from .loop import SimulationDivergedError, simulate
from .result import Result

__all__ = ["Result", "SimulationDivergedError", "simulate"]
