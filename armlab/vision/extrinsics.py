"""Camera extrinsics from AprilTags: PnP on tag centres and corners, or a rigid fit on depth (mm, rad).

Both return ``T_camera_world`` (the lab's extrinsic matrix E) with the errors a user needs to compare them:
the RMS reprojection error of the tag points (px) and the RMS distance between where each tag centre is known
to be and where the estimate puts it (mm, the "world-point error").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from armlab.board import BoardLayout
from armlab.errors import CalibrationError
from armlab.kinematics.transforms import invert, rot_x, transform
from armlab.vision.camera_model import back_project, project_world, sample_depth, world_rays

MIN_TAGS = 3
OUTLIER_PX = 2.0


@dataclass(frozen=True)
class ExtrinsicEstimate:
    """A camera pose estimate: ``T_camera_world``, how it was found, which tags it used and its errors."""

    T_camera_world: np.ndarray
    method: str
    tags_used: tuple[int, ...]
    tags_rejected: tuple[int, ...]
    reprojection_error_px: float
    world_error_mm: float


def _known_detections(detections, board: BoardLayout) -> list:
    known = [d for d in detections if board.tag(d.id) is not None]
    if len(known) < MIN_TAGS:
        seen = sorted(d.id for d in known)
        missing = sorted(set(board.tag_ids) - set(seen))
        raise CalibrationError(
            f"calibration needs at least {MIN_TAGS} of the board's AprilTags {list(board.tag_ids)}; "
            f"seen {seen or 'none'}, missing {missing}. Make sure the tags are visible (move the arm out of the "
            "way, check the lighting) and try again; the previous calibration stays in force"
        )
    return known


def _to_matrix(rvec, tvec) -> np.ndarray:
    R, _ = cv2.Rodrigues(rvec)
    return transform(R, np.asarray(tvec, dtype=float).ravel())


def _pnp(world: np.ndarray, image: np.ndarray, K, distortion, guess=None) -> np.ndarray:
    dist = np.zeros(5) if distortion is None else np.asarray(distortion, dtype=np.float64)
    if guess is None:
        ok, rvec, tvec = cv2.solvePnP(world, image, K, dist, flags=cv2.SOLVEPNP_SQPNP)
    else:
        rvec, _ = cv2.Rodrigues(guess[:3, :3])
        ok, rvec, tvec = cv2.solvePnP(world, image, K, dist, rvec, guess[:3, 3].copy(), True, cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise CalibrationError("PnP found no camera pose for the detected tags; check the camera intrinsics")
    rvec, tvec = cv2.solvePnPRefineLM(world, image, K, dist, rvec, tvec)
    return _to_matrix(rvec, tvec)


def _reprojection(T_camera_world, world, image, K, distortion) -> np.ndarray:
    return np.linalg.norm(project_world(world, T_camera_world, K, distortion) - image, axis=1)


def _centre_on_tag_plane(pixel, tag, T_camera_world, K, distortion) -> np.ndarray:
    """Where the ray through ``pixel`` meets the horizontal plane of ``tag`` (world mm)."""
    ray = world_rays([pixel], T_camera_world, K, distortion)
    return ray.at_depth(ray.depth_on_plane(tag.z))[0]


def _best_corner_turns(det, tag, T_camera_world, K, distortion) -> int:
    """The quarter turns of ``tag``'s corner assignment that best match the detection."""
    errors = []
    for turns in range(4):
        corners = tag.corners(turns)
        errors.append(_reprojection(T_camera_world, corners, det.corners, K, distortion).mean())
    return int(np.argmin(errors))


def solve_pnp(detections, board: BoardLayout, K: np.ndarray, distortion) -> ExtrinsicEstimate:
    """``T_camera_world`` by PnP on every visible known tag's centre and four corners, rejecting outliers.

    A first pose from the centres alone fixes how each tag's corners are turned on the board; then all points
    are used, and a tag whose mean reprojection error exceeds max(2 px, 3 × the median) is dropped and the pose
    solved again (at least three tags always remain).
    """
    known = _known_detections(detections, board)
    centres_w = np.array([board.tag(d.id).center for d in known])
    centres_i = np.array([d.center for d in known])
    T = _pnp(centres_w, centres_i, K, distortion) if len(known) >= 4 else None
    if T is None:
        pts_w = np.vstack([board.tag(d.id).corners() for d in known])
        T = _pnp(pts_w, np.vstack([d.corners for d in known]), K, distortion)

    def points_for(dets, pose):
        world, image, owner = [], [], []
        for d in dets:
            tag = board.tag(d.id)
            world += [tag.center, *tag.corners(_best_corner_turns(d, tag, pose, K, distortion))]
            image += [d.center, *d.corners]
            owner += [d.id] * 5
        return np.array(world), np.array(image), np.array(owner)

    used, rejected = list(known), []
    while True:
        world, image, owner = points_for(used, T)
        T = _pnp(world, image, K, distortion, guess=T)
        errors = _reprojection(T, world, image, K, distortion)
        per_tag = {d.id: float(errors[owner == d.id].mean()) for d in used}
        worst = max(per_tag, key=per_tag.get)
        limit = max(OUTLIER_PX, 3.0 * float(np.median(list(per_tag.values()))))
        if per_tag[worst] <= limit or len(used) <= MIN_TAGS:
            break
        rejected.append(worst)
        used = [d for d in used if d.id != worst]

    world_errors = [
        np.linalg.norm(_centre_on_tag_plane(d.center, board.tag(d.id), T, K, distortion) - board.tag(d.id).center)
        for d in used
    ]
    return ExtrinsicEstimate(
        T_camera_world=T,
        method="pnp",
        tags_used=tuple(sorted(d.id for d in used)),
        tags_rejected=tuple(sorted(rejected)),
        reprojection_error_px=float(np.sqrt(np.mean(errors**2))),
        world_error_mm=float(np.sqrt(np.mean(np.square(world_errors)))),
    )


def kabsch(points_a: np.ndarray, points_b: np.ndarray) -> np.ndarray:
    """The rigid ``T_a_b`` (4×4) minimising Σ‖a − T·b‖² over corresponding points (N×3, N ≥ 3)."""
    ca, cb = points_a.mean(axis=0), points_b.mean(axis=0)
    H = (points_b - cb).T @ (points_a - ca)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return transform(R, ca - R @ cb)


def solve_rigid(detections, depth_mm: np.ndarray, board: BoardLayout, K: np.ndarray, distortion) -> ExtrinsicEstimate:
    """``T_camera_world`` by an SVD rigid fit between known tag points and their depth back-projections.

    Uses every visible known tag: its centre and four corners, each lifted to the camera frame with the median
    depth around it. Depth errors go straight into this estimate, which is why PnP is the default.
    """
    known = _known_detections(detections, board)
    world, pixels = [], []
    for d in known:
        tag = board.tag(d.id)
        world += [tag.center, *tag.corners()]
        pixels += [d.center, *d.corners]
    pixels = np.array(pixels)
    depths = np.array([sample_depth(depth_mm, p) for p in pixels])
    valid = depths > 0
    if valid.sum() < 3 * MIN_TAGS:
        raise CalibrationError(
            "the depth image has no data at the AprilTags; check the depth stream (is the emitter on?) and try again"
        )
    world = np.array(world)[valid]
    cam = back_project(pixels[valid], depths[valid], K, distortion)
    T_wc = kabsch(world, cam)
    # The corner assignment may be turned; refit with the turn that matches best.
    T_cw = invert(T_wc)
    world, pixels = [], []
    for d in known:
        tag = board.tag(d.id)
        world += [tag.center, *tag.corners(_best_corner_turns(d, tag, T_cw, K, distortion))]
        pixels += [d.center, *d.corners]
    world = np.array(world)[valid]
    T_wc = kabsch(world, cam)
    T_cw = invert(T_wc)
    residual = np.linalg.norm((T_wc[:3, :3] @ cam.T).T + T_wc[:3, 3] - world, axis=1)
    reproj = _reprojection(T_cw, world, np.array(pixels)[valid], K, distortion)
    return ExtrinsicEstimate(
        T_camera_world=T_cw,
        method="rigid",
        tags_used=tuple(sorted(d.id for d in known)),
        tags_rejected=(),
        reprojection_error_px=float(np.sqrt(np.mean(reproj**2))),
        world_error_mm=float(np.sqrt(np.mean(residual**2))),
    )


def straight_down_extrinsic(camera_xyz_mm, tilt_error_rad: float = 0.0) -> np.ndarray:
    """The hand-measured extrinsic of checkpoint 1: camera at a measured point looking straight down.

    World→camera rotation diag(1, −1, −1) (camera x along world x, image down along world −y), optionally
    tipped by ``tilt_error_rad`` about the camera x axis to model an error in the measurement.
    """
    R_wc = np.diag([1.0, -1.0, -1.0]) @ rot_x(tilt_error_rad)
    return invert(transform(R_wc, camera_xyz_mm))


def rotation_error_deg(T_a: np.ndarray, T_b: np.ndarray) -> float:
    """Angle (deg) of the rotation between two poses."""
    R = T_a[:3, :3].T @ T_b[:3, :3]
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))))


def refine_with_points(estimate: ExtrinsicEstimate, detections, board: BoardLayout, world: np.ndarray,
                       image: np.ndarray, K: np.ndarray, distortion) -> ExtrinsicEstimate:
    """Refine a PnP pose with extra known points (e.g. grid corners, N×3 world mm ↔ N×2 px) besides the tags.

    Points that reproject worse than 1 px after a first refinement are dropped and the pose solved again.
    The reported errors stay those of the tag points, so estimates remain comparable.
    """
    used = [d for d in detections if d.id in estimate.tags_used]
    tag_world, tag_image = [], []
    for d in used:
        tag = board.tag(d.id)
        tag_world += [tag.center, *tag.corners(_best_corner_turns(d, tag, estimate.T_camera_world, K, distortion))]
        tag_image += [d.center, *d.corners]
    tag_world, tag_image = np.array(tag_world), np.array(tag_image)
    T = estimate.T_camera_world
    extra_w, extra_i = np.asarray(world, float), np.asarray(image, float)
    for _ in range(2):
        T = _pnp(np.vstack([tag_world, extra_w]), np.vstack([tag_image, extra_i]), K, distortion, guess=T)
        good = _reprojection(T, extra_w, extra_i, K, distortion) < 1.0
        extra_w, extra_i = extra_w[good], extra_i[good]
    errors = _reprojection(T, tag_world, tag_image, K, distortion)
    world_errors = [
        np.linalg.norm(_centre_on_tag_plane(d.center, board.tag(d.id), T, K, distortion) - board.tag(d.id).center)
        for d in used
    ]
    return ExtrinsicEstimate(
        T_camera_world=T,
        method=estimate.method + "+grid",
        tags_used=estimate.tags_used,
        tags_rejected=estimate.tags_rejected,
        reprojection_error_px=float(np.sqrt(np.mean(errors**2))),
        world_error_mm=float(np.sqrt(np.mean(np.square(world_errors)))),
    )
