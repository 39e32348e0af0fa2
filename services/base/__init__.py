"""Base navigation: an occupancy map of the home, localization against it, navigate and navigate_refined.

`python -m services.base` runs the service; `python -m sim_bridge.build_map` makes the map
once from a home's scene; `services.base.client.BaseClient` is how other processes use it.
See docs/base.md.
"""
POSE_CHANNEL = "base/pose"
INITIAL_POSE_CHANNEL = "base/initial_pose"
