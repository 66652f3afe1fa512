"""diffeomap.compiler: the map compiler, environment -> .dmap.

A separate extension module (``diffeomap._compiler``) because the compiler is GPL through CGAL (it
maps libgmp and libmpfr): ``import diffeomap`` alone never loads it; ``import diffeomap.compiler``
does. Errors are ``diffeomap.Error`` with the CLI's one-line message.
"""
from ._compiler import compile

__all__ = ["compile"]
