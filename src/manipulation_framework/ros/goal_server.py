"""Action servers whose goals move one arm: at most one goal of the arm runs at a time, over all of its
servers (pick, place, go_to, execute_action, run_skill, plan_and_move).

A goal that arrives while another goal of the arm runs is rejected at once, its result's code BUSY and
a message naming the goal that runs and its phase; with `queue_goals` it is accepted and waits its turn
instead, its feedback saying behind what. Unlike actionlib's SimpleActionServer, a new goal never
preempts the one that runs, and no goal waits without a word. Every goal ends in exactly one terminal
state, whatever its callback does; a cancel (or ROS shutting down) sets the running goal's cancel event.
"""

from __future__ import annotations

import collections
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import actionlib
import rospy

from ..model.codes import Code
from ..model.names import shown


@dataclass(eq=False)
class Goal:
    """One accepted goal: its handle, its server, its cancel event and what it is doing now."""

    handle: Any  # actionlib ServerGoalHandle
    server: GoalServer
    cancel: threading.Event = field(default_factory=threading.Event)
    phase: str = "starting"
    started: float = field(default_factory=time.monotonic)
    finished: bool = False
    arm: ArmGoals | None = None  # the arm whose goals this one waits behind (set when it arrives)

    @property
    def id(self) -> str:
        return self.handle.get_goal_id().id

    @property
    def msg(self):
        """The goal message."""
        return self.handle.get_goal()

    def feedback(self, message, phase: str = "") -> None:
        """Publishes feedback; `phase` is what a rejected goal is told this one is doing."""
        if phase:
            self.phase = phase
        self.handle.publish_feedback(message)

    def finish(self, status: str, result, text: str) -> None:
        """The goal's one terminal state: succeeded, preempted, else aborted (a second call is ignored). The
        arm is free before the client hears of it, so a goal it sends next is not refused as busy."""
        if self.finished:
            return
        self.finished = True
        self.server.live.pop(self.id, None)
        following = self.arm.release(self)
        if status == "succeeded":
            self.handle.set_succeeded(result, text)
        elif status == "preempted":
            self.handle.set_canceled(result, text)
        else:
            self.handle.set_aborted(result, text)
        if following is not None:
            following.server._start(following)

    def describe(self) -> str:
        return f"{self.server.label} ({self.phase}, for {time.monotonic() - self.started:.1f} s)"


class ArmGoals:
    """The goals of one arm's servers: the one that runs, and those queued behind it."""

    def __init__(self, arm: str, queue: bool = False, watch_shutdown: bool = True) -> None:
        self.arm, self.queue = arm, queue
        self.running: Goal | None = None
        self.waiting: collections.deque[Goal] = collections.deque()
        self.lock = threading.Lock()
        if watch_shutdown:  # a lane made for one goal is left to its server's shutdown
            rospy.on_shutdown(self.stop)

    def release(self, goal: Goal) -> Goal | None:
        """`goal` ended: the next queued goal runs (returned, to be started), else the arm is free."""
        with self.lock:
            if self.running is not goal:
                return None
            self.running = self.waiting.popleft() if self.waiting else None
            following = self.running
        if following is not None:
            following.phase = "starting"
            following.started = time.monotonic()
        return following

    def stop(self) -> None:
        """Cancels every goal (ROS is shutting down)."""
        with self.lock:
            goals = ([self.running] if self.running else []) + list(self.waiting)
        for goal in goals:
            goal.cancel.set()


class GoalServer:
    """An action server of one arm (`arm`, or a function of the goal message that says which: several
    arms' goals on one server): `execute(goal)` runs each goal (in a thread of its own) and ends it
    through `goal.finish`; `result(code, message)` makes the result of a goal refused or canceled
    before it ran, `feedback(text)` the feedback of a queued one."""

    def __init__(
        self,
        name: str,
        spec: type,
        execute: Callable[[Goal], None],
        arm: ArmGoals | Callable[[Any], ArmGoals],
        result: Callable[[Code, str], Any],
        feedback: Callable[[str], Any],
    ) -> None:
        self.label = rospy.resolve_name(name).rsplit("/", 1)[-1]
        self.execute, self.result, self.queued_feedback = execute, result, feedback
        self.arm_of = (lambda _msg: arm) if isinstance(arm, ArmGoals) else arm
        self.live: dict[str, Goal] = {}  # accepted goals not yet ended, by id
        self._stopping = False
        rospy.on_shutdown(self._stop)
        self.server = actionlib.ActionServer(name, spec, self._on_goal, self._on_cancel, auto_start=False)
        self.server.start()

    def _stop(self) -> None:
        for goal in list(self.live.values()):
            goal.cancel.set()

    def _on_goal(self, handle) -> None:
        arm = self.arm_of(handle.get_goal())
        goal = Goal(handle, self, arm=arm)
        # accepted under the arm's lock: a goal queued here cannot be started (and ended) before it is
        # accepted by the goal that ends meanwhile (actionlib holds this server's lock around this call)
        with arm.lock:
            running = arm.running
            if running is None:
                arm.running = goal
                self.live[goal.id] = goal
                handle.set_accepted("running")
            elif arm.queue:
                arm.waiting.append(goal)
                self.live[goal.id] = goal
                goal.phase = "queued"
                text = f"queued behind {running.describe()}"
                handle.set_accepted(text)
                handle.publish_feedback(self.queued_feedback(text))
            else:
                message = (
                    f"{self.label}: refused, the arm {arm.arm!r} is busy with {running.describe()}; send it "
                    "again when that goal ends, or cancel that goal (queue_goals: true queues goals instead)"
                )
                handle.set_rejected(self.result(Code.BUSY, message), message)
                rospy.logwarn("%s", message)
                return
        if running is None:
            self._start(goal)
        else:
            rospy.loginfo("%s: %s", self.label, text)

    def _on_cancel(self, handle) -> None:
        goal_id = handle.get_goal_id().id
        goal = self.live.get(goal_id)
        if goal is None:
            return
        arm = goal.arm
        with arm.lock:
            queued = goal if goal in arm.waiting else None
            if queued is not None:
                arm.waiting.remove(queued)
            running = goal if arm.running is goal else None
        if queued is not None:
            queued.finish("preempted", self.result(Code.PREEMPTED, "canceled while queued"), "canceled while queued")
        elif running is not None:
            running.cancel.set()

    def _start(self, goal: Goal) -> None:
        threading.Thread(target=goal.server._run, args=(goal,), name=f"goal {goal.server.label}", daemon=True).start()

    def _run(self, goal: Goal) -> None:
        try:
            if rospy.is_shutdown():
                goal.cancel.set()
            self.execute(goal)
        except Exception as exc:  # noqa: BLE001  (the goal still ends, with what went wrong)
            rospy.logerr("%s: internal error:\n%s", self.label, traceback.format_exc())
            message = f"internal error in {self.label}: {type(exc).__name__}: {shown(str(exc))}"
            goal.finish("aborted", self.result(Code.FAILURE, message), message)
        finally:
            if not goal.finished:
                message = f"{self.label}: ended without a result"
                goal.finish("aborted", self.result(Code.FAILURE, message), message)
