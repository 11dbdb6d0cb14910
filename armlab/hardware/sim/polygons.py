"""Plane geometry on convex polygons seen from above (N×2 arrays of world x, y in mm, counter-clockwise)."""

from __future__ import annotations

import math

import numpy as np


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The z component of the cross product of 2-vectors (elementwise over leading axes)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def polygon_area(poly: np.ndarray) -> float:
    """Area (mm²) of a polygon."""
    if len(poly) < 3:
        return 0.0
    return float(0.5 * np.sum(_cross(poly, np.roll(poly, -1, axis=0))))


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    """Area centroid of a convex polygon (falls back to the vertex mean when degenerate)."""
    area = polygon_area(poly)
    if area < 1e-9:
        return poly.mean(axis=0)
    nxt = np.roll(poly, -1, axis=0)
    c = _cross(poly, nxt)
    return ((poly + nxt) * c[:, None]).sum(axis=0) / (6.0 * area)


def inside_depth(poly: np.ndarray, points):
    """Signed distance (mm) from a point, or from each of N points (N×2 or N×3, z ignored), to the boundary of a
    convex polygon, positive inside."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))[:, :2]
    edges = np.roll(poly, -1, axis=0) - poly
    lengths = np.maximum(np.linalg.norm(edges, axis=1), 1e-12)
    depth = (_cross(edges[None, :, :], pts[:, None, :] - poly[None, :, :]) / lengths).min(axis=1)
    return float(depth[0]) if np.ndim(points) == 1 else depth


def clip_polygon(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """Intersection of two convex polygons (Sutherland–Hodgman); empty (0×2) when they do not overlap."""
    out = subject
    for a, b in zip(clip, np.roll(clip, -1, axis=0), strict=True):
        if len(out) == 0:
            break
        edge = b - a
        side = _cross(edge, out - a)
        kept = []
        for i in range(len(out)):
            j = (i + 1) % len(out)
            if side[i] >= 0:
                kept.append(out[i])
            if (side[i] >= 0) != (side[j] >= 0):
                t = side[i] / (side[i] - side[j])
                kept.append(out[i] + t * (out[j] - out[i]))
        out = np.array(kept).reshape(-1, 2)
    return out


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (monotone chain)."""
    pts = sorted(map(tuple, np.round(points, 9)))
    if len(pts) < 3:
        return np.array(pts).reshape(-1, 2)

    def half(seq):
        chain: list = []
        for p in seq:
            while len(chain) >= 2 and _cross(np.subtract(chain[-1], chain[-2]), np.subtract(p, chain[-2])) <= 0:
                chain.pop()
            chain.append(p)
        return chain[:-1]

    return np.array(half(pts) + half(pts[::-1]))


def bounding_rectangle(points: np.ndarray, yaw: float) -> np.ndarray:
    """The rectangle with edges along yaw and yaw + π/2 (rad) that bounds ``points`` (N×2), counter-clockwise."""
    u = np.array([math.cos(yaw), math.sin(yaw)])
    v = np.array([-math.sin(yaw), math.cos(yaw)])
    a, b = points @ u, points @ v
    return np.array(
        [lo * u + hi * v for lo, hi in ((a.min(), b.min()), (a.max(), b.min()), (a.max(), b.max()), (a.min(), b.max()))]
    )
