"""Readers of route files; each returns the raw points in file order as a :class:`RawTrack`."""

from ebike_ocp.routes.readers.csv import read_csv, write_csv
from ebike_ocp.routes.readers.fit import read_fit
from ebike_ocp.routes.readers.gpx import read_gpx
from ebike_ocp.routes.readers.raw import RawTrack
from ebike_ocp.routes.readers.tcx import read_tcx

__all__ = ["RawTrack", "read_csv", "read_fit", "read_gpx", "read_tcx", "write_csv"]
