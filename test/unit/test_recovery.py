"""Nothing strands the user, in process on the simulated cell: a cancel in any phase of a pick or a place
leaves a cell the next action starts from (and the world model as the cell is); the world model is checked
against the gripper before anything moves, a place that releases nothing is not a success, and
reconcile_world_model settles a disagreement; a pick takes an object back from a single slot, and an object
that left the world model is answered with where it was last."""

import threading
import time

import numpy as np
import pytest
from conftest import arm_speed, demo_stack

from manipulation_framework.actions.world_file import world_state_to_dict
from manipulation_framework.model.codes import Code
from manipulation_framework.model.errors import ManipulationError
from manipulation_framework.model.geometry import transform
from manipulation_framework.model.world_model import WorldObject
from manipulation_framework.skills.base import SkillStatus
from manipulation_framework.testing import CANCELS, model_objects, world_disagreements


@pytest.fixture
def stack(ur10_cell, tmp_path):
    s = demo_stack(ur10_cell, tmp_path)
    yield s
    s.close()


def arm(stack):
    return stack.skills.context.joint_states.positions(stack.robot.group("manipulator").joint_names)


def agrees(stack):
    """The world model is what the simulated cell holds, and where it has its objects."""
    held = stack.cell.world.held()
    truth = [(o.name, o.pose) for o in stack.cell.world.objects()]
    problems = world_disagreements(model_objects(stack.world.snapshot()), truth, held.name if held else "")
    assert not problems, problems


def cancel_in(stack, name, params, phase, delay):
    """Runs an action and cancels it `delay` s after it reports `phase`; its result."""
    cancel, seen, out = threading.Event(), threading.Event(), {}

    def watch(p):
        if p == phase:
            seen.set()

    worker = threading.Thread(target=lambda: out.update(r=stack.actions.run(name, params, cancel, watch)))
    worker.start()
    assert seen.wait(60), f"{name} never reached {phase!r}"
    time.sleep(delay)
    cancel.set()
    worker.join(60)
    return out["r"]


def test_a_cancel_in_any_phase_of_pick_and_place_leaves_a_cell_the_next_action_starts_from(stack):
    in_contact = set()
    for step in CANCELS:
        name, phase, held = step.action, step.phase, step.holding
        if step.first is not None:
            assert stack.actions.run(*step.first)
        result = cancel_in(stack, name, step.params, phase, step.delay)
        assert result.code == Code.PREEMPTED and result.status is SkillStatus.PREEMPTED, (phase, result.message)
        assert phase in result.message, result.message
        time.sleep(0.3)
        assert arm_speed(stack) < 0.01, f"{name} {phase}: the arm still moves"
        assert result.holding == held, (name, phase, result.holding, result.message)
        assert (f"the gripper holds {held!r}" if held else "the gripper holds nothing") in result.message
        agrees(stack)
        if result.retreat:
            in_contact.add(f"{name} {phase}")
            assert "first leaves along its leave line" in result.message
        after = stack.actions.run(step.next_action, step.next_params)
        assert after, f"after a cancel while {phase}: {after.message}"
        if result.retreat:  # it left the contact first, along the location's leave line
            assert after.skills[0].skill == "move_to" and after.skills[0].data["location"] == result.retreat
        assert stack.world.snapshot().retreat is None
        agrees(stack)
    # inside a grasp's or a slot's straight lines a cancel leaves a retreat; outside them, none
    assert {
        "pick approaching the grasp",
        "pick grasping",
        "place going to the release",
        "place releasing",
    } <= in_contact
    assert not {"pick going to the approach", "place going to the approach"} & in_contact


def test_a_retreat_survives_a_restart(ur10_cell, tmp_path, stack):
    result = cancel_in(stack, "pick", {"object_names": ["cube_1"]}, "approaching the grasp", 0.3)
    assert result.retreat == result.grasp and result.grasp.startswith("cube_1/grasp"), result.message
    stack.close()
    again = demo_stack(ur10_cell, tmp_path)
    try:
        assert again.world.snapshot().retreat.location == result.retreat
    finally:
        again.close()


def test_a_gripper_that_lost_its_object_stops_every_action_until_reconciled(stack):
    assert stack.actions.run("pick", {"object_names": ["cube_1"]})
    stack.cell.world.reset()  # an operator takes the cube from the gripper (and puts it back in its box)
    time.sleep(0.6)  # the fingers close on to nothing
    before, joints = world_state_to_dict(stack.world.snapshot()), arm(stack)
    for name, params in [("place", {"slot_names": ["tray_0"]}), ("go_to", {"location_names": ["home"]})]:
        refused = stack.actions.run(name, params)
        assert refused.code == Code.WORLD_MODEL_MISMATCH, refused.message
        assert "holds 'cube_1'" in refused.message and "reconcile_world_model" in refused.message
        assert "mm" in refused.message and not refused.skills  # both sides said; nothing moved
    assert world_state_to_dict(stack.world.snapshot()) == before and np.allclose(arm(stack), joints, atol=1e-6)
    # the gripper is closed on nothing: it cannot be holding the cube
    with pytest.raises(ManipulationError) as info:
        stack.actions.reconcile("cube_1")
    assert "fits no grasp" in str(info.value)
    assert world_state_to_dict(stack.world.snapshot()) == before
    assert "left the world model" in stack.actions.reconcile("")
    assert "cube_1" not in stack.world.snapshot().objects and "cube_1" not in stack.scene.snapshot().attached
    assert stack.actions.run("go_to", {"location_names": ["home"]})


def test_a_place_whose_object_was_lost_on_the_way_releases_nothing_and_is_not_a_success(stack):
    assert stack.actions.run("pick", {"object_names": ["cube_2"]})
    cancel, out = threading.Event(), {}

    def watch(phase):
        if phase == "going to the release":
            stack.cell.world.reset()  # it slips out of the gripper on the way down

    worker = threading.Thread(
        target=lambda: out.update(r=stack.actions.run("place", {"slot_names": ["tray_0"]}, cancel, watch))
    )
    worker.start()
    worker.join(60)
    result = out["r"]
    assert result.code == Code.WORLD_MODEL_MISMATCH and "nothing was placed" in result.message, result.message
    assert "releasing" not in [o.skill for o in result.skills]
    state = stack.world.snapshot()
    assert state.held().object.name == "cube_2" and not state.slots["tray_0"].objects  # not put, not counted


def test_the_gripper_reconciled_to_hold_an_object_of_a_box_attaches_it_where_it_holds_it(stack):
    assert stack.actions.run("pick", {"object_names": ["cube_1"]})
    held = stack.cell.world.held().name
    assert held == "cube_1"
    # the world model lost track of it (an operator removed it), the gripper still holds it
    stack.world.reconcile("")
    template = stack.world.snapshot().objects["cube_2"].object
    cube = WorldObject("cube_1", "cube", template.grasps, template.shapes)
    stack.world.add_objects("box_a", [(cube, transform(None, (0.5, 0.36, 0.82)))])
    assert stack.actions.reconcile("cube_1").startswith("the gripper holds 'cube_1'")
    assert "cube_1" in stack.scene.snapshot().attached
    assert stack.actions.run("place", {"slot_names": ["tray_0"]})
    agrees(stack)


def test_a_pick_takes_an_object_back_from_a_single_slot_and_says_where_an_object_went(stack):
    run = stack.actions.run
    assert run("pick", {"object_names": ["cube_1"]}) and run("place", {"slot_names": ["tray_0"]})
    # by type: the boxes only (a repeated mission step ends when they are empty)
    by_type = run("pick", {"object_types": ["cube"], "box_names": ["box_b"]})
    assert by_type.object == "cube_3" and by_type and run("place", {"slot_names": ["conveyor"]})
    # by name, or with the slot named as where to pick from: from the slot
    back = run("pick", {"object_names": ["cube_1"]})
    assert back and back.box == "" and "from slot 'tray_0'" in back.message, back.message
    assert stack.world.snapshot().slots["tray_0"].objects == ()  # the slot has room again
    assert run("place", {"slot_names": ["tray_1"]})
    named = run("pick", {"object_types": ["cube"], "box_names": ["tray_1"]})
    assert named and named.object == "cube_1", named.message
    assert run("place", {"slot_names": ["conveyor"]})
    agrees(stack)
    # gone: carried away by the conveyor; the answer says so
    gone = run("pick", {"object_names": ["cube_1"]})
    assert gone.code == Code.INVALID_OBJECT_NAME and "placed on slot 'conveyor'" in gone.message, gone.message
    never = run("pick", {"object_names": ["cube_9"]})
    assert "never was" in never.message, never.message
