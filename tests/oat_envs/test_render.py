"""The culled renderer (oat_envs/render.py) against MuJoCo's own Renderer and a pinhole model."""

from __future__ import annotations

import math

import mujoco
import numpy as np

import oat_envs
from oat_envs.render import CulledRenderer


def test_culled_images_equal_mujoco_renderer(env_cache) -> None:
    """Along the expert's Stack episode, both cameras give MuJoCo's unculled image, pixel for
    pixel, while geoms are culled (the wrist camera cannot see the arm behind it)."""
    env = env_cache("Stack", "ur5e_2f85")
    u = env.unwrapped
    obs, _ = env.reset(seed=3)
    expert = oat_envs.make_expert(env)
    plain = mujoco.Renderer(u.model, height=96, width=128)
    culled = CulledRenderer(u.model, height=96, width=128)
    n_culled = {"front": 0, "wrist": 0}
    try:
        for t in range(90):
            obs, *_ = env.step(expert(obs))
            if t % 15:
                continue
            for cam in ("front", "wrist"):
                plain.update_scene(u.data, camera=cam)
                np.testing.assert_array_equal(culled.render(u.data, cam), plain.render())
                n_culled[cam] += culled.culled
    finally:
        plain.close()
        culled.close()
    assert n_culled["wrist"] >= 6 * 5  # >= 5 geoms culled in each of the 6 frames


def test_outside_matches_pinhole_projection(env_cache) -> None:
    """For points (radius 0), `outside` is True exactly where a pinhole camera of the same fovy
    and aspect puts the point off the image or behind the near plane."""
    env = env_cache("Stack", "ur5e_2f85")
    u = env.unwrapped
    env.reset(seed=0)
    m, d = u.model, u.data
    height, width = 60, 160  # a wide image: the horizontal and vertical fields differ
    r = CulledRenderer(m, height=height, width=width)
    try:
        rng = np.random.default_rng(0)
        for cam in ("front", "wrist"):
            c = m.camera(cam).id
            pts = d.cam_xpos[c] + rng.uniform(-1.5, 1.5, size=(4000, 3))
            got = r.outside(d, c, pts, np.zeros(len(pts)))
            # Independent pinhole projection: focal length from fovy, pixel coordinates.
            rel = (pts - d.cam_xpos[c]) @ d.cam_xmat[c].reshape(3, 3)
            depth = -rel[:, 2]
            f = (height / 2) / math.tan(math.radians(m.cam_fovy[c]) / 2)
            with np.errstate(divide="ignore", invalid="ignore"):
                px = width / 2 + f * rel[:, 0] / depth
                py = height / 2 - f * rel[:, 1] / depth
            near = m.vis.map.znear * m.stat.extent
            inside = (depth >= near) & (px >= 0) & (px <= width) & (py >= 0) & (py <= height)
            np.testing.assert_array_equal(got, ~inside)
            assert 0.05 < inside.mean() < 0.95  # both cases are exercised
    finally:
        r.close()


def test_outside_sphere_radius(env_cache) -> None:
    """A sphere just beyond the frustum's side plane by less than its radius is kept, by more
    is culled; one behind the camera is culled unless it reaches past the near plane."""
    env = env_cache("Stack", "ur5e_2f85")
    u = env.unwrapped
    env.reset(seed=0)
    m, d = u.model, u.data
    r = CulledRenderer(m, height=100, width=100)
    try:
        c = m.camera("front").id
        rot = d.cam_xmat[c].reshape(3, 3)  # columns: camera x, y, z (looking along -z)
        half = math.radians(m.cam_fovy[c]) / 2
        depth = 1.0
        # A point on the top plane at depth 1, then pushed outwards along the plane normal.
        on_plane = np.array([0.0, depth * math.tan(half), -depth])
        normal = np.array([0.0, math.cos(half), math.sin(half)])  # outward, unit
        cases = {0.05: (0.04, True), 0.03: (0.04, False)}  # distance out: (radius, outside?)
        near = m.vis.map.znear * m.stat.extent
        for dist, (radius, expected) in cases.items():
            p = d.cam_xpos[c] + rot @ (on_plane + dist * normal)
            assert bool(r.outside(d, c, p[None], np.array([radius]))[0]) is expected
        behind = d.cam_xpos[c] + rot @ np.array([0.0, 0.0, 0.3])  # 0.3 m behind the lens
        assert r.outside(d, c, behind[None], np.array([0.2]))[0]
        assert not r.outside(d, c, behind[None], np.array([0.3 + near + 1e-3]))[0]
    finally:
        r.close()
