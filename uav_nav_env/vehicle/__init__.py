"""Vehicle parameters (RotorS presets), the rotor model and the airframe's drag."""

from uav_nav_env.vehicle.airframe import airframe_drag
from uav_nav_env.vehicle.params import (
    AIRFRAME_DRAG,
    FIREFLY,
    GRAVITY,
    HUMMINGBIRD,
    PRESETS,
    VehicleParams,
    get_vehicle,
)
from uav_nav_env.vehicle.rotor_model import RotorModel, Wrench

__all__ = [
    "AIRFRAME_DRAG",
    "FIREFLY",
    "GRAVITY",
    "HUMMINGBIRD",
    "PRESETS",
    "RotorModel",
    "VehicleParams",
    "Wrench",
    "airframe_drag",
    "get_vehicle",
]
