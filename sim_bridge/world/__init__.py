"""The simulated home: rooms, walls, lights and mechanisms, built in PyBullet from data files.

A home is a folder (`sim_bridge/homes/<name>/home.yaml` plus the files it includes), so
variants need no code. Each `kind` of mechanism is one module that registers a `Mechanism`
subclass; `Home` knows mechanisms only through that registry.
"""
from sim_bridge.world.core import (HOMES_DIR, Home, HomeFileError, Mechanism, MechanismContext,
                                   Pose, home_spec, mechanism_kinds, register, start_pose)

__all__ = ["HOMES_DIR", "Home", "HomeFileError", "Mechanism", "MechanismContext", "Pose",
           "home_spec", "mechanism_kinds", "register", "start_pose"]
