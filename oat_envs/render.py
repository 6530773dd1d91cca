"""Offscreen camera rendering with view-frustum culling of whole geoms.

MuJoCo's `mjv_updateScene` hands every visible geom to the renderer, and the software
renderer (llvmpipe) pays for each triangle it transforms and clips even when none of it lands
in the image: the wrist camera sees the fingers and the table but pays for the whole arm
behind it. `CulledRenderer` marks the scene geoms whose bounding sphere lies outside the
camera's view frustum as `mjGEOM_NONE` (which `mjr_render` skips) before rendering. A geom
outside the frustum contributes no pixel (no shadows, no reflections: see scene.py), so the
image is the unculled one, pixel for pixel (tested).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import NDArray

_NONE = int(mujoco.mjtGeom.mjGEOM_NONE)
_GEOM = int(mujoco.mjtObj.mjOBJ_GEOM)
_PERSPECTIVE = int(mujoco.mjtProjection.mjPROJ_PERSPECTIVE)


class CulledRenderer:
    """A `mujoco.Renderer` of one size for the model's fixed cameras, culling off-view geoms."""

    def __init__(self, model: mujoco.MjModel, height: int, width: int) -> None:
        self.model = model
        self.renderer = mujoco.Renderer(model, height=height, width=width)
        self.aspect = width / height
        self._layout: tuple[int, NDArray, NDArray, NDArray] | None = None
        self.culled = 0  # geoms culled by the last render (benchmarks read it)

    def _scene_layout(self, scene: mujoco.MjvScene) -> tuple[NDArray, NDArray, NDArray]:
        """(scene index, model geom id, bounding radius [m]) of the scene's model geoms.

        `mjv_updateScene` adds the visible geoms in model order, so the layout only changes
        when the visible set does; it is rebuilt then (checked by count and end ids).
        """
        n = scene.ngeom
        if self._layout is not None and self._layout[0] == n:
            _, idx, gid, _ = self._layout
            if not idx.size:
                return self._layout[1:]
            last = scene.geoms[int(idx[-1])]
            if last.objtype == _GEOM and last.objid == gid[-1]:
                return self._layout[1:]
        idx, gid = [], []
        for i in range(n):
            g = scene.geoms[i]
            if g.objtype == _GEOM and g.objid >= 0:
                idx.append(i)
                gid.append(g.objid)
        idx_a = np.asarray(idx, dtype=int)
        gid_a = np.asarray(gid, dtype=int)
        self._layout = (n, idx_a, gid_a, self.model.geom_rbound[gid_a].copy())
        return self._layout[1:]

    def outside(
        self, data: mujoco.MjData, camera: int, centres: NDArray, radii: NDArray
    ) -> NDArray:
        """Mask (k,): spheres (centres (k, 3) [m], world frame) wholly outside `camera`'s view
        frustum (its near plane and four sides; a sphere of radius 0 is a point)."""
        m = self.model
        rel = (centres - data.cam_xpos[camera]) @ data.cam_xmat[camera].reshape(3, 3)
        x, y, depth = rel[:, 0], rel[:, 1], -rel[:, 2]  # the camera looks along its -z
        tan_y = math.tan(math.radians(m.cam_fovy[camera]) / 2.0)
        tan_x = tan_y * self.aspect
        cy, cx = 1.0 / math.sqrt(1.0 + tan_y**2), 1.0 / math.sqrt(1.0 + tan_x**2)
        near = m.vis.map.znear * m.stat.extent
        return (
            (depth + radii < near)
            | ((np.abs(y) - depth * tan_y) * cy > radii)
            | ((np.abs(x) - depth * tan_x) * cx > radii)
        )

    def render(self, data: mujoco.MjData, camera: str) -> NDArray:
        """(height, width, 3) uint8 image from fixed camera `camera` (a copy)."""
        r = self.renderer
        r.update_scene(data, camera=camera)
        m, c = self.model, self.model.camera(camera).id
        self.culled = 0
        # Perspective cameras given by fovy only (no sensor size / intrinsics): others unculled.
        if m.cam_projection[c] == _PERSPECTIVE and not m.cam_sensorsize[c].any():
            scene = r.scene
            idx, gid, radii = self._scene_layout(scene)
            out = np.flatnonzero(self.outside(data, c, data.geom_xpos[gid], radii))
            for i in idx[out]:
                scene.geoms[int(i)].type = _NONE
            self.culled = int(out.size)
        return r.render().copy()

    def close(self) -> None:
        self.renderer.close()
