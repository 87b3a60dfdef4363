"""The simulation loop and its recorded results."""

from .loop import SimulationDiverged, simulate
from .result import Result

__all__ = ["Result", "SimulationDiverged", "simulate"]
