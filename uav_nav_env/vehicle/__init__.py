"""Vehicle parameters (RotorS presets) and the rotor model."""

from uav_nav_env.vehicle.params import (
    FIREFLY,
    GRAVITY,
    HUMMINGBIRD,
    PRESETS,
    VehicleParams,
    get_vehicle,
)
from uav_nav_env.vehicle.rotor_model import RotorModel, Wrench

__all__ = [
    "FIREFLY",
    "GRAVITY",
    "HUMMINGBIRD",
    "PRESETS",
    "RotorModel",
    "VehicleParams",
    "Wrench",
    "get_vehicle",
]
