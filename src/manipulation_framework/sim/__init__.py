"""The simulated cell: joints, controllers, controller and configuration managers, gripper, tool, world."""
