"""The ride day: a dated start in the route's time zone, and the daylight on that day.

Everything here is calendar arithmetic on a start position and a plan's travel time; it knows
no model, no method and no plan table (it imports only :mod:`ebike_ocp.errors`).
"""

from ebike_ocp.day.daylight import Daylight, daylight_at
from ebike_ocp.day.start import (
    RideStart,
    StartSpec,
    parse_start_spec,
    resolve_start,
    start_at,
    zone_at,
)

__all__ = [
    "Daylight",
    "RideStart",
    "StartSpec",
    "daylight_at",
    "parse_start_spec",
    "resolve_start",
    "start_at",
    "zone_at",
]
