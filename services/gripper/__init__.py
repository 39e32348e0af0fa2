"""services/gripper: the grippers and their sensors, as a process of the launch set.

`python -m services.gripper` serves the `gripper` and `gripper/wait_for_event` actions and
publishes `gripper/events` and `gripper/<side>/signals`; `services.gripper.client.Gripper` is
how the executive and the benchmarks call it. See docs/gripper.md.
"""
