"""Watertight triangle meshes with outward normals: surfaces of revolution, boxes and blobs.

Every mesh is `(vertices (V, 3) float32 metres, faces (F, 3) int32)` in its object frame: the axis of a
surface of revolution is +z and the object stands on z = 0.
"""

from __future__ import annotations

import numpy as np

Mesh = tuple[np.ndarray, np.ndarray]


def revolve(profile: np.ndarray, segments: int = 48) -> Mesh:
    """Revolve a closed (r, z) profile about the z axis.

    profile: (P, 2) float, (radius, height) in metres, starting and ending on the axis (r = 0), traversed
    with the solid on its left (bottom outward, up the outside, down the inside), which makes the normals
    point outwards. A point repeated twice in a row makes a sharp crease (its two rings get separate normals).
    """
    profile = np.asarray(profile, dtype=np.float64)
    if profile.ndim != 2 or profile.shape[1] != 2 or len(profile) < 3:
        raise ValueError(f"profile must be (P >= 3, 2), got {profile.shape}")
    if profile[0, 0] != 0 or profile[-1, 0] != 0:
        raise ValueError("profile must start and end on the axis (r = 0)")
    theta = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    cos, sin = np.cos(theta), np.sin(theta)
    vertices: list[np.ndarray] = []
    index = np.zeros((len(profile), segments), dtype=np.int64)
    count = 0
    for i, (r, z) in enumerate(profile):
        if r <= 0:  # a pole: one vertex shared by the whole ring
            vertices.append(np.array([[0.0, 0.0, z]]))
            index[i] = count
            count += 1
        else:
            vertices.append(np.stack([r * cos, r * sin, np.full(segments, z)], axis=1))
            index[i] = count + np.arange(segments)
            count += segments
    a = index[:-1, :]
    b = np.roll(index[:-1, :], -1, axis=1)
    c = index[1:, :]
    d = np.roll(index[1:, :], -1, axis=1)
    # (a, b, c) has normal cross(theta direction, profile direction): outward for a left-hand solid.
    # A repeated profile point (a crease) adds no band: its two rings only carry separate normals.
    band = np.any(profile[1:] != profile[:-1], axis=1)
    a, b, c, d = a[band], b[band], c[band], d[band]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([c, b, d], -1).reshape(-1, 3)])
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return np.concatenate(vertices).astype(np.float32), faces[keep].astype(np.int32)


def thin_wall(outer: np.ndarray, wall: float | np.ndarray, base: float, foot: np.ndarray | None = None) -> np.ndarray:
    """The closed profile of an open vessel from its outer wall.

    outer: (P, 2) (r, z) from the bottom rim (z = 0) up to the lip, r > 0. The inner wall is the outer one
    moved `wall` metres inwards (along the profile normal; one value, or one per profile point); the inside
    bottom is `base` metres above z = 0.
    foot: optional (Q, 2) profile from the axis at z = 0 up to `outer[0]` (a wine glass's foot and stem);
    without it the vessel has a flat bottom with a sharp rim.
    """
    outer = np.asarray(outer, dtype=np.float64)
    tangent = np.gradient(outer, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True) + 1e-12
    inward = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)  # left of the upward direction = towards axis
    inner = outer + np.reshape(wall, (-1, 1)) * inward
    inner = inner[inner[:, 1] > base]
    inner[:, 0] = np.maximum(inner[:, 0], 1e-4)
    bottom_r = float(np.interp(base, inner[:, 1], inner[:, 0])) if len(inner) > 1 else outer[0, 0] - wall
    lip_out, lip_in = outer[-1], inner[-1]
    start = [[0.0, 0.0], outer[0], outer[0]] if foot is None else list(foot)  # sharp bottom rim
    bottom = [max(bottom_r, 1e-4), base]
    parts = [start, outer[1:], [lip_out, lip_in], inner[::-1], [bottom, bottom, [0.0, base]]]  # flat lip
    return np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in parts])


def solid(outer: np.ndarray) -> np.ndarray:
    """The closed profile of a solid of revolution (can, cylinder) from its outer wall, with sharp rims."""
    outer = np.asarray(outer, dtype=np.float64)
    return np.concatenate([[[0.0, outer[0, 1]]], [outer[0]], outer, [outer[-1]], [[0.0, outer[-1, 1]]]])


def box(size: tuple[float, float, float]) -> Mesh:
    """An axis-aligned box standing on z = 0, centred on the z axis; 4 vertices per face (flat normals)."""
    sx, sy, sz = (float(s) for s in size)
    # corner k has x = bit 0, y = bit 1, z = bit 2
    corners = np.array([[(k & 1) - 0.5, ((k >> 1) & 1) - 0.5, (k >> 2) & 1] for k in range(8)], np.float64)
    corners *= [sx, sy, sz]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    vertices, faces = [], []
    for q in quads:
        base = len(vertices)
        vertices.extend(corners[list(q)])
        faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.asarray(vertices, np.float32), np.asarray(faces, np.int32)


def hollow_box(size: tuple[float, float, float], wall: float, open_top: bool) -> Mesh:
    """A thin-walled rectangular container standing on z = 0: a closed box, or an open tray with a rim.

    The outer box with normals outwards plus an inner box `wall` smaller with normals into the cavity, so the
    material (glass, metal) is the shell between them; flat normals (4 vertices per face).
    """
    sx, sy, sz = (float(s) for s in size)
    inner = (sx - 2 * wall, sy - 2 * wall, sz - (wall if open_top else 2 * wall))
    if min(inner) <= 0:
        raise ValueError(f"wall {wall} m is too thick for a box of {size}")
    outer_v, outer_f = box(size)
    inner_v, inner_f = box(inner)
    inner_v = inner_v + np.array([0.0, 0.0, wall], np.float32)
    if open_top:  # the inner walls end exactly at the rim (float32 sums would leave a hairline gap)
        inner_v[np.abs(inner_v[:, 2] - sz) < 1e-6, 2] = np.float32(sz)
    inner_f = inner_f[:, ::-1]  # normals into the cavity
    if not open_top:
        return np.concatenate([outer_v, inner_v]), np.concatenate([outer_f, inner_f + len(outer_v)])
    # Drop both top faces (quad 1 of `box`: vertices 4-7, faces 2-3) and close the gap with a rim at z = sz.
    keep = np.r_[0:2, 4:12]
    outer_f, inner_f = outer_f[keep], inner_f[keep]
    ring = [(-1, -1), (1, -1), (1, 1), (-1, 1)]  # counter-clockwise seen from above
    rim_v, rim_f = [], []
    for k in range(4):
        (ax, ay), (bx, by) = ring[k], ring[(k + 1) % 4]
        base = len(outer_v) + len(inner_v) + len(rim_v)
        rim_v += [(ax * sx / 2, ay * sy / 2, sz), (bx * sx / 2, by * sy / 2, sz),
                  (bx * inner[0] / 2, by * inner[1] / 2, sz), (ax * inner[0] / 2, ay * inner[1] / 2, sz)]
        rim_f += [(base, base + 1, base + 2), (base, base + 2, base + 3)]  # normal +z
    vertices = np.concatenate([outer_v, inner_v, np.asarray(rim_v, np.float32)])
    faces = np.concatenate([outer_f, inner_f + len(outer_v), np.asarray(rim_f, np.int32)])
    return vertices, faces.astype(np.int32)


def blob(rng: np.random.Generator, radius: float, squash: float, roughness: float) -> Mesh:
    """A smooth irregular closed blob: an icosphere displaced by a few random low-frequency waves."""
    vertices, faces = icosphere(3)
    direction = rng.normal(size=(4, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    frequency = rng.uniform(1.0, 3.0, size=4)
    phase = rng.uniform(0, 2 * np.pi, size=4)
    bump = np.sin(vertices @ direction.T * frequency + phase) @ rng.uniform(0.3, 1.0, size=4)
    scaled = vertices * (radius * (1.0 + roughness * bump / 4.0))[:, None]
    scaled[:, 2] *= squash
    scaled[:, 2] -= scaled[:, 2].min()
    return scaled.astype(np.float32), faces


def icosphere(subdivisions: int) -> Mesh:
    """A unit icosphere, (V, 3) float64 vertices and (F, 3) int32 outward faces."""
    t = (1 + 5 ** 0.5) / 2
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
         [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
         [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11],
         [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    vertices = [np.array(p, float) / np.linalg.norm(p) for p in v]
    faces = f
    for _ in range(subdivisions):
        faces = _subdivide(vertices, faces)
    return np.asarray(vertices), np.asarray(faces, np.int32)


def _subdivide(vertices: list[np.ndarray], faces: list[list[int]]) -> list[list[int]]:
    """Split every triangle into four, appending the (unit-sphere) edge midpoints to `vertices`."""
    midpoint: dict[tuple[int, int], int] = {}

    def mid(i: int, j: int) -> int:
        key = (min(i, j), max(i, j))
        if key not in midpoint:
            p = vertices[i] + vertices[j]
            vertices.append(p / np.linalg.norm(p))
            midpoint[key] = len(vertices) - 1
        return midpoint[key]

    new = []
    for a, b, c in faces:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        new += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
    return new


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals, (V, 3) float32 unit vectors (zero-area faces contribute nothing)."""
    v = vertices.astype(np.float64)
    n = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    out = np.zeros_like(v)
    for k in range(3):
        np.add.at(out, faces[:, k], n)
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return (out / np.maximum(length, 1e-20)).astype(np.float32)


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Enclosed volume in m³; positive when the normals point outwards."""
    v = vertices.astype(np.float64)
    return float(np.einsum("ij,ij->i", v[faces[:, 0]], np.cross(v[faces[:, 1]], v[faces[:, 2]])).sum() / 6)


def merge_duplicates(vertices: np.ndarray, faces: np.ndarray) -> Mesh:
    """The same triangles with bit-identical vertices merged (crease rings share positions): an indexed
    watertight mesh for physics and export, geometrically identical to the rendered one."""
    unique, inverse = np.unique(vertices, axis=0, return_inverse=True)
    return unique.astype(np.float32), inverse.reshape(-1)[faces].astype(np.int32)
