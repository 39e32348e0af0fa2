"""A couch with a seated person who takes an object held out to them (the thesis' hand-over).

The person is made of primitive shapes with a real photo for a face (scikit-image's astronaut,
cropped at run time), so a face detector finds them. Their right hand is held out forward;
an object held still near it is taken the way a person takes it: gripped with a bounded force,
tugged toward them (the robot's gripper feels the jolt), kept once the gripper opens, and
then drawn back to their lap.

Frame of the entry's pose: origin on the floor under the couch's centre, +x out of the couch
(the way the person faces), +y to the person's left, z up.
"""
from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np
import pybullet as p
from pydantic import Field
from skimage import data as skimage_data

from rosco.schema import FiniteFloat, StrictModel
from sim_bridge.assets.textures import textured_quad
from sim_bridge.world.core import Mechanism, Pose, register

COUCH_RGBA = (0.33, 0.4, 0.52, 1.0)
CUSHION_RGBA = (0.38, 0.46, 0.58, 1.0)
SKIN_RGBA = (0.87, 0.7, 0.58, 1.0)
SHIRT_RGBA = (0.75, 0.3, 0.25, 1.0)
TROUSERS_RGBA = (0.2, 0.22, 0.3, 1.0)

# The astronaut photo's face (Haar box x 177..272, y 66..161 in the 512x512 image) with a
# margin of hair and neck, so the face detector sees a whole head.
FACE_CROP = (slice(25, 195), slice(140, 310))
FACE_TEXTURE_PX = 256
FACE_SIDE_M = 0.24

# Body layout in the couch frame (m).
SEAT_HEIGHT = 0.45
COUCH_DEPTH = 0.8
MIN_COUCH_LENGTH_M = 1.0   # two arms of 0.18 m and a seated person's 0.5 m
HEAD_CENTER = (-0.07, 0.0, 1.13)
HEAD_RADIUS = 0.1
RIGHT_SHOULDER = (-0.06, -0.24, 0.97)
HAND_OUT = (0.55, -0.24, 0.8)      # the right hand held out over the knee, ready to take something
HAND_LAP = (0.2, -0.16, 0.74)      # where it rests with what it took
HAND_RADIUS = 0.045

# How the object is taken.
TAKE_RADIUS_M = 0.08        # the object's centre this close to the hand...
TAKE_AFTER_S = 0.5          # ...for this long (sim time) is an offer
GRIP_FORCE_N = 25.0         # the grip's constraint force: a person's, not a vice's
TUG_M = 0.04                # the tug: this far toward the person...
TUG_S = 0.3                 # ...over this long
LET_GO_SETTLE_M = 0.015     # the object has reached the grip, and touches nothing else...
LET_GO_AFTER_S = 0.5        # ...for this long: the gripper has let go
DRAW_BACK_M = 0.15          # the hand first draws the object straight back, level, clear of the fingers...
DRAW_BACK_S = 0.6           # ...over this long
WITHDRAW_S = 1.0            # then goes down to the lap over this long
YANKED_AWAY_M = 0.25        # pulled this far from the grip, the person lets go


def face_image() -> np.ndarray:
    """The astronaut's face (RGB, square), cropped from scikit-image's bundled photo."""
    crop = skimage_data.astronaut()[FACE_CROP]
    return cv2.resize(crop, (FACE_TEXTURE_PX, FACE_TEXTURE_PX), interpolation=cv2.INTER_AREA)


class SeatedPersonParams(StrictModel):
    length_m: FiniteFloat = Field(1.9, ge=MIN_COUCH_LENGTH_M,
                                  description="the couch's length in m (it seats the person with room to spare)")


@register
class SeatedPerson(Mechanism):
    """A couch with a person seated at its centre."""

    kind = "seated_person"
    Params = SeatedPersonParams
    params: SeatedPersonParams

    def build(self) -> None:
        self.length_m = self.params.length_m
        self._build_couch()
        self._build_body()
        self.hand = np.array(self._world(HAND_OUT))
        self._hand_body = self._sphere(HAND_OUT, HAND_RADIUS, SKIN_RGBA, collide=False)
        self._arm_body = self._arm(RIGHT_SHOULDER, HAND_OUT)
        # Taking an object: which one and for how long it has been offered, then the grip.
        self._offered: int | None = None
        self._offered_s = 0.0
        self._held: int | None = None
        self._grip: int | None = None
        self._phase = "waiting"    # waiting → tugging → holding → drawing_back → withdrawing → kept
        self._phase_s = 0.0
        self._grip_quat = (0.0, 0.0, 0.0, 1.0)
        # The current move of the grip pivot (tug or withdrawal), with the hand following it.
        self._grip_start = self._grip_goal = self._hand_start = self.hand.copy()

    # -- building -------------------------------------------------------------------------
    def _world(self, local: tuple[float, float, float] | np.ndarray) -> tuple[float, float, float]:
        return self.pose.compose(Pose(tuple(float(v) for v in local))).xyz

    def _direction(self, local: tuple[float, float, float]) -> np.ndarray:
        rot = np.array(p.getMatrixFromQuaternion(self.pose.quat)).reshape(3, 3)
        return rot @ np.asarray(local, dtype=float)

    def _box(self, lo: tuple[float, float, float], hi: tuple[float, float, float],
             rgba: tuple[float, float, float, float]) -> int:
        """A static box between two corners given in the couch frame."""
        c = self.ctx.client
        half = [(b - a) / 2 for a, b in zip(lo, hi)]
        centre = self._world([(a + b) / 2 for a, b in zip(lo, hi)])
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=c)
        body = p.createMultiBody(0, shape, visual, centre, self.pose.quat, physicsClientId=c)
        self.bodies.append(body)
        return body

    def _sphere(self, local: tuple[float, float, float], radius: float,
                rgba: tuple[float, float, float, float], collide: bool) -> int:
        c = self.ctx.client
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=c) if collide else -1
        visual = p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=rgba, physicsClientId=c)
        body = p.createMultiBody(0, shape, visual, self._world(local), physicsClientId=c)
        self.bodies.append(body)
        return body

    def _arm(self, shoulder_local: tuple[float, float, float], hand_local: tuple[float, float, float]) -> int:
        """A visual-only sleeve from shoulder to hand (no collision: it must not fight the grip)."""
        c = self.ctx.client
        length = float(np.linalg.norm(np.subtract(hand_local, shoulder_local)))
        visual = p.createVisualShape(p.GEOM_CAPSULE, radius=0.04, length=length, rgbaColor=SHIRT_RGBA,
                                     physicsClientId=c)
        body = p.createMultiBody(0, -1, visual, [0, 0, 0], physicsClientId=c)
        self.bodies.append(body)
        self._place_arm(body, np.array(self._world(shoulder_local)), np.array(self._world(hand_local)), length)
        return body

    def _place_arm(self, body: int, shoulder: np.ndarray, hand: np.ndarray, length: float) -> None:
        """The capsule (axis z) ends at the hand and points at the shoulder; any excess hides in the torso."""
        axis = (hand - shoulder) / np.linalg.norm(hand - shoulder)
        centre = hand - axis * length / 2
        quat = _quat_z_to(axis)
        p.resetBasePositionAndOrientation(body, centre.tolist(), quat, physicsClientId=self.ctx.client)

    def _build_couch(self) -> None:
        half_len, arm_w = self.length_m / 2, 0.18
        front, back = COUCH_DEPTH / 2, -COUCH_DEPTH / 2
        self._box((back + 0.2, -half_len + arm_w, 0.0), (front, half_len - arm_w, SEAT_HEIGHT), CUSHION_RGBA)
        self._box((back, -half_len, 0.0), (back + 0.2, half_len, 0.85), COUCH_RGBA)
        for side in (-1, 1):
            y0, y1 = sorted((side * half_len, side * (half_len - arm_w)))
            self._box((back, y0, 0.0), (front, y1, 0.62), COUCH_RGBA)

    def _build_body(self) -> None:
        seat = SEAT_HEIGHT
        self._box((-0.19, -0.19, seat), (0.03, 0.19, 1.0), SHIRT_RGBA)                        # torso
        for y in (-0.1, 0.1):
            self._box((-0.15, y - 0.07, seat), (0.52, y + 0.07, seat + 0.15), TROUSERS_RGBA)   # thigh
            self._box((0.4, y - 0.06, 0.06), (0.52, y + 0.06, seat + 0.02), TROUSERS_RGBA)    # shin
            self._box((0.38, y - 0.05, 0.0), (0.64, y + 0.05, 0.06), (0.15, 0.12, 0.1, 1))   # foot
        self._sphere(HEAD_CENTER, HEAD_RADIUS, SKIN_RGBA, collide=True)
        self._arm((-0.06, 0.24, 0.97), (0.25, 0.2, 0.64))                                     # left arm, resting
        # The face: a photo on the front of the head, upright, facing out of the couch.
        face_xyz = np.add(HEAD_CENTER, (HEAD_RADIUS + 0.005, 0.0, 0.0))
        upright_facing_x = p.getQuaternionFromEuler([math.pi / 2, 0.0, math.pi / 2])
        self.face_pose = self.pose.compose(Pose(tuple(float(v) for v in face_xyz), upright_facing_x))
        self.bodies.append(textured_quad(self.ctx.client, face_image(), FACE_SIDE_M,
                                         self.face_pose.xyz, self.face_pose.quat, "astronaut-face"))

    # -- behaviour ------------------------------------------------------------------------
    def update(self, dt: float) -> None:
        if self._held is None:
            self._watch_for_offer(dt)
            return
        c = self.ctx.client
        pos, _ = p.getBasePositionAndOrientation(self._held, physicsClientId=c)
        pos = np.asarray(pos)
        pivot = self._pivot()
        if np.linalg.norm(pos - pivot) > YANKED_AWAY_M:
            self._let_go()
            return
        self._phase_s += dt
        if self._phase == "tugging":
            self._move_grip(min(1.0, self._phase_s / TUG_S))
            if self._phase_s >= TUG_S:
                self._enter("holding")
        elif self._phase == "holding":
            if np.linalg.norm(pos - pivot) > LET_GO_SETTLE_M or self._touched_by_others():
                self._phase_s = 0.0
            elif self._phase_s >= LET_GO_AFTER_S:
                # Level and away from the robot first: a line straight to the lap, which is lower,
                # could pass through the finger under the object.
                self._start_move(pivot + self._direction((-1.0, 0.0, 0.0)) * DRAW_BACK_M, "drawing_back")
        elif self._phase == "drawing_back":
            self._move_grip(min(1.0, self._phase_s / DRAW_BACK_S))
            if self._phase_s >= DRAW_BACK_S:
                # Keep the object's offset from the hand while the hand goes to the lap.
                self._start_move(pivot + (np.array(self._world(HAND_LAP)) - self.hand), "withdrawing")
        elif self._phase == "withdrawing":
            self._move_grip(min(1.0, self._phase_s / WITHDRAW_S))
            if self._phase_s >= WITHDRAW_S:
                self._enter("kept")

    def _watch_for_offer(self, dt: float) -> None:
        """An object kept within reach of the hand for TAKE_AFTER_S is an offer: take it."""
        c = self.ctx.client
        nearest, nearest_d = None, TAKE_RADIUS_M
        for body in self.ctx.home.graspable:
            pos, _ = p.getBasePositionAndOrientation(body, physicsClientId=c)
            d = float(np.linalg.norm(np.asarray(pos) - self.hand))
            if d <= nearest_d:
                nearest, nearest_d = body, d
        if nearest is None or nearest != self._offered:
            self._offered, self._offered_s = nearest, 0.0
            return
        self._offered_s += dt
        if self._offered_s >= TAKE_AFTER_S:
            self._take(nearest)

    def _take(self, body: int) -> None:
        c = self.ctx.client
        pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=c)
        self._held, self._grip_quat = body, quat
        self._grip = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                                        childFrameOrientation=quat, physicsClientId=c)
        p.changeConstraint(self._grip, maxForce=GRIP_FORCE_N, physicsClientId=c)
        self._start_move(np.asarray(pos) + self._direction((-1.0, 0.0, 0.0)) * TUG_M, "tugging")

    def _let_go(self) -> None:
        p.removeConstraint(self._grip, physicsClientId=self.ctx.client)
        self._held = self._grip = None
        self._offered, self._offered_s = None, 0.0
        self._set_hand(np.array(self._world(HAND_OUT)))
        self._enter("waiting")

    def _enter(self, phase: str) -> None:
        self._phase, self._phase_s = phase, 0.0

    def _pivot(self) -> np.ndarray:
        return np.asarray(p.getConstraintInfo(self._grip, physicsClientId=self.ctx.client)[7])

    def _start_move(self, goal: np.ndarray, phase: str) -> None:
        self._grip_start, self._grip_goal, self._hand_start = self._pivot(), goal, self.hand.copy()
        self._enter(phase)

    def _move_grip(self, fraction: float) -> None:
        """Move the grip pivot (and the hand with it) a smooth `fraction` of the way to its goal."""
        s = 0.5 - 0.5 * math.cos(math.pi * fraction)
        pivot = self._grip_start + s * (self._grip_goal - self._grip_start)
        p.changeConstraint(self._grip, jointChildPivot=pivot.tolist(), jointChildFrameOrientation=self._grip_quat,
                           maxForce=GRIP_FORCE_N, physicsClientId=self.ctx.client)
        self._set_hand(self._hand_start + (pivot - self._grip_start))

    def _touched_by_others(self) -> bool:
        """Whether anything but the person and the couch touches the held object (a gripper)."""
        contacts = p.getContactPoints(bodyA=self._held, physicsClientId=self.ctx.client)
        return any(contact[2] not in self.bodies for contact in contacts)

    def _set_hand(self, hand: np.ndarray) -> None:
        c = self.ctx.client
        self.hand = hand
        p.resetBasePositionAndOrientation(self._hand_body, hand.tolist(), [0, 0, 0, 1], physicsClientId=c)
        shoulder = np.array(self._world(RIGHT_SHOULDER))
        length = float(np.linalg.norm(np.subtract(HAND_OUT, RIGHT_SHOULDER)))
        self._place_arm(self._arm_body, shoulder, hand, length)

    def state(self) -> dict[str, Any]:
        holding = self.ctx.home.graspable.get(self._held, "") if self._held is not None else ""
        return {"holding": holding, "hand_xyz": [float(v) for v in self.hand]}


def _quat_z_to(axis: np.ndarray) -> tuple[float, float, float, float]:
    """The shortest rotation taking +z to the unit vector `axis`."""
    z = np.array([0.0, 0.0, 1.0])
    cross, dot = np.cross(z, axis), float(np.dot(z, axis))
    if dot < -0.999999:
        return (1.0, 0.0, 0.0, 0.0)
    q = np.array([*cross, 1.0 + dot])
    return tuple(float(v) for v in q / np.linalg.norm(q))
