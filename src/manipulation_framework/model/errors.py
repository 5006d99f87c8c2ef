"""Typed exceptions of the core; the ROS edge turns them into result codes (model/codes.py).

Most errors get their code from their class (`codes.code_for`). A failure whose code is only known
where it happens (a plan's own code, a request the world model refuses, a step of the pipeline)
raises `CodedError`, which carries it; so does `ConfigError`, for the parts of files that requests
carry too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .codes import Code


class ManipulationError(Exception):
    """Base class of every error raised by the framework core."""


class CodedError(ManipulationError):
    """A failure that carries its result code: `code` (a codes.Code; None: the code of its class) and
    the message (`str(exc)`, also `message`). The one such type, for every layer; a subclass adds
    nothing but a name, where an `except` must tell it from the others."""

    def __init__(self, code: Code | None, message: str = "") -> None:
        super().__init__(message)
        self.code = code

    @property
    def message(self) -> str:
        return str(self.args[0]) if self.args else ""

    def __reduce__(self) -> tuple[Any, ...]:  # pickled with its code (Exception's would pass the message only)
        return (_rebuilt, (type(self), self.code, self.message), self.__dict__)


def _rebuilt(cls: type[CodedError], code: Code | None, message: str) -> CodedError:
    error = cls.__new__(cls)
    CodedError.__init__(error, code, message)
    return error


class ConfigError(CodedError):
    """A configuration file or value is invalid. Its code is the one it has in a request (None:
    INVALID_REQUEST), for the parts of files that requests carry too (a world model's objects); it
    comes after the message, as most configuration errors have none."""

    def __init__(self, message: str = "", code: Code | None = None) -> None:
        super().__init__(code, message)


class RobotModelError(ManipulationError):
    """A robot description is missing, malformed or inconsistent."""


class UnknownLinkError(RobotModelError):
    """A link name does not exist in the robot model."""


class ChainError(RobotModelError):
    """Two links do not form a serial kinematic chain."""


class UnknownGroupError(ManipulationError):
    """A move group name is not configured."""


class InvalidPoseError(ManipulationError, ValueError):
    """A pose has NaN/inf values, a zero quaternion or a wrong shape."""


class InvalidJointStateError(ManipulationError, ValueError):
    """A joint configuration has the wrong size or non-finite values."""


class UnknownNameError(ManipulationError, KeyError):
    """A name asked of a registry is not registered."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class TransformError(ManipulationError):
    """A frame could not be resolved to the planning frame (unknown frame, TF timeout)."""


class DuplicateNameError(ManipulationError, ValueError):
    """A name that must be unique is already taken."""


class UnreachableError(ManipulationError):
    """A pose (of a location) has no IK solution for a move group."""


class ShuttingDownError(ManipulationError):
    """A request arrived while the node shuts down."""


class InvalidNameError(ManipulationError, ValueError):
    """A name is empty or malformed."""


class InvalidObjectError(ManipulationError, ValueError):
    """A collision object's shapes, sizes, meshes or poses are invalid."""


class ObjectAttachedError(ManipulationError):
    """A request treats an object attached to the robot as a world object."""


class InvalidRequestError(ManipulationError, ValueError):
    """A request is malformed: an empty list, an unknown option, a field out of range."""


class UnknownSkillError(UnknownNameError):
    """No skill is registered under this name."""


class UnknownActionError(UnknownNameError):
    """No action (built-in, YAML-declared or Python) has this name."""


class UnknownConfigurationError(UnknownNameError):
    """No controller configuration has this name."""


class UnknownControllerError(UnknownNameError):
    """No controller of this name can be reached."""


class UnknownJointError(UnknownNameError):
    """A joint name is not one of the robot's or the controller's."""


class UnknownToolError(UnknownNameError):
    """No tool has this id."""


class JointsMismatchError(ManipulationError, ValueError):
    """A trajectory's joints are not those of the controller it is for."""


class GripperCommandError(ManipulationError, ValueError):
    """A gripper opening or effort is out of the gripper's range."""


class ControlError(ManipulationError):
    """The robot's controllers or their managers did not answer, or refused."""


class PointCloudTimeoutError(ManipulationError):
    """No point cloud arrived on a topic within the timeout."""


class UnknownCloudFrameError(TransformError):
    """A point cloud's frame cannot be transformed to the planning frame."""


class EmptyPointCloudError(ManipulationError):
    """A point cloud has no points left (after filtering, or from the start)."""


class UnknownMoveError(UnknownNameError):
    """A named move is not in the pipeline's moves."""


class PipelineConfigError(ConfigError):
    """A pipeline file is malformed: names the file, the key and the reason."""


class UnknownHeuristicError(PipelineConfigError, UnknownNameError):
    """A pipeline file names a heuristic that is not registered."""
