"""The collision engine: is a move group's state, or its straight edge, free in a world?

The front is what the layers above use: `CollisionChecker` (states, edges, contacts and its
inspection API), `CHECKERS` (checkers reused while their world is unchanged), `EdgeCheck`, the
OctoMap's `OccupancyGrid`, sphere trees for the self filter, per-link FCL objects for the
allowed-collision sampling, and `ReferenceChecker`, the plain python-fcl reference the tests
compare with.
"""

from .assembly import OCTOMAP
from .checker import CollisionChecker, Contact, PairInfo, Precheck
from .edges import REFINE_NEAR_CONTACT, EdgeCheck, path_free
from .fcl_reference import ReferenceChecker
from .fcl_shapes import link_objects, place_links
from .occupancy_grid import OccupancyGrid, occupancy_grid
from .reuse import CHECKERS, CheckerCache
from .scene_view import SceneView
from .sphere_trees import SphereTree, shapes_tree

__all__ = [
    "CHECKERS",
    "OCTOMAP",
    "REFINE_NEAR_CONTACT",
    "CheckerCache",
    "CollisionChecker",
    "Contact",
    "EdgeCheck",
    "path_free",
    "PairInfo",
    "OccupancyGrid",
    "Precheck",
    "ReferenceChecker",
    "SphereTree",
    "SceneView",
    "link_objects",
    "occupancy_grid",
    "place_links",
    "shapes_tree",
]
