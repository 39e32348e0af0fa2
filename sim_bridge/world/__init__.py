"""The simulated home: rooms, walls, lights and mechanisms, built in PyBullet from data files.

A home's world is a folder (`sim_bridge/worlds/<name>/home.yaml` plus the files it includes),
so variants need no code. Each `kind` of mechanism is one module that registers a `Mechanism`
subclass and declares its parameters as a pydantic model (`Params`) beside it; `Home` knows
mechanisms only through that registry. The files are checked whole before anything is built
(sim_bridge.world.files): HomeFileError lists every problem as FILE:LINE: place: field.
Where the robot may start is site data (homes/<name>/site.yaml), not the world's.
"""
from sim_bridge.world.core import (
                                   WORLDS_DIR,
                                   Home,
                                   HomeFileError,
                                   Mechanism,
                                   MechanismContext,
                                   Pose,
                                   mechanism_kinds,
                                   register,
)

__all__ = ["WORLDS_DIR", "Home", "HomeFileError", "Mechanism", "MechanismContext", "Pose",
           "mechanism_kinds", "register"]
