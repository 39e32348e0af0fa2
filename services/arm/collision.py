"""Collision checking for arm/safe_move: Pinocchio's geometry model of the URDF, coal underneath.

Self-collision pairs are all pairs of links with collision shapes, except (as MoveIt's setup
assistant decides its disabled pairs):
- adjacent links: parent and child, skipping links without shapes in between;
- links of the same hand: its fingers stop at gap 0 and cannot cross;
- "always" pairs, overlapping in at least ALWAYS_FRACTION of random configurations: the
  primitive shapes of a joint's two sides overlap by construction (the shoulder's box and
  the torso, the forearm and the palm);
- "default" pairs, overlapping in the poses the PR2 rests in and its tuck action passes
  through (the tuck presets, at both torso extremes): the primitive shapes are bulkier than
  the real robot, and e.g. the tucked arms overlap the torso box and each other.
The sensed scene (boxes, and points gathered into a coal OcTree) is checked against every
link the moving joints carry, with OBSTACLE_MARGIN of clearance.
"""
from __future__ import annotations

import itertools
from typing import Mapping

import coal
import numpy as np
import pinocchio as pin

from pr2_description import ARM_JOINTS, TORSO_JOINT, TUCK_PRESETS, geometry_model, joint_tree
from rosco.frames import Transform
from services.arm.kinematics import Kinematics

SAMPLES = 300
ALWAYS_FRACTION = 0.9
OBSTACLE_MARGIN = 0.01        # m of clearance from the sensed scene
CHECK_STEP_RAD = 0.02         # a straight joint-space segment is checked at least this densely
REST_POSES = [("l_arm_tucked", "r_arm_tucked"), ("l_arm_untucked", "r_arm_untucked"),
              ("l_arm_tucked", "r_arm_untucked"), ("l_arm_untucked", "r_arm_tucked"),
              ("l_arm_tucked", "r_arm_up_traj"), ("l_arm_untucked", "r_arm_up_traj"),
              ("l_arm_tucked", "r_arm_approach"), ("l_arm_untucked", "r_arm_approach")]


class CollisionModel:
    """The robot's collision shapes and the self-collision pairs worth checking."""

    def __init__(self, kin: Kinematics, seed: int = 0) -> None:
        self.kin = kin
        self.geom = geometry_model(pin.GeometryType.COLLISION)
        self.link_of = [kin.model.frames[g.parentFrame].name for g in self.geom.geometryObjects]
        self._parents = {child: parent for parent, child, _ in joint_tree()}
        candidates = [pin.CollisionPair(a, b) for a, b in itertools.combinations(range(self.geom.ngeoms), 2)
                      if not self._always_allowed(self.link_of[a], self.link_of[b])]
        for pair in candidates:
            self.geom.addCollisionPair(pair)
        hits = self._overlap_counts(np.random.default_rng(seed))
        rest = self._rest_overlaps()
        self.self_pairs = [(pair.first, pair.second) for k, pair in enumerate(candidates)
                           if hits[k] < ALWAYS_FRACTION * SAMPLES and not rest[k]]
        self.geom.removeAllCollisionPairs()

    def _always_allowed(self, a: str, b: str) -> bool:
        """Adjacent links and links of one hand are never checked against each other."""
        return a == b or self._shaped_parent(a) == b or self._shaped_parent(b) == a or \
            (self._hand(a) is not None and self._hand(a) == self._hand(b))

    def _shaped_parent(self, link: str) -> str | None:
        link = self._parents.get(link)
        while link is not None and link not in self.link_of:
            link = self._parents.get(link)
        return link

    def _hand(self, link: str | None) -> str | None:
        while link is not None and not link.endswith("_gripper_palm_link"):
            link = self._parents.get(link)
        return link

    def _collisions(self, positions: Mapping[str, float]) -> np.ndarray:
        data, geom_data = self.kin.new_data(), pin.GeometryData(self.geom)
        q = self.kin.configuration(positions)
        pin.computeCollisions(self.kin.model, data, self.geom, geom_data, q, False)
        return np.array([r.isCollision() for r in geom_data.collisionResults])

    def _overlap_counts(self, rng: np.random.Generator) -> np.ndarray:
        limits = self.kin.limits
        names = [*ARM_JOINTS["left"], *ARM_JOINTS["right"], TORSO_JOINT]
        counts = np.zeros(len(self.geom.collisionPairs))
        for _ in range(SAMPLES):
            sample = {n: rng.uniform(max(limits[n].lower, -np.pi), min(limits[n].upper, np.pi)) for n in names}
            counts += self._collisions(sample)
        return counts

    def _rest_overlaps(self) -> np.ndarray:
        limits = self.kin.limits[TORSO_JOINT]
        overlaps = np.zeros(len(self.geom.collisionPairs), dtype=bool)
        for left, right in REST_POSES:
            for torso in (limits.lower, limits.upper):
                overlaps |= self._collisions({**TUCK_PRESETS[left], **TUCK_PRESETS[right], TORSO_JOINT: torso})
        return overlaps

    def scene(self, positions: Mapping[str, float], moving: list[str],
              boxes: list[tuple[str, Transform, np.ndarray]], points: np.ndarray | None,
              resolution: float) -> "Scene":
        return Scene(self, positions, moving, boxes, points, resolution)


class Scene:
    """The robot at `positions` with `moving` joints free, among obstacles given in base_footprint."""

    def __init__(self, model: CollisionModel, positions: Mapping[str, float], moving: list[str],
                 boxes: list[tuple[str, Transform, np.ndarray]], points: np.ndarray | None,
                 resolution: float) -> None:
        kin = model.kin
        self.kin, self.moving, self.fixed = kin, moving, dict(positions)
        self.geom = model.geom.copy()
        moving_ids = {kin.model.getJointId(name) for name in moving}
        carried = [k for k, g in enumerate(self.geom.geometryObjects)
                   if any(j in moving_ids for j in kin.model.supports[g.parentJoint])]
        self.names = list(model.link_of)
        obstacles = []
        for name, pose, size in boxes:
            placement = pin.SE3(pose.rotation.as_matrix(), pose.translation)
            obstacles.append(self._add(name, coal.Box(*size), placement))
        if points is not None and len(points):
            octree = coal.makeOctree(np.asarray(points, dtype=float), resolution)
            obstacles.append(self._add("the sensed points", octree, pin.SE3.Identity()))
        carried_set = set(carried)
        for a, b in model.self_pairs:
            if a in carried_set or b in carried_set:
                self.geom.addCollisionPair(pin.CollisionPair(a, b))
        first_obstacle_pair = len(self.geom.collisionPairs)
        for obstacle in obstacles:
            for link in carried:
                self.geom.addCollisionPair(pin.CollisionPair(link, obstacle))
        self.geom_data = pin.GeometryData(self.geom)
        for k in range(first_obstacle_pair, len(self.geom.collisionPairs)):
            self.geom_data.collisionRequests[k].security_margin = OBSTACLE_MARGIN
        self.data = kin.new_data()

    def _add(self, name: str, shape: coal.CollisionGeometry, placement: pin.SE3) -> int:
        self.names.append(name)
        return self.geom.addGeometryObject(pin.GeometryObject(name, 0, 0, placement, shape))

    def _run(self, theta: np.ndarray, first_only: bool) -> bool:
        q = self.kin.configuration({**self.fixed, **dict(zip(self.moving, theta))})
        return pin.computeCollisions(self.kin.model, self.data, self.geom, self.geom_data, q, first_only)

    def contacts(self, theta: np.ndarray) -> list[str]:
        """Every colliding pair at `theta`, as 'a / b'."""
        self._run(theta, False)
        return [f"{self.names[p.first]} / {self.names[p.second]}"
                for p, r in zip(self.geom.collisionPairs, self.geom_data.collisionResults) if r.isCollision()]

    def free(self, theta: np.ndarray) -> bool:
        return not self._run(theta, True)

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        steps = max(1, int(np.ceil(np.max(np.abs(b - a)) / CHECK_STEP_RAD)))
        return all(self.free(a + (b - a) * (k / steps)) for k in range(1, steps + 1))
