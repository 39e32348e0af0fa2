"""The robot's functions, one process each: arm, gripper, base, perception, diagnostics."""
