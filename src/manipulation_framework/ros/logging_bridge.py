"""Forwarding the core's `logging` records to rosout."""

from __future__ import annotations

import logging

import rospy

_LEVELS = [
    (logging.ERROR, rospy.logerr),
    (logging.WARNING, rospy.logwarn),
    (logging.INFO, rospy.loginfo),
    (logging.NOTSET, rospy.logdebug),
]


class RosoutHandler(logging.Handler):
    """A logging handler that writes each record through rospy's log functions."""

    def emit(self, record: logging.LogRecord) -> None:
        message = f"[{record.name}] {self.format(record)}"
        for level, log in _LEVELS:
            if record.levelno >= level:
                log(message)
                return


def forward_core_logging(level: int = logging.INFO) -> None:
    """Route the `manipulation_framework` logger tree to rosout."""
    logger = logging.getLogger("manipulation_framework")
    logger.setLevel(level)
    logger.addHandler(RosoutHandler())
    logger.propagate = False
