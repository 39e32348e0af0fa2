"""Goal status values (actionlib's numbers) and the server's legal transitions."""
from __future__ import annotations

import enum

from lcmtypes import goal_status_t


class GoalStatus(enum.IntEnum):
    PENDING = goal_status_t.PENDING
    ACTIVE = goal_status_t.ACTIVE
    PREEMPTED = goal_status_t.PREEMPTED
    SUCCEEDED = goal_status_t.SUCCEEDED
    ABORTED = goal_status_t.ABORTED
    REJECTED = goal_status_t.REJECTED
    PREEMPTING = goal_status_t.PREEMPTING
    RECALLING = goal_status_t.RECALLING
    RECALLED = goal_status_t.RECALLED
    LOST = goal_status_t.LOST

    @property
    def is_terminal(self) -> bool:
        return self in TERMINAL

    @staticmethod
    def of(value: int) -> "GoalStatus":
        """GoalStatus(value) by table: the enum call costs a microsecond on every message."""
        status = _BY_VALUE.get(value)
        return status if status is not None else GoalStatus(value)  # the enum's own ValueError


_BY_VALUE = {int(status): status for status in GoalStatus}


TERMINAL = frozenset({GoalStatus.PREEMPTED, GoalStatus.SUCCEEDED, GoalStatus.ABORTED,
                      GoalStatus.REJECTED, GoalStatus.RECALLED, GoalStatus.LOST})

# Server side, by event: {from: to}. Anything else is a bug in the server's user.
S = GoalStatus
SERVER_TRANSITIONS: dict[str, dict[GoalStatus, GoalStatus]] = {
    "accept": {S.PENDING: S.ACTIVE, S.RECALLING: S.PREEMPTING},
    "cancel_request": {S.PENDING: S.RECALLING, S.ACTIVE: S.PREEMPTING},
    "canceled": {S.PENDING: S.RECALLED, S.RECALLING: S.RECALLED,
                 S.ACTIVE: S.PREEMPTED, S.PREEMPTING: S.PREEMPTED},
    "reject": {S.PENDING: S.REJECTED, S.RECALLING: S.REJECTED},
    "succeed": {S.ACTIVE: S.SUCCEEDED, S.PREEMPTING: S.SUCCEEDED},
    "abort": {S.ACTIVE: S.ABORTED, S.PREEMPTING: S.ABORTED},
}
