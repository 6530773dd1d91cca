"""`oat_envs.lod.cluster_decimate` against a plain-Python vertex clustering (dicts of voxel
tuples, faces kept in order of first appearance): the same vertices and faces, exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oat_envs.lod import cluster_decimate


def _reference(verts: np.ndarray, faces: np.ndarray, cell: float):
    """Clusters are voxels in lexicographic order; a vertex's cluster is its voxel's; each
    cluster's vertex is the mean of its members, summed in vertex order."""
    voxel = [tuple(math.floor(c / cell) for c in v) for v in verts.tolist()]
    order = {key: i for i, key in enumerate(sorted(set(voxel)))}
    sums = [[0.0, 0.0, 0.0] for _ in order]
    counts = [0] * len(order)
    for v, key in zip(verts.tolist(), voxel, strict=True):
        i = order[key]
        counts[i] += 1
        for k in range(3):
            sums[i][k] += v[k]
    new = np.array([[s / n for s in row] for row, n in zip(sums, counts, strict=True)])
    seen, out = set(), []
    for a, b, c in faces.tolist():
        f = (order[voxel[a]], order[voxel[b]], order[voxel[c]])
        if len(set(f)) < 3 or tuple(sorted(f)) in seen:
            continue  # collapsed, or the same three clusters as an earlier face
        seen.add(tuple(sorted(f)))
        out.append(f)
    return new, np.array(out, dtype=np.int64).reshape(-1, 3)


def _sphere(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A noisy UV sphere around a point off the origin (negative coordinates included)."""
    th, ph = np.meshgrid(np.linspace(0, np.pi, n), np.linspace(0, 2 * np.pi, 2 * n, endpoint=False))
    v = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    v = 0.05 * v + np.array([-0.3, 0.1, -0.02]) + rng.normal(0, 1e-4, v.shape)
    rows, cols = 2 * n, n
    idx = np.arange(rows * cols).reshape(rows, cols)
    a, b = idx, np.roll(idx, -1, axis=0)
    quads = np.stack([a[:, :-1], b[:, :-1], b[:, 1:], a[:, 1:]], -1).reshape(-1, 4)
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    return v, faces


@pytest.mark.parametrize("cell", [0.004, 0.011, 0.03])
def test_cluster_decimate_equals_plain_clustering(cell: float):
    verts, faces = _sphere(40, np.random.default_rng(0))
    got_v, got_f = cluster_decimate(verts, faces, cell)
    want_v, want_f = _reference(verts, faces, cell)
    np.testing.assert_array_equal(got_v, want_v)
    np.testing.assert_array_equal(got_f, want_f)
    assert 4 <= len(got_f) < len(faces)
