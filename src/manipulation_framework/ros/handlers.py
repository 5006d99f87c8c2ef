"""Service handlers at the ROS edge: typed core errors become codes, nothing else reaches rospy."""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager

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


@contextmanager
def cancel_on_preempt(server) -> Iterator[threading.Event]:
    """An event set when the action server's goal is preempted (or ROS shuts down), watched every 5 ms
    until the block ends."""
    cancel, done = threading.Event(), threading.Event()

    def watch() -> None:
        while not done.is_set():
            if server.is_preempt_requested() or rospy.is_shutdown():
                cancel.set()
                return
            done.wait(0.005)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        yield cancel
    finally:
        done.set()


def yaml_mapping(text: str) -> dict | None:
    """A goal's `parameters` text as a mapping ('' is {}); None when it is not a YAML mapping."""
    try:
        value = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError:
        return None
    return value if isinstance(value, dict) else None


def finish(server, status: str, result, message: str) -> None:
    """The goal's one terminal state, by its status (succeeded, preempted, else aborted)."""
    if status == "succeeded":
        server.set_succeeded(result, message)
    elif status == "preempted":
        server.set_preempted(result, message)
    else:
        server.set_aborted(result, message)
