"""The arm service: the PR2's arms, torso and head as ROS 1-style actions over LCM.

`python -m services.arm` runs it; `services.arm.client.ArmClient` calls it; docs/arm.md
lists every action, its goal fields, units and errors.
"""
