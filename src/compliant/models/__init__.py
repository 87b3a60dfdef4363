"""Plants, environments and sensors (no compensators here)."""

from .axis import ServoAxis, ServoAxisParams
from .environment import FreeSpace, Surface, SurfaceParams, force_jump, series_stiffness
from .faults import FaultInjector, FaultParams
from .proximity import (
    MM_PER_IN,
    ProfileParams,
    ProfileProbe,
    ProximityReading,
    ProximitySensor,
    ProximitySensorParams,
    VirtualSurface,
    VirtualSurfaceParams,
    WorldModelProbe,
)
from .sensor import ForceSensor, ForceSensorParams

__all__ = [
    "MM_PER_IN",
    "FaultInjector",
    "FaultParams",
    "ForceSensor",
    "ForceSensorParams",
    "FreeSpace",
    "ProfileParams",
    "ProfileProbe",
    "ProximityReading",
    "ProximitySensor",
    "ProximitySensorParams",
    "ServoAxis",
    "ServoAxisParams",
    "Surface",
    "SurfaceParams",
    "VirtualSurface",
    "VirtualSurfaceParams",
    "WorldModelProbe",
    "force_jump",
    "series_stiffness",
]
