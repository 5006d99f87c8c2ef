"""Registries take a plug-in's name from the plug-in (issue 37): written once, in its `name` (or the
registry's key attribute), a function's by its name; unknown and duplicate names refused."""

import pytest

import manipulation_framework.actions.library
import manipulation_framework.actions.scene_objects
import manipulation_framework.pipeline.library
import manipulation_framework.skills.library  # noqa: F401  (these register the shipped plug-ins)
from manipulation_framework.actions.base import ACTIONS
from manipulation_framework.model.errors import DuplicateNameError, InvalidNameError, UnknownNameError
from manipulation_framework.model.registry import Registry
from manipulation_framework.pipeline.heuristic import HEURISTICS
from manipulation_framework.sim.controllers import CONTROLLER_TYPES
from manipulation_framework.skills.base import SKILLS


class Plugin:
    name = ""


def test_the_bare_decorator_registers_a_class_under_its_own_name():
    registry = Registry("widget")

    @registry.register
    class Spinner(Plugin):
        name = "spinner"

    assert Spinner.name == "spinner"  # the decorator gives the class back
    assert registry.get("spinner") is Spinner
    assert registry.names() == ["spinner"] and "spinner" in registry and list(registry) == [("spinner", Spinner)]


def test_a_function_is_registered_under_its_name_and_a_key_can_be_another_attribute():
    functions = Registry("filter")

    @functions.register
    def voxel(points):
        return points

    assert functions.get("voxel") is voxel

    types = Registry("controller type", key="type_name")

    @types.register
    class Arm:
        type_name = "position_controllers/JointTrajectoryController"
        name = "not this"

    assert types.names() == ["position_controllers/JointTrajectoryController"]


def test_a_class_without_a_name_of_its_own_is_refused_when_it_registers():
    registry = Registry("widget")
    with pytest.raises(InvalidNameError, match=r"widget .*Nameless.* has no name of its own"):

        @registry.register
        class Nameless(Plugin):  # inherits the base's empty name
            pass

    assert registry.names() == []


def test_an_explicit_name_is_for_things_without_one_and_must_agree_with_a_class_name():
    registry = Registry("planner")
    spec = object()
    assert registry.register("RRTConnect")(spec) is spec
    assert registry.get("RRTConnect") is spec

    class Kdl(Plugin):
        name = "kdl_numeric"

    registry.register("kdl_numeric")(Kdl)
    with pytest.raises(InvalidNameError, match=r"is called 'kdl_numeric': it cannot be registered as 'kdl'"):
        registry.register("kdl")(Kdl)
    assert registry.names() == ["RRTConnect", "kdl_numeric"]


def test_a_name_registered_twice_is_refused_and_the_first_kept():
    registry = Registry("skill")

    @registry.register
    class First(Plugin):
        name = "wait"

    class Second(Plugin):
        name = "wait"

    with pytest.raises(DuplicateNameError, match=r"^skill 'wait' is registered twice$") as info:
        registry.register(Second)
    assert isinstance(info.value, ValueError)
    assert registry.get("wait") is First


def test_an_unknown_name_lists_the_known_ones():
    registry = Registry("heuristic")
    for n in ("Planning", "MoveRobot"):
        registry.register(n)(object())
    with pytest.raises(UnknownNameError) as info:
        registry.get("Planing")
    assert isinstance(info.value, KeyError)
    assert str(info.value) == "unknown heuristic 'Planing' (known: MoveRobot, Planning)"


@pytest.mark.parametrize("registry", [SKILLS, ACTIONS, HEURISTICS, CONTROLLER_TYPES], ids=lambda r: r.kind)
def test_every_shipped_plug_in_is_registered_under_the_name_it_gives_itself(registry):
    assert len(registry.names()) >= 4
    for name, plugin in registry:
        assert getattr(plugin, registry.key) == name
