"""The shipped cells plan from their default state, hand open and closed (SRDF pairs in the ACM)."""

import numpy as np
import pytest
from conftest import ROOT

from manipulation_framework.model.codes import Code
from manipulation_framework.planning.context import PlanningContext
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.robot.body import RobotBody
from manipulation_framework.robot.config import load_robot
from manipulation_framework.scene.acm import default_allowed
from manipulation_framework.scene.planning_scene import PlanningScene

#: cell file -> (group, the hand's driving finger joint (the other mimics it), closed, open)
CELLS = {
    "panda": ("panda_arm", "panda_finger_joint1", 0.0, 0.04),
    "ur10": ("manipulator", "gripper_finger_joint", 0.0, 0.07),
}
#: a nearby joint goal: the preferred configuration moved by this much (rad) on the first joints
NUDGE = (0.25, -0.15, 0.1)


@pytest.fixture(scope="module", params=sorted(CELLS))
def cell(request):
    """A shipped cell's robot, body and allowed-collision matrix (small sample count)."""
    robot = load_robot(ROOT / "config" / "cells" / request.param / "cell.yaml")
    body = RobotBody(robot.model)
    return request.param, robot, body, default_allowed(body, robot.urdf, srdf=robot.disabled_collisions, samples=300)


@pytest.fixture(params=["closed", "open"])
def context(cell, request):
    """A planning context of the cell's group with the hand closed or open."""
    name, robot, body, allowed = cell
    group, finger, closed, opened = CELLS[name]
    scene = PlanningScene(body, allowed)
    scene.set_robot_state({finger: closed if request.param == "closed" else opened})
    return PlanningContext(scene, robot.group(group), PlanningParams(planning_time=2.0))


def test_panda_srdf_allows_the_closed_fingers_to_touch(panda_cell):
    assert [s.path.name for s in panda_cell.srdfs] == ["panda.srdf"]
    assert ("panda_leftfinger", "panda_rightfinger") in panda_cell.disabled_collisions
    body = RobotBody(panda_cell.model)
    allowed = default_allowed(body, panda_cell.urdf, srdf=panda_cell.disabled_collisions, samples=0)
    assert allowed.allowed("panda_rightfinger", "panda_leftfinger")
    # the SRDF file itself gives the same matrix
    assert default_allowed(body, panda_cell.urdf, srdf=panda_cell.srdfs[0].path, samples=0) == allowed


def test_acm_pairs_naming_absent_links_are_warned_and_left_out(panda_cell, caplog):
    body = RobotBody(panda_cell.model)
    pairs = {*panda_cell.disabled_collisions, ("panda_link0", "ghost")}
    allowed = default_allowed(body, panda_cell.urdf, srdf=pairs, samples=0)
    assert not allowed.allowed("panda_link0", "ghost") and allowed.allowed("panda_leftfinger", "panda_rightfinger")
    assert "ghost" in caplog.text and "ignored" in caplog.text


def test_default_state_is_collision_free(context):
    start = context.group.preferred
    assert context.checker().contacts(start) == []


def test_short_plan_from_the_preferred_configuration(context):
    start = context.group.preferred
    goal = start.copy()
    goal[: len(NUDGE)] += NUDGE
    result = context.plan_to_joints(goal[None], start=start)
    assert result.code == Code.SUCCESS, result.message
    np.testing.assert_allclose(result.path[0], start)
    np.testing.assert_allclose(result.path[-1], goal, atol=1e-4)
    assert result.trajectory.duration > 0
