"""Scene assembly: robot + table + lights + cameras (+ the task's objects), via MjSpec.

World frame = robot base frame: origin at the arm's base, z up, the table top at z = 0, the
workspace in front of the robot along +x.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from oat_envs.lod import add_render_lods
from oat_envs.robots.spec import RobotSpec

TABLE_SIZE = (0.45, 0.6, 0.02)  # half extents [m]
TABLE_CENTRE = (0.45, 0.0, -0.02)  # the top face is at z = 0
CAMERA_NAMES = ("front", "wrist")
CONTROL_DT = 1.0 / 30.0  # s; one env step
N_SUBSTEPS = 16  # physics steps per control step, unless the robot says otherwise
TIMESTEP = CONTROL_DT / N_SUBSTEPS  # s (1/480)


def look_at_quat(eye: NDArray, target: NDArray, up: NDArray = (0.0, 0.0, 1.0)) -> NDArray:
    """(w, x, y, z) quaternion of a MuJoCo camera at `eye` looking at `target` (along its -z)."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    if np.linalg.norm(right) < 1e-9:
        right = np.cross(np.array([0.0, 1.0, 0.0]), back)
    right /= np.linalg.norm(right)
    cam_up = np.cross(back, right)
    mat = np.stack([right, cam_up, back], axis=1)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.reshape(-1))
    return quat


# Faces per visual mesh copy (see oat_envs/lod.py); 600 before issue 15: 300 renders two
# 224x224 cameras ~1.4x faster and looks the same at these sizes (benchmarks/README.md).
RENDER_LOD_MAX_FACES = 300


def build_scene(
    robot: RobotSpec, max_render_size: tuple[int, int] = (640, 640), render_lod: bool = True
) -> mujoco.MjSpec:
    """The robot on a table, with a front and a wrist camera. Objects are added by the task.

    `render_lod` swaps heavy visual meshes for decimated copies (rendering only; collision
    geoms unchanged), which makes software rendering several times faster.
    """
    spec = robot.build_spec()
    add_wrist_camera(spec, robot)
    configure_scene(spec, f"oat_{robot.name}", max_render_size, render_lod)
    spec.option.timestep = CONTROL_DT / robot.physics_substeps
    return spec


def configure_scene(
    spec: mujoco.MjSpec,
    name: str,
    max_render_size: tuple[int, int] = (640, 640),
    render_lod: bool = True,
    front_eye: tuple[float, float, float] = (1.25, 0.0, 0.55),
    front_target: tuple[float, float, float] = (0.45, 0.0, 0.05),
) -> None:
    """Make `spec` (the robot(s), rooted at the world) a scene: physics and rendering options,
    the light, the table (top at z = 0) and the front camera (looking at the table centre)."""
    if render_lod:
        add_render_lods(spec, RENDER_LOD_MAX_FACES)
    spec.modelname = name
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # Rendering is software (llvmpipe): no shadows, no multisampling, a small offscreen buffer.
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    spec.visual.global_.offwidth = int(max_render_size[1])
    spec.visual.global_.offheight = int(max_render_size[0])
    spec.visual.headlight.ambient = np.array([0.45, 0.45, 0.45])
    spec.visual.headlight.diffuse = np.array([0.5, 0.5, 0.5])
    spec.stat.center = np.array([0.45, 0.0, 0.2])
    spec.stat.extent = 1.0

    world = spec.worldbody
    world.add_light(name="top", pos=[0.5, 0.0, 1.5], dir=[0.0, 0.0, -1.0], castshadow=False)
    world.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(TABLE_SIZE),
        pos=list(TABLE_CENTRE),
        rgba=[0.62, 0.55, 0.45, 1.0],
        friction=[1.0, 0.005, 0.0001],
    )
    eye = np.asarray(front_eye, dtype=float)
    world.add_camera(
        name="front", pos=list(eye), quat=list(look_at_quat(eye, front_target)), fovy=50.0
    )


def add_wrist_camera(spec: mujoco.MjSpec, robot: RobotSpec, name: str = "wrist") -> None:
    """A camera `name` on the hand of `robot` (in `spec`, its own robot spec), at
    `robot.wrist_camera`, looking at the space between the fingers."""
    ee_parent = spec.site(robot.ee_site).parent
    site = spec.site(robot.ee_site)
    r_site = np.zeros(9)
    mujoco.mju_quat2Mat(r_site, np.asarray(site.quat, dtype=float))
    r_site = r_site.reshape(3, 3)
    eye_ee, target_ee = (np.asarray(v, dtype=float) for v in robot.wrist_camera)
    eye_b = site.pos + r_site @ eye_ee
    target_b = site.pos + r_site @ target_ee
    ee_parent.add_camera(
        name=name,
        pos=list(eye_b),
        quat=list(look_at_quat(eye_b, target_b, up=r_site @ np.array([-1.0, 0.0, 0.0]))),
        fovy=75.0,
    )


def subtree_geoms(model: mujoco.MjModel, root_body: int) -> list[int]:
    """Collidable geom ids in the subtree of `root_body`."""
    out = []
    for g in range(model.ngeom):
        b = model.geom_bodyid[g]
        while b != 0 and b != root_body:
            b = model.body_parentid[b]
        if b == root_body and (model.geom_contype[g] or model.geom_conaffinity[g]):
            out.append(g)
    return out
