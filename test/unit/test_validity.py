"""Planning depends on the validity protocols (planning/validity.py), not on the collision engine: the
engine implements them, and a checker that is not the engine's plans too."""

import numpy as np

from manipulation_framework.collision import EdgeCheck
from manipulation_framework.planning.motion_planner import MotionPlanner
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.planning.paths import densify
from manipulation_framework.planning.validity import MotionValidator, StateValidity


class WallInJointSpace:
    """A C-space wall: joint 0 within 0.3 rad of zero while joint 1 is above -1 rad is in collision."""

    def __init__(self, chain) -> None:
        self.chain = chain

    def blocked(self, states: np.ndarray) -> np.ndarray:
        states = np.atleast_2d(states)
        return (np.abs(states[:, 0]) < 0.3) & (states[:, 1] > -1.0)

    def distance(self, states: np.ndarray) -> np.ndarray:
        """A lower bound of the joint-space distance to the wall (0 inside)."""
        states = np.atleast_2d(states)
        across = np.maximum(np.abs(states[:, 0]) - 0.3, 0.0)
        below = np.maximum(-1.0 - states[:, 1], 0.0)
        return np.maximum(across, below)

    def valid_states(self, states: np.ndarray, stop_at_first: bool = False) -> np.ndarray:
        return ~self.blocked(states)

    def is_valid(self, q: np.ndarray) -> bool:
        return bool(self.valid_states(q)[0])

    def contacts(self, q: np.ndarray) -> list:
        return []

    def edge_check(self, resolution: float, refine: int = 4, parallel: bool = True) -> EdgeCheck:
        def classify(states: np.ndarray, spacing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            # certified when the wall is farther than half of what the step to a neighbour moves
            return self.valid_states(states), self.distance(states) <= 0.5 * float(np.max(np.abs(spacing)))

        return EdgeCheck(resolution, refine, None, classify, "a joint-space wall, no kernel")


def test_the_engine_implements_the_protocols(ur10_cell):
    from manipulation_framework.collision import CollisionChecker
    from manipulation_framework.robot.body import RobotBody
    from manipulation_framework.scene.acm import AllowedCollisions
    from manipulation_framework.scene.planning_scene import PlanningScene

    body = RobotBody(ur10_cell.model)
    chain = ur10_cell.group("manipulator").chain
    checker = CollisionChecker(body, PlanningScene(body, AllowedCollisions()).snapshot(), chain)
    assert isinstance(checker, StateValidity)
    assert isinstance(checker.edge_check(0.01), MotionValidator)
    assert not isinstance(object(), StateValidity)


def test_a_checker_that_is_not_the_engine_plans_around_its_wall(ur10_cell):
    chain = ur10_cell.group("manipulator").chain
    wall = WallInJointSpace(chain)
    assert isinstance(wall, StateValidity)
    start = np.array([-1.0, -0.5, 1.0, 0.0, 0.0, 0.0])
    goal = np.array([1.0, -0.5, 1.0, 0.0, 0.0, 0.0])
    assert not wall.edge_check(0.01)(start, goal)  # the straight edge crosses the wall
    result = MotionPlanner(wall, PlanningParams(random_seed=1, planning_time=5.0)).plan(start, goal[None])
    assert result, result.message
    dense = densify(result.path, 0.005)
    assert wall.valid_states(dense).all()  # every state of the path, not only its waypoints
    assert dense[:, 1].min() < -1.0  # it went under the wall
    np.testing.assert_allclose(result.path[0], start)
    np.testing.assert_allclose(result.path[-1], goal, atol=1e-6)
