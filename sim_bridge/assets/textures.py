"""Textured quads (ArUco markers, the person's face): the one way textures render right here.

PyBullet's TinyRenderer maps a texture correctly only on a mesh with explicit texture
coordinates, so each picture is shown on an OBJ quad loaded as GEOM_MESH. The OBJ and PNG
files are generated into the cache under $ROSCO_HOME, named by their content, so concurrent
builds never see a half-written file and a changed picture never reuses a stale one.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from rosco.paths import rosco_home

# A unit square in the x-y plane, normal +z. The front face carries the picture upright
# (image right = +x, image up = +y, as ArUco's marker frame). The back face repeats the
# corner texel, so from behind the quad is a plain sheet rather than a mirrored picture.
_QUAD_OBJ = """\
# textured quad, front face +z
v -0.5 -0.5 0
v 0.5 -0.5 0
v 0.5 0.5 0
v -0.5 0.5 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vt 0.002 0.002
vn 0 0 1
vn 0 0 -1
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
f 3/5/2 2/5/2 1/5/2
f 4/5/2 3/5/2 1/5/2
"""


def cache_dir() -> Path:
    """Where generated meshes and textures live ($ROSCO_HOME/cache/textures)."""
    return rosco_home() / "cache" / "textures"


def _write_once(name_stem: str, suffix: str, data: bytes) -> Path:
    """The file `<stem>-<hash><suffix>` in the cache, written atomically if it is missing."""
    folder = cache_dir()
    path = folder / f"{name_stem}-{hashlib.sha256(data).hexdigest()[:16]}{suffix}"
    if path.is_file():
        return path
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=suffix, dir=folder)
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def textured_quad(client: int, image_rgb: np.ndarray, side_m: float,
                  xyz: tuple[float, float, float], quat: tuple[float, float, float, float],
                  name: str) -> int:
    """A static, visual-only square of `side_m` showing `image_rgb` on its +z face; its body id.

    The picture's centre is at `xyz`; its right edge points along the pose's +x, its top
    edge along +y. `name` only names the cached files.
    """
    ok, png = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(image_rgb), cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError(f"cannot encode the texture '{name}' as PNG")
    texture_file = _write_once(name, ".png", png.tobytes())
    mesh_file = _write_once("quad", ".obj", _QUAD_OBJ.encode())
    visual = p.createVisualShape(p.GEOM_MESH, fileName=str(mesh_file), meshScale=[side_m, side_m, 1.0],
                                 physicsClientId=client)
    body = p.createMultiBody(0, -1, visual, list(xyz), list(quat), physicsClientId=client)
    texture = p.loadTexture(str(texture_file), physicsClientId=client)
    p.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1], physicsClientId=client)
    return body
