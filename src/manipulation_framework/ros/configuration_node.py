"""Node `configuration_manager`: cnr_ros_control-style controller configurations over a controller
manager's services (the simulated cell's, or a real robot's).

Parameters: `~control_configurations` (else `control_configurations`; a list of {name, components: [{hardware_interface,
controller}], depends, hidden}, or one such list per arm by move group: one manager per arm, its services
under `~<arm>/`, switched independently), `~controller_manager` (namespace, /controller_manager),
`~initial_configuration` (started at start, with BEST_EFFORT, before the services are advertised), and
`~controller_manager_timeout` (s, 300). Services: `~start_configuration`, `~stop_configuration`,
`~list_configurations` (configuration_msgs).
"""

from __future__ import annotations

import sys
import time

import rospy
from configuration_msgs.msg import ConfigurationComponent
from configuration_msgs.srv import (
    ListConfigurations,
    ListConfigurationsResponse,
    StartConfiguration,
    StartConfigurationResponse,
    StopConfiguration,
    StopConfigurationResponse,
)

from ..model.errors import ManipulationError
from ..sim.configuration_manager import BEST_EFFORT, ConfigurationManager, parse_configurations
from .controller_clients import ControllerManagerClient
from .handlers import guarded
from .logging_bridge import forward_core_logging


class ConfigurationService:
    """The configuration_msgs services of a ConfigurationManager."""

    def __init__(self, manager: ConfigurationManager, namespace: str = "~") -> None:
        self.manager = manager
        services = [
            (namespace + "start_configuration", StartConfiguration, self.start),
            (namespace + "stop_configuration", StopConfiguration, self.stop),
            (namespace + "list_configurations", ListConfigurations, self.list),
        ]
        self._services = [rospy.Service(n, k, guarded(n, h, k._response_class)) for n, k, h in services]

    def start(self, req) -> StartConfigurationResponse:
        ok, message = self.manager.start(req.start_configuration, req.strictness)
        (rospy.loginfo if ok else rospy.logwarn)("start_configuration: %s", message)
        return StartConfigurationResponse(ok)

    def stop(self, req) -> StopConfigurationResponse:
        ok, message = self.manager.stop(req.strictness)
        (rospy.loginfo if ok else rospy.logwarn)("stop_configuration: %s", message)
        return StopConfigurationResponse(ok)

    def list(self, req) -> ListConfigurationsResponse:
        return ListConfigurationsResponse(
            [
                ConfigurationComponent(
                    name=c.name,
                    state=c.state,
                    type="configuration",
                    hardware_interfaces=list(c.hardware_interfaces),
                    controllers=list(c.controllers),
                    hidden=c.hidden,
                )
                for c in self.manager.list()
            ]
        )


def main() -> int:
    """Serve until shutdown, once the initial configuration runs; exit 1 on an invalid configuration or
    when the controller manager does not answer or refuses the initial configuration within the timeout."""
    rospy.init_node("configuration_manager")
    forward_core_logging()
    # the robot's driver may take minutes to come up (the simulated cell builds its pair tables on a
    # machine's first run): wait for it as a driver's spawner would
    wait = float(rospy.get_param("~controller_manager_timeout", 300.0))
    controllers = ControllerManagerClient(rospy.get_param("~controller_manager", "/controller_manager"), wait)
    try:
        name = "~control_configurations" if rospy.has_param("~control_configurations") else "control_configurations"
        data = rospy.get_param(name, None)
        # one list per arm (by move group): one manager each, at ~<arm>/, switched independently
        per_arm = sorted(data.items()) if isinstance(data, dict) else [("", data)]
        lists = {
            arm: parse_configurations(d, rospy.resolve_name(f"{name}/{arm}" if arm else name)) for arm, d in per_arm
        }
        rospy.loginfo("configuration_manager: waiting for the controller manager at %s", controllers.namespace)
        controllers.wait()
        managers = {arm: ConfigurationManager(c, controllers) for arm, c in lists.items()}
    except ManipulationError as exc:
        return _fatal(f"invalid configuration: {exc}")
    except rospy.ROSException as exc:
        return _fatal(f"no controller manager at {controllers.namespace}: {exc}")
    initial = rospy.get_param("~initial_configuration", "")
    if initial:  # started before the services are advertised: whoever finds them finds it running
        deadline = time.monotonic() + wait
        for arm, manager in managers.items():
            while True:
                try:
                    ok, message = manager.start(initial, BEST_EFFORT)
                except ManipulationError as exc:
                    ok, message = False, str(exc)
                if ok:
                    rospy.loginfo(
                        "configuration_manager: %sinitial configuration: %s", f"{arm}: " if arm else "", message
                    )
                    break
                if time.monotonic() > deadline or rospy.is_shutdown():
                    return _fatal(f"the initial configuration {initial!r} did not start: {message}")
                rospy.logwarn_throttle(5.0, f"configuration_manager: initial configuration not started yet: {message}")
                time.sleep(0.5)
    services = [ConfigurationService(m, f"~{arm}/" if arm else "~") for arm, m in managers.items()]
    rospy.loginfo(
        "configuration_manager ready: %s",
        "; ".join(f"{a or 'every arm'}: {sorted(m.configurations)}" for a, m in managers.items()),
    )
    rospy.spin()
    del services
    return 0


def _fatal(message: str) -> int:
    rospy.logfatal("configuration_manager: %s", message)
    rospy.signal_shutdown(message)
    return 1


if __name__ == "__main__":
    sys.exit(main())
