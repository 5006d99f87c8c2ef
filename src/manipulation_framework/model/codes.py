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
    TIMED_OUT = -6
    PREEMPTED = -7
    START_STATE_IN_COLLISION = -10
    START_STATE_VIOLATES_PATH_CONSTRAINTS = -11
    GOAL_IN_COLLISION = -12
    INVALID_GROUP_NAME = -15
    INVALID_GOAL_CONSTRAINTS = -16
    INVALID_ROBOT_STATE = -17
    INVALID_LINK_NAME = -18
    INVALID_OBJECT_NAME = -19
    FRAME_TRANSFORM_FAILURE = -21
    NO_IK_SOLUTION = -31
    # the framework's own (no MoveIt equivalent)
    DUPLICATE_NAME = -100
    UNKNOWN_NAME = -101
    INVALID_NAME = -102
    SHUTTING_DOWN = -103
    INVALID_OBJECT = -104
    OBJECT_ATTACHED = -105
    INVALID_REQUEST = -106


# Most specific first: the first matching class gives the code.
_ERROR_CODES: list[tuple[type[Exception], Code]] = [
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
    """The result code that reports `exc` (FAILURE when no specific code applies)."""
    for cls, code in _ERROR_CODES:
        if isinstance(exc, cls):
            return code
    return Code.FAILURE
