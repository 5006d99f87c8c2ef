"""Result codes shared by the core and the ROS API (msg/ErrorCodes.msg has the same values)."""

from __future__ import annotations

from enum import IntEnum

from . import errors


class Code(IntEnum):
    """Outcome of a request, numbered as moveit_msgs/MoveItErrorCodes where MoveIt has one."""

    SUCCESS = 1
    FAILURE = 99999
    PLANNING_FAILED = -1
    INVALID_MOTION_PLAN = -2
    CONTROL_FAILED = -4
    TIMED_OUT = -6
    PREEMPTED = -7
    START_STATE_IN_COLLISION = -10
    START_STATE_VIOLATES_PATH_CONSTRAINTS = -11
    GOAL_IN_COLLISION = -12
    GOAL_CONSTRAINTS_VIOLATED = -14
    INVALID_GROUP_NAME = -15
    INVALID_GOAL_CONSTRAINTS = -16
    INVALID_ROBOT_STATE = -17
    INVALID_LINK_NAME = -18
    INVALID_OBJECT_NAME = -19
    FRAME_TRANSFORM_FAILURE = -21
    START_STATE_INVALID = -26
    NO_IK_SOLUTION = -31
    # the framework's own (no MoveIt equivalent)
    DUPLICATE_NAME = -100
    UNKNOWN_NAME = -101
    INVALID_NAME = -102
    SHUTTING_DOWN = -103
    INVALID_OBJECT = -104
    OBJECT_ATTACHED = -105
    INVALID_REQUEST = -106
    UNKNOWN_SKILL = -107
    UNKNOWN_CONFIGURATION = -108
    UNKNOWN_CONTROLLER = -109
    UNKNOWN_JOINT = -110
    UNKNOWN_TOOL = -111
    JOINTS_MISMATCH = -112
    INVALID_GRIPPER_COMMAND = -113
    GRIPPER_FAILED = -114
    TOOL_FAILED = -115
    NO_OBJECTS_FOUND = -116
    UNKNOWN_BOX = -117
    UNKNOWN_SLOT = -118
    ALREADY_HOLDING = -119
    NOTHING_HELD = -120
    FULL = -121
    GRASP_FAILED = -122
    NO_REACHABLE_GRASP = -123
    UNKNOWN_ACTION = -124
    BOX_NOT_EMPTY = -125
    POINT_CLOUD_TIMEOUT = -126
    UNKNOWN_CLOUD_FRAME = -127
    EMPTY_POINT_CLOUD = -128
    UNKNOWN_MOVE = -129
    UNKNOWN_HEURISTIC = -130
    INVALID_PIPELINE = -131
    BUSY = -132
    WORLD_MODEL_MISMATCH = -133


# Most specific first: the first matching class gives the code.
_ERROR_CODES: list[tuple[type[Exception], Code]] = [
    (errors.PointCloudTimeoutError, Code.POINT_CLOUD_TIMEOUT),
    (errors.UnknownCloudFrameError, Code.UNKNOWN_CLOUD_FRAME),
    (errors.EmptyPointCloudError, Code.EMPTY_POINT_CLOUD),
    (errors.UnknownMoveError, Code.UNKNOWN_MOVE),
    (errors.UnknownHeuristicError, Code.UNKNOWN_HEURISTIC),
    (errors.PipelineConfigError, Code.INVALID_PIPELINE),
    (errors.ConfigError, Code.INVALID_REQUEST),  # a request's content refused by a file's parser
    (errors.UnknownSkillError, Code.UNKNOWN_SKILL),
    (errors.UnknownActionError, Code.UNKNOWN_ACTION),
    (errors.UnknownConfigurationError, Code.UNKNOWN_CONFIGURATION),
    (errors.UnknownControllerError, Code.UNKNOWN_CONTROLLER),
    (errors.UnknownJointError, Code.UNKNOWN_JOINT),
    (errors.UnknownToolError, Code.UNKNOWN_TOOL),
    (errors.JointsMismatchError, Code.JOINTS_MISMATCH),
    (errors.GripperCommandError, Code.INVALID_GRIPPER_COMMAND),
    (errors.ControlError, Code.CONTROL_FAILED),
    (errors.UnknownGroupError, Code.INVALID_GROUP_NAME),
    (errors.TransformError, Code.FRAME_TRANSFORM_FAILURE),
    (errors.DuplicateNameError, Code.DUPLICATE_NAME),
    (errors.UnreachableError, Code.NO_IK_SOLUTION),
    (errors.ShuttingDownError, Code.SHUTTING_DOWN),
    (errors.InvalidNameError, Code.INVALID_NAME),
    (errors.InvalidObjectError, Code.INVALID_OBJECT),
    (errors.ObjectAttachedError, Code.OBJECT_ATTACHED),
    (errors.InvalidRequestError, Code.INVALID_REQUEST),
    (errors.UnknownLinkError, Code.INVALID_LINK_NAME),
    (errors.ChainError, Code.FRAME_TRANSFORM_FAILURE),
    (errors.InvalidPoseError, Code.INVALID_GOAL_CONSTRAINTS),
    (errors.InvalidJointStateError, Code.INVALID_ROBOT_STATE),
    (errors.UnknownNameError, Code.UNKNOWN_NAME),
    (errors.ManipulationError, Code.FAILURE),
]


def code_for(exc: Exception) -> Code:
    """The result code that reports `exc`: the code a CodedError carries, else by its class (FAILURE
    when no specific code applies)."""
    if isinstance(exc, errors.CodedError) and exc.code is not None:
        return Code(exc.code)
    for cls, code in _ERROR_CODES:
        if isinstance(exc, cls):
            return code
    return Code.FAILURE
