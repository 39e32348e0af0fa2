"""ROS 1-style actions over LCM: actionlib's semantics, without its hangs.

Five channels per action (goal, cancel, status, feedback, result; see
`rosco.channels.ActionSpec`), unique goal ids, the server goal state machine and
the client comm state machine of actionlib, cancel by id / by stamp / all, a
status heartbeat, and reject. Beyond actionlib: a client whose server falls
silent marks its goal LOST within `lost_timeout`; goals are addressed to one
server instance, so a respawned server never runs an old goal; a client never
sends into the void (it waits for a server or raises `ActionServerUnavailable`).
"""
from rosco.actions.client import ActionClient, ActionServerUnavailable, ClientGoalHandle, CommState
from rosco.actions.server import ActionServer, ServerGoalHandle
from rosco.actions.status import GoalStatus

__all__ = ["ActionClient", "ActionServer", "ActionServerUnavailable", "ClientGoalHandle",
           "CommState", "GoalStatus", "ServerGoalHandle"]
