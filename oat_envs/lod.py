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


def _rows_as_keys(rows: NDArray) -> NDArray:
    """(N, 3) non-negative int64 rows -> (N,) int64 keys in the rows' lexicographic order (so
    `np.unique` on the keys orders like `np.unique(rows, axis=0)`, ~10x faster)."""
    span = rows.max(axis=0) + 1 if rows.size else np.ones(3, np.int64)
    if float(span[0]) * float(span[1]) * float(span[2]) >= 2.0**62:
        raise ValueError("cluster_decimate: grid too fine for 64-bit keys")
    return (rows[:, 0] * span[1] + rows[:, 1]) * span[2] + rows[:, 2]


def cluster_decimate(verts: NDArray, faces: NDArray, cell: float) -> tuple[NDArray, NDArray]:
    """Vertex clustering: merge the vertices in each `cell`-sized voxel [m], drop dead faces.

    Args:
        verts: (V, 3) vertices; faces: (F, 3) vertex indices.
    Returns:
        (V', 3) merged vertices (cluster means, clusters in voxel order), (F', 3) faces (the
        first of each set of faces on the same three clusters, in their original order).
    """
    keys = np.floor(verts / cell).astype(np.int64)
    keys -= keys.min(axis=0)
    _, inverse, counts = np.unique(_rows_as_keys(keys), return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    new_verts = np.stack(
        [np.bincount(inverse, weights=verts[:, k], minlength=counts.size) for k in range(3)], 1
    )
    new_verts /= counts[:, None]
    f = inverse[faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = f[keep]
    first = np.unique(_rows_as_keys(np.sort(f, axis=1)), return_index=True)[1]
    return new_verts, f[np.sort(first)]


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
