"""A MoveIt MotionPlanRequest as our planning takes it (issue 36): joint goals, pose goals as a position and
an orientation constraint on a link (any of several goals), the start state, the planner and its limits;
what cannot be served refused with the MoveItErrorCodes value MoveIt gives and a message."""

import numpy as np
import pytest
from geometry_msgs.msg import Pose
from moveit_msgs.msg import (
    Constraints,
    JointConstraint,
    MotionPlanRequest,
    OrientationConstraint,
    PositionConstraint,
)
from shape_msgs.msg import SolidPrimitive

from manipulation_framework.model.codes import Code
from manipulation_framework.model.geometry import matrix_to_quaternion
from manipulation_framework.planning.params import PlanningParams
from manipulation_framework.ros.moveit_requests import RequestRefused, motion_request

GROUP = "manipulator"


def request(**fields) -> MotionPlanRequest:
    msg = MotionPlanRequest(group_name=GROUP, **fields)
    return msg


def joint_goal(names, values) -> Constraints:
    return Constraints(
        joint_constraints=[
            JointConstraint(joint_name=n, position=v, tolerance_above=1e-3, tolerance_below=1e-3, weight=1.0)
            for n, v in zip(names, values)
        ]
    )


def pose_goal(link: str, matrix: np.ndarray, frame: str = "world") -> Constraints:
    position = PositionConstraint(link_name=link, weight=1.0)
    position.header.frame_id = frame
    position.constraint_region.primitives = [SolidPrimitive(type=SolidPrimitive.SPHERE, dimensions=[1e-3])]
    region = position.constraint_region
    region.primitive_poses = [Pose()]
    p = region.primitive_poses[0]
    p.position.x, p.position.y, p.position.z = matrix[:3, 3]
    p.orientation.w = 1.0
    orientation = OrientationConstraint(link_name=link, weight=1.0)
    orientation.header.frame_id = frame
    q = matrix_to_quaternion(matrix[:3, :3])
    o = orientation.orientation
    o.x, o.y, o.z, o.w = q
    orientation.absolute_x_axis_tolerance = orientation.absolute_y_axis_tolerance = 1e-3
    orientation.absolute_z_axis_tolerance = 1e-3
    return Constraints(position_constraints=[position], orientation_constraints=[orientation])


@pytest.fixture(scope="module")
def setting(ur10_cell):
    group = ur10_cell.group(GROUP)
    current = dict.fromkeys(ur10_cell.model.joints, 0.0)
    current.update(zip(group.joint_names, group.preferred))

    def planning_from(frame: str) -> np.ndarray:
        return ur10_cell.model.rigid_transform("world", frame) if frame else np.eye(4)

    return ur10_cell, group, current, planning_from


def test_joint_and_pose_goals_become_the_joint_goals_the_planner_may_reach(setting):
    robot, group, current, planning_from = setting
    target = np.array(group.preferred) + 0.2
    tcp = planning_from(group.config.base_link) @ group.fk(target)  # world <- the end link at `target`
    msg = request(goal_constraints=[joint_goal(group.joint_names[:2], target[:2]), pose_goal(group.end_link, tcp)])
    msg.start_state.joint_state.name = [group.joint_names[0]]
    msg.start_state.joint_state.position = [0.5]
    msg.planner_id, msg.allowed_planning_time, msg.max_velocity_scaling_factor = "RRTConnectkConfigDefault", 2.5, 0.4
    made = motion_request(msg, robot, PlanningParams(), current, planning_from)
    assert made.group is group and made.start[0] == 0.5 and np.allclose(made.start[1:], group.preferred[1:])
    first = made.goals[0]  # two joints constrained, the others where they start
    assert np.allclose(first[:2], target[:2]) and np.allclose(first[2:], group.preferred[2:])
    reached = [np.allclose(group.fk(q), group.fk(target), atol=1e-6) for q in made.goals[1:]]
    assert len(reached) >= 2 and all(reached)  # the pose's IK solutions, every one a goal
    params = made.params
    assert (params.planner_id, params.planning_time, params.max_velocity_scaling_factor) == (
        "RRTConnectkConfigDefault",
        2.5,
        0.4,
    )
    assert params.max_acceleration_scaling_factor == 1.0  # 0 in the request: the node's


def _nan_goal(group):
    goal = joint_goal(group.joint_names[:1], [float("nan")])
    return request(goal_constraints=[goal])


def _zero_quaternion(group, planning_from):
    goal = pose_goal(group.end_link, planning_from(group.config.base_link) @ group.fk(group.preferred))
    o = goal.orientation_constraints[0].orientation
    o.x = o.y = o.z = o.w = 0.0
    return request(goal_constraints=[goal])


@pytest.mark.parametrize(
    "make, code, message",
    [
        (
            lambda g, f: MotionPlanRequest(group_name="arm", goal_constraints=[Constraints()]),
            Code.INVALID_GROUP_NAME,
            r"unknown move group 'arm'",
        ),
        (
            lambda g, f: request(goal_constraints=[pose_goal("no_link", np.eye(4))]),
            Code.INVALID_LINK_NAME,
            r"link 'no_link' is not",
        ),
        (
            lambda g, f: request(goal_constraints=[joint_goal(g.joint_names, g.preferred)], planner_id="Magic"),
            Code.INVALID_GROUP_NAME,
            r"planner_id 'Magic': unknown planner 'Magic'",
        ),
        (lambda g, f: _nan_goal(g), Code.INVALID_GOAL_CONSTRAINTS, r"must be finite"),
        (lambda g, f: _zero_quaternion(g, f), Code.INVALID_GOAL_CONSTRAINTS, r"zero quaternion"),
        (lambda g, f: request(), Code.INVALID_GOAL_CONSTRAINTS, r"no goal_constraints"),
        (
            lambda g, f: request(goal_constraints=[joint_goal(["elbow"], [0.0])]),
            Code.INVALID_GOAL_CONSTRAINTS,
            r"joint 'elbow' is not in group 'manipulator'",
        ),
        (
            lambda g, f: request(
                goal_constraints=[joint_goal(g.joint_names, g.preferred)],
                path_constraints=joint_goal(g.joint_names[:1], [0.0]),
            ),
            Code.FAILURE,
            r"path_constraints are not supported",
        ),
        (
            lambda g, f: request(
                goal_constraints=[joint_goal(g.joint_names, g.preferred)], max_velocity_scaling_factor=1.5
            ),
            Code.FAILURE,
            r"within \[0, 1\]",
        ),
    ],
)
def test_what_cannot_be_served_is_refused_with_moveits_code(setting, make, code, message):
    robot, group, current, planning_from = setting
    with pytest.raises(RequestRefused, match=message) as refused:
        motion_request(make(group, planning_from), robot, PlanningParams(), current, planning_from)
    assert refused.value.code == code


def test_an_unknown_start_joint_is_an_invalid_robot_state(setting):
    robot, group, current, planning_from = setting
    msg = request(goal_constraints=[joint_goal(group.joint_names, group.preferred)])
    msg.start_state.joint_state.name, msg.start_state.joint_state.position = ["wheel"], [0.0]
    with pytest.raises(RequestRefused, match=r"joint 'wheel' is not in the robot") as refused:
        motion_request(msg, robot, PlanningParams(), current, planning_from)
    assert refused.value.code == Code.INVALID_ROBOT_STATE


def test_our_codes_are_moveits_values_where_moveit_has_the_name():
    from moveit_msgs.msg import MoveItErrorCodes

    shared = [code for code in Code if hasattr(MoveItErrorCodes, code.name)]
    assert {c.name for c in shared} >= {"SUCCESS", "FAILURE", "INVALID_GROUP_NAME", "NO_IK_SOLUTION", "PREEMPTED"}
    assert all(getattr(MoveItErrorCodes, c.name) == c.value for c in shared)
    own = [code for code in Code if not hasattr(MoveItErrorCodes, code.name)]
    taken = {getattr(MoveItErrorCodes, n) for n in dir(MoveItErrorCodes) if n.isupper()}
    assert not [c for c in own if c.value in taken]  # our own codes never take a value MoveIt gives another meaning


def test_a_planner_configuration_of_a_moveit_config_is_its_type_with_the_settings_it_takes():
    from moveit_msgs.msg import MotionPlanRequest

    from manipulation_framework.ros.moveit_requests import plan_params

    configs = {"FastRRT": ("geometric::RRTConnect", {"range": 0.5, "projection": "joints(a)"})}
    params = plan_params(MotionPlanRequest(planner_id="FastRRT"), PlanningParams(), configs)
    assert params.planner_id == "geometric::RRTConnect"
    assert params.planner_settings == {"range": 0.5}  # what RRTConnect takes (the other is named at load)
    with pytest.raises(RequestRefused) as refused:
        plan_params(MotionPlanRequest(planner_id="SlowRRT"), PlanningParams(), configs)
    assert refused.value.code == Code.INVALID_GROUP_NAME and "SlowRRT" in refused.value.message


def test_a_relative_jump_cuts_a_cartesian_path_where_a_step_outgrows_the_mean():
    from manipulation_framework.ros.moveit_requests import relative_jump_cut

    path = np.array([[0.0], [0.01], [0.02], [0.5], [0.51]])
    assert relative_jump_cut(path, 2.0) == 3  # the step to 0.5 is beyond twice the mean step
    assert relative_jump_cut(path, 10.0) == 5


def test_a_pose_goal_may_name_an_attached_objects_frame_or_subframe(setting):
    from manipulation_framework.model.geometry import transform
    from manipulation_framework.model.shapes import Sphere
    from manipulation_framework.scene.objects import AttachedObject, make_object

    robot, group, current, planning_from = setting
    held = make_object(
        "cup", [(Sphere(0.02), np.eye(4))], transform(None, [0.0, 0.0, 0.1]), {"rim": transform(None, [0.03, 0, 0])}
    )
    attached = {"cup": AttachedObject(held, group.end_link)}
    q = np.array(group.preferred) + 0.1
    end = planning_from(group.config.base_link) @ group.fk(q)
    for link, local in (("cup", held.pose), ("cup/rim", held.pose @ held.subframes["rim"])):
        msg = request(goal_constraints=[pose_goal(link, end @ local)])
        goals = motion_request(msg, robot, PlanningParams(), current, planning_from, attached=attached).goals
        assert min(np.abs(goals - q).max(axis=1)) < 1e-6, link
    with pytest.raises(RequestRefused) as refused:
        motion_request(
            request(goal_constraints=[pose_goal("cup/handle", end)]),
            robot,
            PlanningParams(),
            current,
            planning_from,
            attached=attached,
        )
    assert refused.value.code == Code.INVALID_LINK_NAME
