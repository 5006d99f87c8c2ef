"""ROS clients of a controller manager and of a configuration manager (real or simulated)."""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import TypeVar

import rospy
from configuration_msgs.srv import ListConfigurations, StartConfiguration, StopConfiguration
from controller_manager_msgs.srv import ListControllers, LoadController, SwitchController

from ..model.errors import ControlError
from ..sim.controller_manager import ControllerInfo

F = TypeVar("F", bound=Callable)


def answering(what: str) -> Callable[[F], F]:
    """A client method whose service failures (not available, an exception) raise ControlError naming `what`."""

    def wrap(method: F) -> F:
        @functools.wraps(method)
        def call(self, *args, **kwargs):
            try:
                return method(self, *args, **kwargs)
            except (rospy.ServiceException, rospy.ROSException) as exc:
                raise ControlError(f"the {what} at {self.namespace} did not answer: {exc}") from None

        return call

    return wrap


class ControllerManagerClient:
    """controller_manager_msgs services under `namespace` (ros_control's /controller_manager)."""

    def __init__(self, namespace: str = "/controller_manager", timeout: float = 5.0) -> None:
        self.namespace = namespace.rstrip("/")
        self.timeout = timeout
        self._list = rospy.ServiceProxy(self.namespace + "/list_controllers", ListControllers, persistent=False)
        self._load = rospy.ServiceProxy(self.namespace + "/load_controller", LoadController)
        self._switch = rospy.ServiceProxy(self.namespace + "/switch_controller", SwitchController)

    def wait(self) -> None:
        """Waits for the controller manager's services (rospy.ROSException after the timeout)."""
        rospy.wait_for_service(self.namespace + "/switch_controller", timeout=self.timeout)

    @answering("controller manager")
    def list(self) -> list[ControllerInfo]:
        """Loaded controllers, their states and claimed joints."""
        out = []
        for c in self._list().controller:
            claimed = c.claimed_resources[0] if c.claimed_resources else None
            resources = tuple(r for claim in c.claimed_resources for r in claim.resources)
            out.append(
                ControllerInfo(c.name, c.type, c.state, claimed.hardware_interface if claimed else "", resources)
            )
        return out

    @answering("controller manager")
    def load(self, name: str) -> tuple[bool, str]:
        """Loads a controller."""
        ok = self._load(name).ok
        return ok, f"loaded {name!r}" if ok else f"the controller manager could not load {name!r}"

    @answering("controller manager")
    def switch(self, start: Sequence[str], stop: Sequence[str], strictness: int) -> tuple[bool, str]:
        """One switch transaction."""
        ok = self._switch(
            start_controllers=list(start),
            stop_controllers=list(stop),
            strictness=strictness,
            start_asap=False,
            timeout=0.0,
        ).ok
        what = f"start {list(start)}, stop {list(stop)}"
        return ok, what if ok else f"the controller manager refused to {what}"


class ConfigurationClient:
    """configuration_msgs services of a configuration manager (cnr_ros_control's)."""

    def __init__(self, namespace: str = "/configuration_manager", timeout: float = 5.0) -> None:
        self.namespace = namespace.rstrip("/")
        self.timeout = timeout
        self._start = rospy.ServiceProxy(self.namespace + "/start_configuration", StartConfiguration)
        self._stop = rospy.ServiceProxy(self.namespace + "/stop_configuration", StopConfiguration)
        self._list = rospy.ServiceProxy(self.namespace + "/list_configurations", ListConfigurations)

    def wait(self) -> None:
        """Waits for the configuration manager's services (rospy.ROSException after the timeout)."""
        rospy.wait_for_service(self.namespace + "/start_configuration", timeout=self.timeout)

    @answering("configuration manager")
    def configurations(self) -> list[str]:
        """The configurations it knows."""
        return [c.name for c in self._list().configurations]

    @answering("configuration manager")
    def active(self) -> str | None:
        """The visible configuration whose controllers all run, if any."""
        running = [c for c in self._list().configurations if c.state == "running" and not c.hidden]
        return running[0].name if len(running) == 1 else None

    @answering("configuration manager")
    def start(self, name: str, strictness: int) -> tuple[bool, str]:
        """Starts a configuration."""
        ok = self._start(start_configuration=name, strictness=strictness).ok
        return ok, f"configuration {name!r} started" if ok else f"the configuration manager refused {name!r}"
