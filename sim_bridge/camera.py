"""The head cameras: exact pinhole rendering with TinyRenderer and room lighting.

Images are rendered from an optical frame (z forward, x right, y down, as ROS cameras) with a
projection built from the intrinsics, so a world point lands on the pixel K predicts and a
perception service can use `camera_info` as it would a real calibration. The compression is
rosco.images', the same codecs every reader of a camera uses. What a camera sees
depends on its room's light (the light switches change the images) and on a per-run lighting
variation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

import lcmtypes

if TYPE_CHECKING:
    from sim_bridge.world.core import Home


@dataclass(frozen=True)
class CameraModel:
    """A distortion-free pinhole camera: image size, intrinsics (pixels) and clip range (m)."""

    name: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    near: float = 0.05
    far: float = 15.0

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


# The PR2 head Kinect's default (uncalibrated) intrinsics, docs/pr2.md §Head camera.
HEAD_RGBD = CameraModel("head_rgbd", 640, 480, 525.0, 525.0, 319.5, 239.5)
# Twice the resolution in the same optical frame, so its pixels register to the depth image.
HEAD_HIRES = CameraModel("head_hires", 1280, 960, 1050.0, 1050.0, 639.5, 479.5)

# The home has no ceiling: pixels that see nothing show one, lit by the room's ambient light.
_CEILING_RGB = np.array([0.93, 0.92, 0.88])


@dataclass(frozen=True)
class Lighting:
    """TinyRenderer's single directional light; `direction` points from the scene to the light."""

    direction: tuple[float, float, float]
    color: tuple[float, float, float]
    ambient: float
    diffuse: float
    specular: float


# A ceiling lamp, slightly off the vertical so walls facing different ways differ in shade.
LIGHTS_ON = Lighting(direction=(0.25, 0.15, 1.0), color=(1.0, 1.0, 1.0),
                     ambient=0.6, diffuse=0.45, specular=0.1)
# Dim, bluish daylight from the windows of a room whose ceiling light is off.
LIGHTS_OFF = Lighting(direction=(-0.6, 0.3, 0.5), color=(0.85, 0.9, 1.0),
                      ambient=0.2, diffuse=0.12, specular=0.0)
# What a lamp that is on (a floor or counter lamp, a switch's `lamp`) adds to its room's light:
# in the head camera's image at the living room rocker, about half the ceiling light's change
# (0.13 of full scale in mean intensity, against 0.27).
LAMP_AMBIENT, LAMP_DIFFUSE = 0.13, 0.1


@dataclass(frozen=True)
class LightingVariation:
    """A per-run change of the light, drawn once from the run's seed ("lighting varies")."""

    tilt_rad: tuple[float, float] = (0.0, 0.0)   # light direction rotated about world x, y
    ambient_scale: float = 1.0
    diffuse_scale: float = 1.0
    color_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    @classmethod
    def draw(cls, seed: int, scale: float = 1.0) -> "LightingVariation":
        """Up to ±15° of tilt, ±15 % of ambient and diffuse, ±5 % per colour channel, × scale."""
        rng = np.random.default_rng(seed)
        tilt = rng.uniform(-1.0, 1.0, 2) * scale * math.radians(15.0)
        ambient, diffuse = 1.0 + 0.15 * scale * rng.uniform(-1.0, 1.0, 2)
        color = 1.0 + 0.05 * scale * rng.uniform(-1.0, 1.0, 3)
        return cls((float(tilt[0]), float(tilt[1])), float(ambient), float(diffuse),
                   (float(color[0]), float(color[1]), float(color[2])))

    def apply(self, lighting: Lighting) -> Lighting:
        rx, ry = self.tilt_rad
        rot = np.array(p.getMatrixFromQuaternion(p.getQuaternionFromEuler([rx, ry, 0.0]))).reshape(3, 3)
        direction = rot @ np.asarray(lighting.direction)
        color = np.clip(np.asarray(lighting.color) * self.color_scale, 0.0, 1.0)
        return replace(lighting, direction=tuple(float(v) for v in direction),
                       color=tuple(float(c) for c in color),
                       ambient=lighting.ambient * self.ambient_scale,
                       diffuse=lighting.diffuse * self.diffuse_scale)


NO_VARIATION = LightingVariation()


@dataclass(frozen=True)
class CameraErrors:
    """How the simulated head camera differs from what the robot believes of it, drawn once per
    run from its seed, and the noise of every image.

    A real PR2's head camera is calibrated by hand, once: its mount on the head is off the URDF's
    by a fraction of a degree and a few millimetres, and the Kinect's default intrinsics are off
    its true ones by about a percent. tf and camera_info carry the nominal values, so every 3D
    point the robot derives from an image is off by about a centimetre at 1.5 m, as a real tag
    tracker on a real head camera is. Images carry sensor noise; depth noise grows with the
    square of the distance (Khoshelham and Elberink 2012: ~1.5 mm at 1 m, ~4 cm at 5 m).
    """

    mount_rotation_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)   # rotation vector, optical frame
    mount_translation_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # in the optical frame
    focal_scale: float = 1.0          # true fx, fy = nominal × this
    principal_shift_px: tuple[float, float] = (0.0, 0.0)   # true (cx, cy) - nominal, at 640x480
    rgb_noise: float = 0.0            # grey levels, σ per pixel and channel
    depth_noise_m_per_m2: float = 0.0  # σ = this × depth²

    # The magnitudes at scale 1 (σ of each drawn error): --camera-errors scales them all.
    ROTATION_SIGMA_RAD = math.radians(0.3)    # per axis: ~0.5° in all
    TRANSLATION_SIGMA_M = 0.003               # per axis
    FOCAL_SIGMA = 0.01
    PRINCIPAL_SIGMA_PX = 3.0
    RGB_NOISE = 2.0
    DEPTH_NOISE_M_PER_M2 = 0.0015

    @classmethod
    def draw(cls, seed: int, scale: float = 1.0) -> "CameraErrors":
        rng = np.random.default_rng([seed, 0xCA3])
        if scale <= 0.0:
            return cls()
        rotation = rng.normal(0.0, cls.ROTATION_SIGMA_RAD * scale, 3)
        translation = rng.normal(0.0, cls.TRANSLATION_SIGMA_M * scale, 3)
        focal = 1.0 + rng.normal(0.0, cls.FOCAL_SIGMA * scale)
        shift = rng.normal(0.0, cls.PRINCIPAL_SIGMA_PX * scale, 2)
        return cls(tuple(map(float, rotation)), tuple(map(float, translation)), float(focal),
                   (float(shift[0]), float(shift[1])), cls.RGB_NOISE * scale, cls.DEPTH_NOISE_M_PER_M2 * scale)

    def true_model(self, model: CameraModel) -> CameraModel:
        """The intrinsics the camera really has (its image is rendered with these)."""
        k = model.width / 640.0           # the high-resolution camera: the same error in its pixels
        return replace(model, fx=model.fx * self.focal_scale, fy=model.fy * self.focal_scale,
                       cx=model.cx + k * self.principal_shift_px[0], cy=model.cy + k * self.principal_shift_px[1])

    def true_pose(self, xyz: tuple[float, float, float], quat: tuple[float, float, float, float]
                  ) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """Where the optical frame really is, given where the URDF puts it."""
        angle = float(np.linalg.norm(self.mount_rotation_rad))
        axis = np.asarray(self.mount_rotation_rad) / angle if angle > 0 else np.array([1.0, 0.0, 0.0])
        offset_quat = (*(axis * math.sin(angle / 2)), math.cos(angle / 2))
        return p.multiplyTransforms(xyz, quat, self.mount_translation_m, offset_quat)

    def add_noise(self, rendered: "Rendered", rng: np.random.Generator) -> "Rendered":
        rgb = rendered.rgb
        if self.rgb_noise > 0:
            noisy = rgb.astype(np.float32) + rng.normal(0.0, self.rgb_noise, rgb.shape).astype(np.float32)
            rgb = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
        depth = rendered.depth_m
        if depth is not None and self.depth_noise_m_per_m2 > 0:
            seen = depth > 0
            noise = rng.normal(0.0, 1.0, depth.shape).astype(np.float32) * self.depth_noise_m_per_m2 * depth ** 2
            depth = np.where(seen, np.maximum(depth + noise, 0.0), 0.0).astype(np.float32)
        return Rendered(rgb, depth)


NO_CAMERA_ERRORS = CameraErrors()


def lighting_at(home: "Home", xyz: tuple[float, float, float] | np.ndarray,
                variation: LightingVariation = NO_VARIATION) -> Lighting:
    """The light a camera at `xyz` sees: its room's ceiling light on or off (outside every room:
    on), brightened by each of the room's lamps that is on."""
    room = home.room_at(float(xyz[0]), float(xyz[1]))
    base = LIGHTS_ON if room is None or room.light_on else LIGHTS_OFF
    lamps = sum(room.lamps.values()) if room is not None else 0
    if lamps:
        base = replace(base, ambient=base.ambient + lamps * LAMP_AMBIENT, diffuse=base.diffuse + lamps * LAMP_DIFFUSE)
    return variation.apply(base)


@dataclass
class Rendered:
    """An RGB image and, when asked for, metric depth along the optical axis (0 = no reading)."""

    rgb: np.ndarray                # uint8 H x W x 3
    depth_m: np.ndarray | None     # float32 H x W


def view_matrix(optical_xyz: tuple[float, float, float] | np.ndarray,
                optical_quat: tuple[float, float, float, float] | np.ndarray) -> np.ndarray:
    """World → OpenGL eye transform (4x4) of an optical frame; OpenGL's eye looks along -z, y up."""
    rot = np.array(p.getMatrixFromQuaternion(list(optical_quat))).reshape(3, 3)
    rot_gl = rot @ np.diag([1.0, -1.0, -1.0])
    view = np.eye(4)
    view[:3, :3] = rot_gl.T
    view[:3, 3] = -rot_gl.T @ np.asarray(optical_xyz, dtype=float)
    return view


def projection_matrix(model: CameraModel) -> np.ndarray:
    """OpenGL projection (4x4) under which pixel (u, v) sees exactly the ray K⁻¹ [u, v, 1].

    TinyRenderer samples pixel (column c, row r) at viewport point (c, H - 1 - r) rather than at
    the pixel's centre, so the principal-point terms are shifted by half a pixel from the usual
    OpenGL-from-K matrix (with the usual one, images are off by (+0.5, -0.5) px).
    """
    w, h, n, f = model.width, model.height, model.near, model.far
    return np.array([
        [2.0 * model.fx / w, 0.0, 1.0 - 2.0 * model.cx / w, 0.0],
        [0.0, 2.0 * model.fy / h, 2.0 * (model.cy + 1.0) / h - 1.0, 0.0],
        [0.0, 0.0, -(f + n) / (f - n), -2.0 * f * n / (f - n)],
        [0.0, 0.0, -1.0, 0.0],
    ])


def render(client: int, model: CameraModel,
           optical_pose_xyz: tuple[float, float, float] | np.ndarray,
           optical_pose_quat: tuple[float, float, float, float] | np.ndarray,
           lighting: Lighting, with_depth: bool) -> Rendered:
    """One image from the optical frame's pose in the world, with TinyRenderer (no shadows)."""
    view = view_matrix(optical_pose_xyz, optical_pose_quat)
    proj = projection_matrix(model)
    _, _, rgba, buffer, _ = p.getCameraImage(
        model.width, model.height,
        viewMatrix=view.T.flatten().tolist(), projectionMatrix=proj.T.flatten().tolist(),
        lightDirection=list(lighting.direction), lightColor=list(lighting.color),
        lightAmbientCoeff=lighting.ambient, lightDiffuseCoeff=lighting.diffuse,
        lightSpecularCoeff=lighting.specular, shadow=0,
        renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=client)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(model.height, model.width, 4)[:, :, :3].copy()
    buffer = np.asarray(buffer, dtype=np.float32).reshape(model.height, model.width)
    empty = buffer >= 1.0
    ceiling = _CEILING_RGB * np.asarray(lighting.color) * min(1.0, lighting.ambient)
    rgb[empty] = np.round(255.0 * ceiling).astype(np.uint8)
    depth = None
    if with_depth:
        n, f = model.near, model.far
        depth = (f * n / (f - (f - n) * buffer.astype(np.float64))).astype(np.float32)
        depth[empty] = 0.0
    return Rendered(rgb, depth)


def camera_info(model: CameraModel) -> lcmtypes.camera_info_t:
    """The calibration a real driver would publish: plumb_bob with zero distortion."""
    info = lcmtypes.camera_info_t()
    info.width, info.height = model.width, model.height
    info.distortion_model = "plumb_bob"
    info.D = [0.0] * 5
    info.K = [model.fx, 0.0, model.cx, 0.0, model.fy, model.cy, 0.0, 0.0, 1.0]
    info.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    info.P = [model.fx, 0.0, model.cx, 0.0, 0.0, model.fy, model.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return info
