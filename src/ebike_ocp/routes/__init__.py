"""Routes: read GPX / CSV / TCX / FIT files into a smoothed elevation and heading profile.

>>> from ebike_ocp.routes import load_route
>>> route = load_route("mt-tam-climb")  # doctest: +SKIP
"""

from ebike_ocp.routes.bundled import BUNDLED_ROUTES, DEFAULT_ROUTE, bundled_route_path
from ebike_ocp.routes.loader import load_route
from ebike_ocp.routes.route import Route

__all__ = ["BUNDLED_ROUTES", "DEFAULT_ROUTE", "Route", "bundled_route_path", "load_route"]
