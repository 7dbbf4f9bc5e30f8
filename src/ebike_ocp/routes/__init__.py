"""Routes: read GPX / CSV / TCX / FIT files into a smoothed elevation and heading profile.

>>> from ebike_ocp.routes import load_route
>>> route = load_route("mt-tam-climb")  # doctest: +SKIP

The names are imported on first use (:mod:`ebike_ocp.support.lazy`): the bundled names and the
check that a route exists (``ebike_ocp.routes.bundled``) import no reader and no NumPy.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.routes.bundled import BUNDLED_ROUTES as BUNDLED_ROUTES
    from ebike_ocp.routes.bundled import DEFAULT_ROUTE as DEFAULT_ROUTE
    from ebike_ocp.routes.bundled import bundled_route_path as bundled_route_path
    from ebike_ocp.routes.loader import load_route as load_route
    from ebike_ocp.routes.route import Route as Route

_EXPORTS = exports_of({
    "ebike_ocp.routes.bundled": ["BUNDLED_ROUTES", "DEFAULT_ROUTE", "bundled_route_path"],
    "ebike_ocp.routes.loader": ["load_route"],
    "ebike_ocp.routes.route": ["Route"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = sorted(_EXPORTS)  # one list: the names and their modules above
