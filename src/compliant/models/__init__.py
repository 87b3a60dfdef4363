"""Plants, environments and sensors (no compensators here)."""

from .axis import ServoAxis, ServoAxisParams
from .environment import FreeSpace, Surface, SurfaceParams, series_stiffness
from .sensor import ForceSensor, ForceSensorParams

__all__ = [
    "ForceSensor",
    "ForceSensorParams",
    "FreeSpace",
    "ServoAxis",
    "ServoAxisParams",
    "Surface",
    "SurfaceParams",
    "series_stiffness",
]
