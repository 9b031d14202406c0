"""delmesh: two-dimensional Delaunay meshes in numba-compiled Python.

The public API, listed explicitly in ``__all__``. ``import delmesh`` loads only this
file and the error classes: each other name is imported from its module when first used
(PEP 562), so that a process pays for numba, scipy and the kernels only when it meshes.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .errors import (
    CompatibilityWarning,
    DegenerateInputError,
    DelmeshError,
    EmptyDomainError,
    InternalError,
    InvalidInputError,
    MeshCheckWarning,
    OptionsError,
    OutsideDomainError,
    TriangleFileError,
)

__version__ = "0.1.0"

# public name -> the module that defines it (submodules map to themselves)
_LAZY = {
    "checks": ".checks",
    "fvm": ".fvm",
    "Geometry": ".geometry",
    "GeometryWarning": ".geometry",
    "Grid": ".grid",
    "improve": ".improve",
    "triangulate": ".mesher",
    "Options": ".options",
    "plot": ".plotting",
    "QualityStats": ".quality",
    "quality_statistics": ".quality",
    "restricted_voronoi": ".voronoi_cells",
    "SecondOrderMesh": ".second_order",
    "to_second_order": ".second_order",
    "DuplicatePointsWarning": ".inputs",
    "convex_hull": ".triangulation",
    "delaunay": ".triangulation",
    "Voronoi": ".voronoi_diagram",
    "voronoi": ".voronoi_diagram",
}
_SUBMODULES = {"checks", "fvm"}

if TYPE_CHECKING:  # what static tools see: the same names, imported eagerly
    from . import checks, fvm
    from .geometry import Geometry, GeometryWarning
    from .grid import Grid
    from .improve import improve
    from .mesher import triangulate
    from .options import Options
    from .plotting import plot
    from .quality import QualityStats, quality_statistics
    from .second_order import SecondOrderMesh, to_second_order
    from .inputs import DuplicatePointsWarning
    from .triangulation import convex_hull, delaunay
    from .voronoi_cells import restricted_voronoi
    from .voronoi_diagram import Voronoi, voronoi


def __getattr__(name: str) -> Any:
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module 'delmesh' has no attribute {name!r}")
    module = importlib.import_module(module_name, __name__)
    value = module if name in _SUBMODULES else getattr(module, name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "checks",
    "CompatibilityWarning",
    "DegenerateInputError",
    "DelmeshError",
    "DuplicatePointsWarning",
    "EmptyDomainError",
    "Geometry",
    "GeometryWarning",
    "Grid",
    "InternalError",
    "InvalidInputError",
    "MeshCheckWarning",
    "Options",
    "OptionsError",
    "OutsideDomainError",
    "TriangleFileError",
    "Voronoi",
    "convex_hull",
    "delaunay",
    "improve",
    "plot",
    "QualityStats",
    "quality_statistics",
    "restricted_voronoi",
    "SecondOrderMesh",
    "to_second_order",
    "triangulate",
    "voronoi",
    "__version__",
]
