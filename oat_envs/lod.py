"""Level of detail for rendering: decimated copies of heavy visual meshes.

Rendering is software (llvmpipe) on CPU-only machines and its cost is dominated by triangles,
not pixels: the Menagerie UR5e + 2F-85 visual meshes (~190k faces) render at ~30 ms per camera.
Every visual-only geom (contype = conaffinity = 0) whose mesh has more than `max_faces` faces
gets a copy of that mesh simplified by vertex clustering; collision geoms keep the original.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray


def cluster_decimate(verts: NDArray, faces: NDArray, cell: float) -> tuple[NDArray, NDArray]:
    """Vertex clustering: merge the vertices in each `cell`-sized voxel [m], drop dead faces.

    Args:
        verts: (V, 3) vertices; faces: (F, 3) vertex indices.
    Returns:
        (V', 3) merged vertices (cluster means), (F', 3) faces.
    """
    keys = np.floor(verts / cell).astype(np.int64)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    new_verts = np.zeros((counts.size, 3))
    np.add.at(new_verts, inverse, verts)
    new_verts /= counts[:, None]
    f = inverse[faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = np.unique(np.sort(f[keep], axis=1), axis=0, return_index=True)[1]
    f = inverse[faces][keep][np.sort(f)]
    return new_verts, f


def _quat_mat(q: NDArray) -> NDArray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


def add_render_lods(spec: mujoco.MjSpec, max_faces: int = 1500) -> int:
    """Point heavy visual-only mesh geoms at decimated copies; returns how many were made."""
    model = spec.compile()
    heavy: dict[str, list[mujoco.MjsGeom]] = {}
    for g in spec.geoms:
        if g.type != mujoco.mjtGeom.mjGEOM_MESH or g.contype or g.conaffinity:
            continue
        mid = model.mesh(g.meshname).id
        if model.mesh_facenum[mid] > max_faces:
            heavy.setdefault(g.meshname, []).append(g)
    for name, geoms in heavy.items():
        i = model.mesh(name).id
        va, nv = model.mesh_vertadr[i], model.mesh_vertnum[i]
        fa, nf = model.mesh_faceadr[i], model.mesh_facenum[i]
        verts = model.mesh_vert[va : va + nv].astype(float)
        faces = model.mesh_face[fa : fa + nf].astype(np.int64)
        # Back to the asset's (scaled) frame, so MuJoCo's own centring gives the same placement.
        verts = verts @ _quat_mat(model.mesh_quat[i]).T + model.mesh_pos[i]
        extent = float(np.linalg.norm(verts.max(0) - verts.min(0)))
        cell = extent / 60.0
        v, f = cluster_decimate(verts, faces, cell)
        while f.shape[0] > max_faces and cell < extent:
            cell *= 1.4
            v, f = cluster_decimate(verts, faces, cell)
        if f.shape[0] < 4:
            continue
        src = spec.mesh(name)
        lod = spec.add_mesh(name=f"{name}_lod")
        lod.uservert = v.reshape(-1).tolist()
        lod.userface = f.reshape(-1).tolist()
        lod.inertia = src.inertia
        for g in geoms:
            g.meshname = lod.name
    return len(heavy)
