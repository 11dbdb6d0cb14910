"""Synthetic RGB-D camera: renders the board, tags, blocks and the arm as the overhead RealSense would see them.

A z-buffer rasteriser on OpenCV: every solid is a set of planar convex faces; a face is filled with
``cv2.fillConvexPoly`` inside its bounding box and its per-pixel depth comes from its plane (for n·X = c in
camera coordinates, z = c / (n·r) with r = K⁻¹[u v 1]). The board and tags are textured planes drawn with
``cv2.warpPerspective``. The static scene (table, board, tags, objects) is cached on ``world.version``; a frame
copies it, draws the arm (and any object that moved since the cache was made) with a depth test, applies lens
distortion, then colour noise and the depth sensor's bias, scale, noise, edge holes and dropouts. A
``StationLook`` (``station_look``) gives a real station's board, table, light, block colours and depth artefacts:
by default one drawn from the measured stations by the renderer's seed; ``StationLook.ideal()`` is the clean look.

Units: mm and rad; pixel centres at integer coordinates (OpenCV). Depth is along the camera's z axis.
Labels (uint16): ``LABEL_BOARD`` 0, ``LABEL_TABLE``, ``LABEL_ARM``, ``LABEL_TAG + tag id`` (the printed tag and
its white margin), ``LABEL_OBJECT + object id``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import cv2
import numpy as np

from armlab.board import MOUNT_X_MM, MOUNT_Y_MM, BoardLayout
from armlab.hardware.sim import look_fields
from armlab.hardware.sim.objects import ARCH_CUT_RATIO, COLOR_BGR
from armlab.hardware.sim.sim_board import BoardLook, horizontal_lines, vertical_lines
from armlab.hardware.sim.station_look import RAMP_PER_BLUR, StationLook
from armlab.hardware.sim.tags import detection_cells, tag_bitmap
from armlab.kinematics.arm_shape import arm_solids
from armlab.kinematics.geometry import RX200, ArmGeometry
from armlab.kinematics.transforms import invert, rot_x, rot_z, transform

LABEL_BOARD = 0
LABEL_TABLE = 1
LABEL_ARM = 2
LABEL_TAG = 100
LABEL_OBJECT = 1000

TABLE_Z = -12.0
"""The table top around the board (mm), the board's thickness below its surface."""
TABLE_BGR = (70, 95, 120)
ARM_BGR = (42, 40, 38)
LIGHT_DIRECTION = np.array([0.3, -0.4, 1.0]) / np.linalg.norm([0.3, -0.4, 1.0])
"""Unit vector toward the light (world frame)."""
AMBIENT = 0.4
BOARD_PX_PER_MM = 2.0
TAG_CELL_TEXELS = 8
NEAR_MM = 20.0
DEPTH_EDGE_MM = 25.0
"""A depth jump larger than this between neighbours leaves a hole (0) on both sides."""
DEPTH_NOISE_AT_1M = 2.0
"""Depth noise σ (mm) at 1 m; it grows with the square of the distance."""
COLOR_NOISE = 2.0
"""Colour noise σ (intensity levels)."""
DROPOUT_FRACTION = 0.0005
"""Share of depth pixels dropped (0) at random in each frame."""
NOISE_MARGIN = 64
"""The noise pools are this many pixels larger than the image; each frame reads a random window of them."""
CYLINDER_SIDES = 20


def default_K() -> np.ndarray:
    """Colour intrinsics like the lab's RealSense at 1280×720 (px)."""
    return np.array([[900.0, 0.0, 640.0], [0.0, 900.0, 360.0], [0.0, 0.0, 1.0]])


def lab_extrinsic(seed: int | None = None) -> np.ndarray:
    """A lab-like E = T_camera_world (mm): the world origin ≈1.0–1.05 m along the optical axis and ≈150–190 mm
    toward the image bottom, the camera tilted 8–15° about its x axis, with ±2° roll and yaw.

    Fixed when ``seed`` is None, otherwise drawn uniformly from those ranges.
    """
    if seed is None:
        t, tilt, roll, yaw = (5.0, 170.0, 1025.0), 11.0, 0.8, -0.6
    else:
        rng = np.random.default_rng(seed)
        t = (rng.uniform(-20, 20), rng.uniform(150, 190), rng.uniform(1000, 1050))
        tilt, roll, yaw = rng.uniform(8, 15), rng.uniform(-2, 2), rng.uniform(-2, 2)
    R = rot_z(math.radians(roll)) @ rot_x(math.pi + math.radians(tilt)) @ rot_z(math.radians(yaw))
    return transform(R, t)


@dataclass(frozen=True, eq=False)
class CameraModel:
    """A pinhole camera with optional Brown–Conrady distortion (k1, k2, p1, p2, k3) at pose T_world_camera."""

    width: int = 1280
    height: int = 720
    K: np.ndarray = field(default_factory=default_K)
    distortion: np.ndarray = field(default_factory=lambda: np.zeros(5))
    T_world_camera: np.ndarray = field(default_factory=lambda: invert(lab_extrinsic()))

    @property
    def T_camera_world(self) -> np.ndarray:
        """The extrinsic matrix E."""
        return invert(self.T_world_camera)

    @property
    def distorted(self) -> bool:
        return bool(np.any(np.asarray(self.distortion) != 0))

    def project(self, points_world) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) and camera z (N,, mm) of world points (N, 3), with the lens distortion applied."""
        T = self.T_camera_world
        P = np.ascontiguousarray(points_world, float).reshape(-1, 3)
        rvec = cv2.Rodrigues(T[:3, :3])[0]
        uv = cv2.projectPoints(P, rvec, T[:3, 3].copy(), self.K, np.asarray(self.distortion, float))[0]
        return uv.reshape(-1, 2), P @ T[2, :3] + T[2, 3]


def lab_camera(seed: int | None = None) -> CameraModel:
    """The default camera: lab intrinsics, no distortion, the pose of ``lab_extrinsic(seed)``."""
    return CameraModel(T_world_camera=invert(lab_extrinsic(seed)))


@dataclass(frozen=True, eq=False)
class Mesh:
    """Planar convex faces in the world, packed: the vertices of every face in turn (N, 3) mm, where each face
    starts (F + 1 offsets), outward unit normals (F, 3), Lambert-shaded BGR (F, 3) and labels (F,)."""

    vertices: np.ndarray
    starts: np.ndarray
    normals: np.ndarray
    colors: np.ndarray
    labels: np.ndarray

    @staticmethod
    def join(meshes) -> Mesh:
        meshes = list(meshes)
        if not meshes:
            return Mesh(np.zeros((0, 3)), np.zeros(1, int), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int))
        offsets = np.cumsum([0] + [len(m.vertices) for m in meshes])
        starts = np.concatenate([[0]] + [m.starts[1:] + o for m, o in zip(meshes, offsets, strict=False)])
        return Mesh(np.concatenate([m.vertices for m in meshes]), starts,
                    np.concatenate([m.normals for m in meshes]), np.concatenate([m.colors for m in meshes]),
                    np.concatenate([m.labels for m in meshes]))


@dataclass(frozen=True, eq=False)
class RenderResult:
    """One rendered frame and the ground truth it was made from."""

    color: np.ndarray
    depth: np.ndarray
    labels: np.ndarray
    K: np.ndarray
    distortion: np.ndarray
    T_world_camera: np.ndarray
    objects: tuple
    joints: np.ndarray
    gripper_mm: float


# ---------------------------------------------------------------------------------------------- meshes


def _prism(outline, caps, lo: float, hi: float, profile_xz: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 2-D shape extruded from ``lo`` to ``hi`` (local mm), packed as (vertices, starts, normals).

    ``outline`` is the counter-clockwise boundary (n, 2) and ``caps`` its convex pieces. The shape lies in the
    x-y plane extruded along z, or with ``profile_xz`` in the x-z plane extruded along y.
    """
    order = [0, 2, 1] if profile_xz else [0, 1, 2]

    def lift(ab, t):
        return np.column_stack([ab, np.full(len(ab), t)])[:, order]

    up = np.array([0.0, 0.0, 1.0])[order]
    faces = [(lift(c, hi), up) for c in caps] + [(lift(c, lo), -up) for c in caps]
    outline = np.asarray(outline, float)
    for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True):
        d = b - a
        n = np.array([d[1], -d[0], 0.0]) / np.hypot(*d)
        faces.append((np.array([[*a, lo], [*b, lo], [*b, hi], [*a, hi]])[:, order], n[order]))
    starts = np.cumsum([0] + [len(v) for v, _ in faces])
    return np.concatenate([v for v, _ in faces]), starts, np.array([n for _, n in faces])


def _rectangle(hx: float, hy: float) -> np.ndarray:
    return np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])


def _circle(r: float, start: float, stop: float, n: int) -> np.ndarray:
    a = np.linspace(start, stop, n)
    return np.column_stack([r * np.cos(a), r * np.sin(a)])


def _arch(dx: float, dy: float, h: float):
    """A box with a half-cylinder cut from its underside (``world.ARCH_CUT_RATIO``), profile in x-z."""
    w = dx / 2
    r = ARCH_CUT_RATIO * w
    arc = _circle(r, math.pi, 0.0, 9)
    outline = np.vstack([[[-w, 0.0]], arc, [[w, 0.0], [w, h], [-w, h]]])
    caps = [np.array([[-w, 0.0], [-r, 0.0], [-r, h], [-w, h]]), np.array([[r, 0.0], [w, 0.0], [w, h], [r, h]])]
    caps += [np.array([p, q, [q[0], h], [p[0], h]]) for p, q in zip(arc[:-1], arc[1:], strict=True)]
    return _prism(outline, caps, -dy / 2, dy / 2, profile_xz=True)


@lru_cache(maxsize=256)
def local_mesh(kind: str, dims: tuple[float, float, float]):
    """An object's packed faces (vertices, starts, normals) in its own frame (origin at its bottom-face centre,
    z up); ``dims`` = (dx, dy, h) mm as ``objects.SimObject`` defines them."""
    dx, dy, h = (float(v) for v in dims)
    if kind == "cylinder":
        c = _circle(dx / 2, 0.0, 2 * math.pi, CYLINDER_SIDES + 1)[:-1]
        return _prism(c, [c], 0.0, h, profile_xz=False)
    if kind == "triangle":
        tri = np.array([[-dx / 2, -dy / 3], [dx / 2, -dy / 3], [0.0, 2 * dy / 3]])
        return _prism(tri, [tri], 0.0, h, profile_xz=False)
    if kind == "semicircle":
        half_disc = _circle(dx / 2, 0.0, math.pi, CYLINDER_SIDES // 2 + 1)
        return _prism(half_disc, [half_disc], -dy / 2, dy / 2, profile_xz=True)
    if kind == "arch":
        return _arch(dx, dy, h)
    rect = _rectangle(dx / 2, dy / 2)
    return _prism(rect, [rect], 0.0, h, profile_xz=False)


@lru_cache(maxsize=64)
def _solid_mesh(kind: str, half_extents: tuple[float, float, float]):
    """A centred box or z-axis cylinder, packed (vertices, starts, normals)."""
    hx, hy, hz = half_extents
    outline = _circle(hx, 0.0, 2 * math.pi, 17)[:-1] if kind == "cylinder" else _rectangle(hx, hy)
    return _prism(outline, [outline], -hz, hz, profile_xz=False)


def _posed(local, T: np.ndarray, albedo, label: int) -> Mesh:
    """A packed local mesh placed by T (4×4), shaded by its normals against ``LIGHT_DIRECTION``."""
    vertices, starts, normals = local
    R, t = T[:3, :3], T[:3, 3]
    normals = normals @ R.T
    shade = AMBIENT + (1.0 - AMBIENT) * np.maximum(normals @ LIGHT_DIRECTION, 0.0)
    colors = shade[:, None] * np.asarray(albedo, float)
    return Mesh(vertices @ R.T + t, starts, normals, colors, np.full(len(normals), label))


@lru_cache(maxsize=4096)
def object_mesh(obj) -> Mesh:
    """World mesh of one ``SimObject`` (cached per object value); a prop is drawn part by part (``props.parts``)."""
    from armlab.hardware.sim import props

    label = LABEL_OBJECT + int(obj.id)
    if obj.kind in props.PROP_KINDS:
        T = obj.pose()
        return Mesh.join(_posed(_solid_mesh(p.shape, p.half_extents), T @ p.pose, COLOR_BGR[p.color], label)
                         for p in props.parts(obj))
    local = local_mesh(obj.kind, tuple(obj.dims))
    return _posed(local, obj.pose(), COLOR_BGR[obj.color], label)


def arm_mesh(joints, gripper_mm: float, geometry: ArmGeometry = RX200) -> Mesh:
    """World mesh of the arm's solids (``arm_shape.arm_solids``) in the RX200's dark grey."""
    return Mesh.join(_posed(_solid_mesh(s.kind, tuple(s.half_extents)), s.pose, ARM_BGR, LABEL_ARM)
                     for s in arm_solids(joints, gripper_mm, geometry))


# ---------------------------------------------------------------------------------------------- raster


class _Buffers:
    """Colour (BGR uint8), depth (float32 mm, camera z; inf = empty) and labels (uint16)."""

    def __init__(self, height: int, width: int):
        self.color = np.zeros((height, width, 3), np.uint8)
        self.depth = np.full((height, width), np.inf, np.float32)
        self.labels = np.zeros((height, width), np.uint16)

    def copy(self) -> _Buffers:
        other = object.__new__(_Buffers)
        other.color, other.depth, other.labels = self.color.copy(), self.depth.copy(), self.labels.copy()
        return other


class _Rasteriser:
    """Draws faces and textured planes into ``_Buffers`` for one ideal (undistorted) pinhole camera."""

    def __init__(self, model: CameraModel):
        self.model = model
        self.K = np.asarray(model.K, float)
        T = model.T_camera_world
        self.R, self.t = T[:3, :3], T[:3, 3]
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        self.f, self.c = np.array([fx, fy]), np.array([cx, cy])
        self.rx = ((np.arange(model.width) - cx) / fx).astype(np.float32)
        self.ry = ((np.arange(model.height) - cy) / fy).astype(np.float32)

    def _plane_depth(self, n_cam, c: float, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        denom = n_cam[0] * self.rx[None, x0:x1] + n_cam[1] * self.ry[y0:y1, None] + np.float32(n_cam[2])
        with np.errstate(divide="ignore"):
            z = np.float32(c) / denom
        z[z <= 0] = np.inf
        return z

    def _mask(self, P_cam: np.ndarray):
        """Pixel bbox (x0, y0, x1, y1) and fill mask of a camera-frame convex polygon; None when not visible."""
        if P_cam[:, 2].min() < NEAR_MM:
            return None
        uv = P_cam[:, :2] / P_cam[:, 2:] * self.f + self.c
        x0, y0 = np.maximum(np.floor(uv.min(axis=0)).astype(int), 0)
        x1, y1 = np.minimum(np.ceil(uv.max(axis=0)).astype(int) + 1, (self.model.width, self.model.height))
        if x1 <= x0 or y1 <= y0:
            return None
        mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.fillConvexPoly(mask, np.round((uv - (x0, y0)) * 16).astype(np.int32), 1, cv2.LINE_8, 4)
        return (x0, y0, x1, y1), mask.view(bool)

    def draw_mesh(self, buf: _Buffers, mesh: Mesh, gain: np.ndarray | None = None) -> None:
        """Fill the mesh's front faces, nearest wins, each within its corners' depths.

        ``gain`` (H×W×3 float32) lights each face by its value at the face's centroid; None leaves it unlit.
        """
        if len(mesh.normals) == 0:
            return
        W, H = self.model.width, self.model.height
        first = mesh.starts[:-1]
        P = mesh.vertices @ self.R.T + self.t
        n = mesh.normals @ self.R.T
        c = np.einsum("ij,ij->i", n, P[first])
        zmin, zmax = np.minimum.reduceat(P[:, 2], first), np.maximum.reduceat(P[:, 2], first)
        uv = P[:, :2] / np.maximum(P[:, 2:], NEAR_MM) * self.f + self.c
        lo = np.floor(np.minimum.reduceat(uv, first, axis=0)).astype(int)
        hi = np.ceil(np.maximum.reduceat(uv, first, axis=0)).astype(int) + 1
        lo, hi = np.maximum(lo, 0), np.minimum(hi, (W, H))
        visible = (c < -1e-6) & (zmin >= NEAR_MM) & np.all(hi > lo, axis=1)
        colors = mesh.colors
        if gain is not None:
            centre = np.add.reduceat(uv, first, axis=0) / np.diff(mesh.starts)[:, None]
            cu = np.clip(centre[:, 0].astype(int), 0, W - 1)
            cv_ = np.clip(centre[:, 1].astype(int), 0, H - 1)
            colors = colors * gain[cv_, cu]
        colors = np.clip(colors, 0, 255).astype(np.uint8)
        pts = np.round(uv * 16).astype(np.int32)
        n32, c32 = n.astype(np.float32), c.astype(np.float32)
        for f in np.flatnonzero(visible).tolist():
            (x0, y0), (x1, y1) = lo[f].tolist(), hi[f].tolist()
            mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
            cv2.fillConvexPoly(mask, pts[mesh.starts[f] : mesh.starts[f + 1]] - (x0 * 16, y0 * 16), 1,
                               cv2.LINE_8, 4)
            nx, ny, nz = n32[f]
            with np.errstate(divide="ignore", invalid="ignore"):
                z = c32[f] / (nx * self.rx[None, x0:x1] + ny * self.ry[y0:y1, None] + nz)
            # a pixel the fill takes in at the face's border lies just off its plane's extent, where a face seen
            # edge-on would give any depth: no face is drawn nearer or farther than its corners
            z = np.clip(z, np.float32(zmin[f]), np.float32(zmax[f]))
            zb = buf.depth[y0:y1, x0:x1]
            upd = mask.view(bool) & (z < zb)
            np.copyto(zb, z, where=upd)
            np.copyto(buf.color[y0:y1, x0:x1], colors[f], where=upd[..., None])
            np.copyto(buf.labels[y0:y1, x0:x1], mesh.labels[f], where=upd, casting="unsafe")

    def draw_plane(self, buf: _Buffers, T_world_plane: np.ndarray, albedo, label: int) -> None:
        """An infinite plane (local z = 0) over the whole image, in one colour, nearest wins."""
        T = self.model.T_camera_world @ T_world_plane
        n, c = T[:3, 2], float(T[:3, 2] @ T[:3, 3])
        z = self._plane_depth(n, c, 0, 0, self.model.width, self.model.height)
        upd = z < buf.depth
        np.copyto(buf.depth, z, where=upd)
        buf.color[upd] = albedo
        buf.labels[upd] = label

    def draw_texture(self, buf: _Buffers, T_world_plane: np.ndarray, texture: np.ndarray, mm_per_texel: float,
                     label: int, tolerance_mm: float = 0.0) -> None:
        """A texture (BGR) lying on the local z = 0 plane of ``T_world_plane``, centred on its origin with
        row 0 toward local +y; drawn where nearer than the z-buffer plus ``tolerance_mm``."""
        rows, cols = texture.shape[:2]
        hx, hy = cols * mm_per_texel / 2, rows * mm_per_texel / 2
        T = self.model.T_camera_world @ T_world_plane
        corners = np.column_stack([_rectangle(hx, hy), np.zeros(4), np.ones(4)]) @ T.T
        poly = self._mask(corners[:, :3])
        if poly is None:
            return
        (x0, y0, x1, y1), mask = poly
        s = mm_per_texel
        A = np.array([[s, 0.0, s / 2 - hx], [0.0, -s, hy - s / 2], [0.0, 0.0, 1.0]])
        H = np.array([[1.0, 0.0, -x0], [0.0, 1.0, -y0], [0.0, 0.0, 1.0]]) @ self.K @ T[:3, [0, 1, 3]] @ A
        img = cv2.warpPerspective(texture, H, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR,
                                  borderMode=cv2.BORDER_REPLICATE)
        n, c = T[:3, 2], float(T[:3, 2] @ T[:3, 3])
        z = self._plane_depth(n, c, x0, y0, x1, y1)
        zb = buf.depth[y0:y1, x0:x1]
        upd = mask & (z < zb + tolerance_mm)
        np.copyto(zb, z, where=upd)
        np.copyto(buf.color[y0:y1, x0:x1], img, where=upd[..., None])
        buf.labels[y0:y1, x0:x1][upd] = label


# ---------------------------------------------------------------------------------------------- textures


def _paint_band(texture: np.ndarray, start: float, stop: float, bgr) -> None:
    """Paint the columns ``start`` … ``stop`` (texel boundaries, fractional) of a texture view (rows × columns × 3,
    in place) in ``bgr``: whole columns wholly, the column at either end in the share of it the band covers; what
    lies beyond the texture's edges is left out."""
    start, stop = max(start, 0.0), min(stop, float(texture.shape[1]))
    first, last = math.ceil(start), math.floor(stop)
    texture[:, first:last] = bgr
    for index, share in ((first - 1, first - start), (last, stop - last)):
        if share > 0 and 0 <= index < texture.shape[1]:
            blend = (1.0 - share) * texture[:, index].astype(np.float32) + share * np.asarray(bgr, np.float32)
            texture[:, index] = np.round(blend).astype(np.uint8)


def board_texture(board: BoardLayout, look: BoardLook) -> tuple[np.ndarray, np.ndarray]:
    """The top-down texture (BGR, ``BOARD_PX_PER_MM``, row 0 at the far edge) of a board's extent drawn in
    ``look``, and T_world_texture-centre.

    Draws the surface, the grid lines (``sim_board``; each across the whole board, a texel a line covers in part
    taking its colour in part) and the dark mount area around the arm's base.
    """
    s = 1.0 / BOARD_PX_PER_MM
    (x_min, x_max), (y_min, y_max) = board.extent_x, board.extent_y
    cols, rows = round((x_max - x_min) / s), round((y_max - y_min) / s)
    tex = np.empty((rows, cols, 3), np.uint8)
    tex[:] = look.board_bgr

    def col(x):
        """Index of the texel boundary at world x."""
        return round((x - x_min) / s)

    def row(y):
        """Index of the texel boundary at world y."""
        return round((y_max - y) / s)

    half = look.line_width_mm / 2
    for x in vertical_lines(board):
        _paint_band(tex, (x - half - x_min) / s, (x + half - x_min) / s, look.line_bgr)
    for y in horizontal_lines(board):
        _paint_band(tex.swapaxes(0, 1), (y_max - y - half) / s, (y_max - y + half) / s, look.line_bgr)
    tex[row(MOUNT_Y_MM[1]) : row(MOUNT_Y_MM[0]), col(MOUNT_X_MM[0]) : col(MOUNT_X_MM[1])] = look.mount_bgr
    tex = cv2.GaussianBlur(tex, (0, 0), 0.7)
    centre = ((x_min + x_max) / 2, (y_min + y_max) / 2, 0.0)
    return tex, transform(translation=centre)


def tag_texture(tag_id: int) -> tuple[np.ndarray, float]:
    """The printed tag with a one-cell white margin (BGR, ``TAG_CELL_TEXELS`` per cell) and cells per texel."""
    bitmap = np.pad(tag_bitmap(tag_id), 1, constant_values=255)
    tex = cv2.resize(bitmap, None, fx=TAG_CELL_TEXELS, fy=TAG_CELL_TEXELS, interpolation=cv2.INTER_NEAREST)
    tex = cv2.GaussianBlur(tex, (0, 0), 0.5 * TAG_CELL_TEXELS / 5)
    return cv2.cvtColor(tex, cv2.COLOR_GRAY2BGR), 1.0 / TAG_CELL_TEXELS


def tag_pose(tag) -> np.ndarray:
    """T_world_tag: centre of the tag's face, x right and y toward the tag's top when yaw = 0."""
    return transform(rot_z(tag.yaw), (tag.x, tag.y, tag.z))


# ---------------------------------------------------------------------------------------------- renderer


def _lighting(model: CameraModel, rng: np.random.Generator | None) -> np.ndarray:
    """Per-pixel BGR gain (H×W×3 float32): global gain, a gentle linear gradient, colour temperature, vignette."""
    H, W = model.height, model.width
    if rng is None:
        return np.ones((H, W, 3), np.float32)
    gain = rng.uniform(0.9, 1.08)
    gx, gy = rng.uniform(-0.08, 0.08, size=2)
    temp = rng.uniform(-1.0, 1.0)
    u = (np.arange(W, dtype=np.float32) / W - 0.5)[None, :]
    v = (np.arange(H, dtype=np.float32) / H - 0.5)[:, None]
    field_ = gain * (1.0 + gx * u + gy * v) * (1.0 - 0.12 * (u * u + v * v))
    channel = np.array([1.0 - 0.05 * temp, 1.0, 1.0 + 0.05 * temp], np.float32)
    return (field_[..., None] * channel).astype(np.float32)


def _depth_gain(model: CameraModel, scale: float, tilt_deg) -> np.ndarray:
    """Per-pixel factor (H×W float32) from true camera z to reported depth: scale and the depth cloud's tilt."""
    us, vs = np.meshgrid(np.arange(model.width, dtype=np.float32), np.arange(model.height, dtype=np.float32))
    xn, yn = (us - model.K[0, 2]) / model.K[0, 0], (vs - model.K[1, 2]) / model.K[1, 1]
    about_x, about_y = (math.tan(math.radians(float(a))) for a in tilt_deg)
    return (scale * (1.0 + about_x * yn - about_y * xn)).astype(np.float32)


@lru_cache(maxsize=4096)
def _look_mesh(obj, look: StationLook) -> Mesh:
    """``object_mesh(obj)`` with the faces of the object's own colour in the look's colour for that block, shaded
    by the look (parts of other colours, a prop's, are kept)."""
    mesh = object_mesh(obj)
    albedo = look.block_albedo(obj.color, obj.id)
    if albedo is None:
        return mesh
    ratio = mesh.colors / np.maximum(np.asarray(COLOR_BGR[obj.color], float), 1e-9)
    own = np.ptp(ratio, axis=1) < 1e-9
    colors = mesh.colors.copy()
    colors[own] = look.face_shade(mesh.normals[own, 2])[:, None] * albedo
    return replace(mesh, colors=colors)


def _fattened(z: np.ndarray, blur_px: float) -> np.ndarray:
    """Depth (float32 mm) with its edges blurred by a Gaussian of ``blur_px`` onto the far side only, as stereo
    depth fattens near surfaces: a top face keeps its depth up to its edge, the surface beyond rises toward it
    over the 10–90 % ramp (``station_look.RAMP_PER_BLUR`` × σ) and no farther (however high the jump)."""
    reach = max(1, math.ceil(RAMP_PER_BLUR * blur_px))
    nearest = cv2.erode(z, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * reach + 1, 2 * reach + 1)))
    return np.maximum(np.minimum(z, cv2.GaussianBlur(z, (0, 0), blur_px)), nearest)


class Renderer:
    """Renders a ``World`` and the arm for one ``CameraModel``; caches the static scene between frames.

    ``look`` (a ``StationLook``; None: ``StationLook.sample(seed)``, a real station's; ``StationLook.ideal()``
    for the simulator's clean rendering) sets the board, table,
    light, block colours and shading and the depth sensor's noise, holes, blur, tilt, bias and registration.
    ``noise`` switches colour noise, depth noise and dropouts; ``lighting`` the look's light, or where the look
    leaves it to the renderer, the seeded lighting variation (global gain, gradient, colour temperature,
    vignette); the look's tilt and bias add to ``depth_tilt_deg`` and ``depth_bias_mm``. Reported depth is
    ``z · depth_scale · (1 + tan ω_x · yₙ − tan ω_y · xₙ) + depth_bias_mm`` (mm, before noise and rounding), with
    ``depth_tilt_deg`` = (ω_x, ω_y): the depth cloud turned against the colour camera, as real RealSense
    cameras show it (1–3°). ``static_renders`` counts how often the static scene was drawn.
    """

    def __init__(self, model: CameraModel | None = None, *, noise: bool = True, lighting: bool = True,
                 depth_bias_mm: float = 0.0, depth_scale: float = 1.0, depth_tilt_deg=(0.0, 0.0), seed: int = 0,
                 look: StationLook | None = None):
        self.model = model or lab_camera()
        self.look = look = look or StationLook.sample(seed)
        self.noise, self.depth_scale = noise, float(depth_scale)
        self.depth_bias_mm = float(depth_bias_mm) + look.depth_bias_mm
        tilt = tuple(float(a) + b for a, b in zip(depth_tilt_deg, look.depth_tilt_deg, strict=True))
        self._depth_gain = _depth_gain(self.model, self.depth_scale, tilt)
        self.static_renders = 0
        self._raster = _Rasteriser(self.model)
        self._rng = np.random.default_rng(seed)
        if look.light_gradient is None:
            self._gain = _lighting(self.model, np.random.default_rng(seed) if lighting else None)
        else:
            self._gain = look_fields.light_field(self.model, look) if lighting else _lighting(self.model, None)
        self._face_texture = look_fields.face_texture(look, self.model)
        self._edge_keep = look_fields.edge_keep(look, self.model)
        self._registration = look_fields.registration_maps(self.model, look.registration_share) \
            if look.registration_share else None
        self._board_key = None
        self._board: _Buffers | None = None
        self._board_gain: np.ndarray | None = None
        self._static: _Buffers | None = None
        self._static_set: frozenset = frozenset()
        self._version = None
        self._objects: tuple = ()
        self._moving: tuple = ()
        self._maps = self._distortion_maps() if self.model.distorted else None
        if noise:
            H, W = self.model.height, self.model.width
            pool = self._rng.normal(size=(H + NOISE_MARGIN, W + NOISE_MARGIN, 3)) * look.color_noise
            self._color_noise = (np.clip(pool, 0, 255).astype(np.uint8), np.clip(-pool, 0, 255).astype(np.uint8))
            self._depth_noise = self._rng.normal(size=(H + NOISE_MARGIN, W + NOISE_MARGIN)).astype(np.float32)
            if look.depth_noise_px > 0:
                blurred = cv2.GaussianBlur(self._depth_noise, (0, 0), look.depth_noise_px)
                self._depth_noise = blurred / np.float32(blurred.std())

    def _object_mesh(self, obj) -> Mesh:
        return _look_mesh(obj, self.look) if self.look.block_colors else object_mesh(obj)

    def _board_look(self) -> BoardLook:
        """The simulator's board look with the station look's colours and line width where it gives them."""
        look = self.look
        changes = {"board_bgr": look.board_bgr, "line_bgr": look.line_bgr, "line_width_mm": look.line_width_mm}
        changes = {k: tuple(int(round(c)) for c in v) if isinstance(v, tuple) else v
                   for k, v in changes.items() if v is not None}
        return BoardLook(**changes)

    def _static_gain(self, labels: np.ndarray) -> np.ndarray | None:
        """The look's texture over a static scene (H×W float32; None: none): the board's mottle and the table's
        grain where they still show, the blocks' shading and highlights on the objects."""
        if self._board_gain is None and self._face_texture is None:
            return None
        gain = np.ones(labels.shape, np.float32) if self._board_gain is None else self._board_gain.copy()
        if self._face_texture is not None:
            np.copyto(gain, self._face_texture, where=labels >= LABEL_OBJECT)
        return gain

    def _distortion_maps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For every distorted output pixel, the ideal-image pixel it shows, as fixed-point ``cv2.remap`` maps:
        (integer part, fraction) for bilinear sampling and the nearest pixel."""
        H, W = self.model.height, self.model.width
        grid = np.stack(np.meshgrid(np.arange(W), np.arange(H)), axis=-1).reshape(-1, 1, 2).astype(np.float64)
        ideal = cv2.undistortPoints(grid, self.model.K, np.asarray(self.model.distortion, float), P=self.model.K)
        ideal = ideal.reshape(H, W, 2).astype(np.float32)
        whole, fraction = cv2.convertMaps(ideal, None, cv2.CV_16SC2)
        nearest, _ = cv2.convertMaps(ideal, None, cv2.CV_16SC2, nninterpolation=True)
        return whole, fraction, nearest

    def _board_layer(self, world) -> _Buffers:
        key = world.board
        if self._board is None or key != self._board_key:
            buf = _Buffers(self.model.height, self.model.width)
            look, board = self.look, world.board
            grain = look_fields.table_grain(look, self.model, board, self._gain)
            table_bgr = look_fields.table_bgr(look, self.model, board, self._gain, grain)
            self._raster.draw_plane(buf, transform(translation=(0.0, 0.0, look.table_z_mm)), table_bgr, LABEL_TABLE)
            tex, T_board = board_texture(board, self._board_look())
            self._raster.draw_texture(buf, T_board, tex, 1.0 / BOARD_PX_PER_MM, LABEL_BOARD)
            self._board_gain = look_fields.surface_gain(look, self.model, board, buf.labels == LABEL_BOARD,
                                                        buf.labels == LABEL_TABLE, grain)
            self._board, self._board_key = buf, key
        return self._board

    def static_scene(self, world) -> tuple[_Buffers, tuple, tuple]:
        """The cached static buffers (table, board, resting objects, tags; lit), every object, and the objects
        that moved since the cache was made (drawn per frame).

        When ``world.version`` changes, objects that kept their pose stay in the cache and the movers are drawn
        per frame (a carried block costs no re-render); once the world has stood still for one frame, the movers
        are folded back into the cache.
        """
        version = world.version
        if self._static is None or version != self._version:
            objects = world.objects
            current = set(objects)
            if self._static is None or not self._static_set <= current:
                self._render_static(world, current & self._static_set if self._static is not None else current)
            self._objects, self._version = objects, version
            self._moving = tuple(o for o in objects if o not in self._static_set)
        elif self._moving:
            self._render_static(world, set(self._objects))
            self._moving = ()
        return self._static, self._objects, self._moving

    def _render_static(self, world, objects: set) -> None:
        buf = self._board_layer(world).copy()
        self._raster.draw_mesh(buf, Mesh.join(self._object_mesh(obj) for obj in objects))
        for tag in world.tags:
            tex, cells_per_texel = tag_texture(tag.id)
            mm_per_texel = tag.size_mm / detection_cells() * cells_per_texel
            self._raster.draw_texture(buf, tag_pose(tag), tex, mm_per_texel, LABEL_TAG + tag.id, 0.5)
        lit = cv2.multiply(buf.color, self._gain, dtype=cv2.CV_32F)
        texture = self._static_gain(buf.labels)
        if texture is not None:
            lit *= texture[..., None]
        buf.color = np.clip(lit, 0, 255).astype(np.uint8)
        self._static, self._static_set = buf, frozenset(objects)
        self.static_renders += 1

    def render(self, world, joints, gripper_mm: float) -> RenderResult:
        """A frame of ``world`` with the arm at ``joints`` (5, rad) and ``gripper_mm`` between the fingers."""
        static, objects, moving = self.static_scene(world)
        buf = static.copy()
        mesh = Mesh.join([*(self._object_mesh(obj) for obj in moving), arm_mesh(joints, gripper_mm, world.geometry)])
        self._raster.draw_mesh(buf, mesh, self._gain)
        if moving and self._face_texture is not None:
            drawn = (buf.labels >= LABEL_OBJECT) & (buf.labels != static.labels)
            look_fields.shade(buf.color, self._face_texture, drawn)
        if self._maps is not None:
            whole, fraction, nearest = self._maps
            buf.color = cv2.remap(buf.color, whole, fraction, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
            buf.depth = cv2.remap(buf.depth, nearest, None, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
            buf.labels = cv2.remap(buf.labels, nearest, None, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
        if self._registration is not None:
            buf.depth = cv2.remap(buf.depth, *self._registration, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
        color = self._add_color_noise(buf.color) if self.noise else buf.color
        return RenderResult(color, self._sense_depth(buf.depth), buf.labels, self.model.K.copy(),
                            np.asarray(self.model.distortion, float).copy(), self.model.T_world_camera.copy(),
                            objects, np.asarray(joints, float).copy(), float(gripper_mm))

    def _noise_window(self) -> tuple[slice, slice]:
        """A random image-sized window into the noise pools."""
        dy, dx = self._rng.integers(0, NOISE_MARGIN, size=2).tolist()
        return slice(dy, dy + self.model.height), slice(dx, dx + self.model.width)

    def _add_color_noise(self, color: np.ndarray) -> np.ndarray:
        plus, minus = self._color_noise
        window = self._noise_window()
        return cv2.subtract(cv2.add(color, plus[window]), minus[window])

    def _sense_depth(self, z: np.ndarray) -> np.ndarray:
        """Camera z (float32 mm, inf = nothing) → RealSense-like uint16 mm with blur, bias, scale, noise and
        holes."""
        look = self.look
        finite = np.isfinite(z)
        z = np.where(finite, z, 0.0).astype(np.float32)
        holes = ~finite
        if look.edge_hole_px > 0:
            band = cv2.morphologyEx(z, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > DEPTH_EDGE_MM
            holes |= band if self._edge_keep is None else band & self._edge_keep
        if look.depth_edge_blur_px > 0:
            z = _fattened(z, look.depth_edge_blur_px)
        d = cv2.multiply(z, self._depth_gain) + np.float32(self.depth_bias_mm)
        if self.noise:
            sigma = cv2.multiply(z, z, scale=look.depth_noise_at_1m_mm * 1e-6)
            d = cv2.add(d, cv2.multiply(sigma, self._depth_noise[self._noise_window()]))
        d += 0.5
        np.clip(d, 0, 65535, out=d)
        depth = d.astype(np.uint16)
        depth[holes] = 0
        if self.noise:
            n = int(look.dropout_fraction * depth.size)
            depth.reshape(-1)[self._rng.integers(0, depth.size, size=n)] = 0
        return depth
