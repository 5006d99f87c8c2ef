"""IK solvers by name: the analytic UR solver and the numeric KDL solver."""

from . import numeric_kdl, ur_analytic  # noqa: F401  (registers the solvers)
from .base import IK_SOLVERS, IkSolver, select_solver

__all__ = ["IK_SOLVERS", "IkSolver", "select_solver"]
