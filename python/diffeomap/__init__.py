"""Diffeomap from Python: compiled maps (phi, phi_inv, Jacobians) and the cooperative search.

``import diffeomap`` loads the runtime only (no CGAL, GMP or MPFR); the compiler is the separate
module ``diffeomap.compiler``; ``diffeomap.env`` holds SearchEnv, a PettingZoo-style multi-agent
environment (pure Python). Lengths are in the map's unit (km for the samples), times in
seconds, angles in radians.
"""
from ._core import Error, GeoFrame, Map, Swarm

__all__ = ["Error", "GeoFrame", "Map", "Swarm"]
