"""Service handlers at the ROS edge: typed core errors become codes, nothing else reaches rospy."""

from __future__ import annotations

import traceback
from collections.abc import Callable

import rospy
import yaml

from manipulation_framework.msg import ErrorCodes

from ..model.codes import Code, code_for
from ..model.errors import ManipulationError
from ..model.names import shown


def respond(response, action: Callable[[], str]):
    """Run `action`; fill code and message (typed errors become their codes)."""
    try:
        response.message = action()
        response.code = ErrorCodes(int(Code.SUCCESS))
    except ManipulationError as exc:
        response.code = ErrorCodes(int(code_for(exc)))
        response.message = str(exc)
        rospy.logwarn("%s", response.message)
    return response


def guarded(name: str, handler: Callable, response_class: type) -> Callable:
    """`handler` for rospy.Service: any exception becomes a FAILURE response with its message, never
    a ServiceException (the traceback goes to rosout)."""

    def serve(req):
        try:
            return handler(req)
        except Exception as exc:  # noqa: BLE001  (the client always gets an answer)
            rospy.logerr("%s: internal error:\n%s", name, traceback.format_exc())
            response = response_class()
            message = f"internal error in {name}: {type(exc).__name__}: {shown(str(exc))}"
            if hasattr(response, "code"):
                response.code = ErrorCodes(int(Code.FAILURE))
            if hasattr(response, "success"):
                response.success = False
            if hasattr(response, "message"):
                response.message = message
            return response

    return serve


def serve(name: str, kind: type, handler: Callable) -> rospy.Service:
    """rospy.Service `name` of service type `kind`, its handler `guarded`."""
    return rospy.Service(name, kind, guarded(name.lstrip("~"), handler, kind._response_class))


def yaml_mapping(text: str) -> dict | None:
    """A goal's `parameters` text as a mapping ('' is {}); None when it is not a YAML mapping."""
    try:
        value = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError:
        return None
    return value if isinstance(value, dict) else None
