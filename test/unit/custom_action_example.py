"""A Python action the tests name in an actions configuration (python: {report: custom_action_example:ReportHeld})."""

from dataclasses import dataclass

from manipulation_framework.actions.base import Action


class ReportHeld(Action):
    """Says what the gripper holds, without moving."""

    name = "report"

    @dataclass(frozen=True)
    class Params:
        prefix: str = "the gripper holds"

    def execute(self) -> str:
        held = self.context.world.snapshot().held()
        return f"{self.params.prefix} {held.object.name if held else 'nothing'}"
