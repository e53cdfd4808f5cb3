"""Geometry of the 3-D scene: equivalent boxes, shaded faces, arm skeletons at a state.

All positions in m; poses are 4×4 homogeneous matrices. A *solid* is a box fixed in a body
(base or payload): its centre and axes in the body frame, and its side lengths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.colors import to_rgba

import coopdyn as cd

# box corners in units of the half sides, and the 6 faces as outward-wound corner indices
_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
_FACES = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4],
                   [1, 5, 7, 3]])
_LIGHT = np.array([0.35, -0.55, 0.76]) / np.linalg.norm([0.35, -0.55, 0.76])  # world frame


@dataclass(frozen=True)
class Solid:
    """A box in a body frame: centre (3,) m and axes R (3, 3) in that frame, sides (3,) m."""

    centre: np.ndarray
    axes: np.ndarray
    sides: np.ndarray

    def corners(self, pose: np.ndarray) -> np.ndarray:
        """(8, 3) world corners when the body is at ``pose`` (4, 4)."""
        local = self.centre + (_CORNERS * (0.5 * self.sides)) @ self.axes.T
        return local @ pose[:3, :3].T + pose[:3, 3]

    def faces(self, pose: np.ndarray) -> np.ndarray:
        """(6, 4, 3) world vertices of the six faces, wound outward."""
        return self.corners(pose)[_FACES]


def principal_axes(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (3,) and axes (3, 3, columns) of a symmetric inertia (kg·m²).

    The axes are ordered and signed to lie nearest the body axes x, y, z, right-handed, so
    a diagonal inertia gives the identity.
    """
    moments, vectors = np.linalg.eigh(np.asarray(inertia, float))
    order = np.argmax(np.abs(vectors), axis=1)          # body axis i ↔ eigenvector order[i]
    if sorted(order) != [0, 1, 2]:
        order = np.arange(3)
    moments, vectors = moments[order], vectors[:, order]
    vectors = vectors * np.where(np.diag(vectors) < 0.0, -1.0, 1.0)
    if np.linalg.det(vectors) < 0.0:
        vectors[:, 2] = -vectors[:, 2]
    return moments, vectors


def equivalent_box(mass: float, inertia, centre, *, min_side: float, max_side: float) -> Solid:
    """The uniform box with the mass and principal moments of a body.

    ``a_i² = 6 (I_j + I_k − I_i) / m`` along each principal axis; sides are clipped to
    ``[min_side, max_side]`` (m) so that a near-degenerate inertia still draws sensibly.
    inertia : (3, 3) about the COM, body axes, kg·m². centre : (3,) the COM, body frame, m.
    """
    moments, axes = principal_axes(inertia)
    squares = 6.0 / mass * (moments.sum() - 2.0 * moments)
    sides = np.clip(np.sqrt(np.maximum(squares, 0.0)), min_side, max_side)
    return Solid(np.asarray(centre, float), axes, sides)


def arm_reach(system, state) -> float:
    """Longest arm polyline (mount → joints → EE) at ``state``, m; at least 0.1 m."""
    return max([0.1] + [float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
                        for p in skeleton(system, state).arms])


def base_solid(system, reach: float) -> Solid:
    """The base as its equivalent box, or a flat plate under the arm mounts if it is fixed."""
    base = system.description.base
    if not system.fixed_base:
        return equivalent_box(base.mass, base.inertia.matrix, base.com,
                              min_side=0.1 * reach, max_side=3.0 * reach)
    mounts = np.array([arm.mount.xyz for arm in system.description.arms], float)
    lo, hi = mounts.min(axis=0) - 0.25 * reach, mounts.max(axis=0) + 0.25 * reach
    thickness = 0.03 * reach
    centre = np.append(0.5 * (lo[:2] + hi[:2]), mounts[:, 2].min() - thickness / 2)
    return Solid(centre, np.eye(3), np.array([hi[0] - lo[0], hi[1] - lo[1], thickness]))


def payload_solid(system, reach: float) -> Solid | None:
    """The payload as its equivalent box about its COM (the payload-frame origin); None without."""
    payload = system.description.payload
    if payload is None:
        return None
    return equivalent_box(payload.mass, payload.inertia.matrix, np.zeros(3),
                          min_side=0.04 * reach, max_side=1.5 * reach)


def shade(faces: np.ndarray, colour, alpha: float = 1.0) -> np.ndarray:
    """(6, 4) RGBA face colours lit by a fixed world-frame light: brighter facing it."""
    normals = np.cross(faces[:, 1] - faces[:, 0], faces[:, 2] - faces[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    light = 0.55 + 0.45 * np.clip(normals @ _LIGHT, 0.0, 1.0)
    rgba = np.tile(to_rgba(colour, alpha), (len(faces), 1))
    rgba[:, :3] *= light[:, None]
    return rgba


@dataclass(frozen=True)
class Skeleton:
    """Where everything is at one state (world frame, m).

    arms : per arm an (k, 3) polyline: mount point, link-frame origins, EE origin.
    joints : (n, 3) link-frame origins. ee : (m, 3). base_pose, payload_pose : (4, 4)
    (payload_pose None without a payload).
    """

    arms: list
    joints: np.ndarray
    ee: np.ndarray
    base_pose: np.ndarray
    payload_pose: np.ndarray | None


def skeleton(system, state) -> Skeleton:
    """Arm polylines and body poses at ``state``, from :func:`coopdyn.forward_kinematics`."""
    kin = cd.forward_kinematics(system, state)
    joints = kin.link_poses[:, :3, 3]
    ee = kin.ee_poses[:, :3, 3]
    arms = []
    for j, arm in enumerate(system.description.arms):
        mount = (kin.base_pose @ arm.mount.matrix)[:3, 3]
        arms.append(np.vstack([mount, joints[system.joint_slice(j)], ee[j]]))
    return Skeleton(arms, joints, ee, kin.base_pose, kin.payload_pose)


# -- drawing order ------------------------------------------------------------------------
@dataclass(frozen=True)
class FrontFaces:
    """The camera-facing faces of one convex box: corners (8, 3), face planes (outward unit
    normals (f, 3) and centres (f, 3)), the artists that draw those faces, and ``tol`` (m):
    how far inside a face plane a point still counts as on the face (a mount or a grasp
    sits on the surface of a box that only approximates the body)."""

    corners: np.ndarray
    normals: np.ndarray
    centres: np.ndarray
    artists: list
    tol: float


def front_faces(faces: np.ndarray, eye: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mask (6,), unit normals and centres of the faces (6, 4, 3) that face ``eye``."""
    normals = np.cross(faces[:, 1] - faces[:, 0], faces[:, 2] - faces[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals @ eye > 0.0, normals, faces.mean(axis=1)


def in_front(points: np.ndarray, box: FrontFaces) -> bool:
    """True when ``points`` (k, 3) cannot be hidden by ``box``: all lie on the outer side of
    one of its front-face planes (for a convex box, a ray from there toward the camera
    never enters it)."""
    d = np.einsum("kfi,fi->kf", points[:, None, :] - box.centres[None], box.normals)
    return bool(np.any(np.all(d >= -box.tol, axis=0)))


def paint_order(boxes: list[FrontFaces], items: list, eye: np.ndarray) -> list:
    """Artists in painter's order (far to near) for convex boxes and thin items.

    items : ``[(points (k, 3), artist, rank), ...]`` paths, segments and markers. The boxes
    are ordered by the plane test (one box cannot hide another that is in front of all
    its points' planes); each item goes after every box that cannot hide it and before the
    others. Within a layer items go by ``rank`` (markers above the segments they join),
    then far to near. ``eye`` (3,) points toward the camera.
    """
    if len(boxes) == 2 and not in_front(boxes[1].corners, boxes[0]) \
            and in_front(boxes[0].corners, boxes[1]):
        boxes = boxes[::-1]
    layers: list[list] = [[] for _ in range(len(boxes) + 1)]
    for points, artist, rank in items:
        ahead = [in_front(points, box) for box in boxes]
        layer = len(boxes)
        for b, ok in enumerate(ahead):
            if not ok:
                layer = b
                break
        if any(ahead[layer:]):                       # inconsistent: follow the nearest box
            nearest = int(np.argmin([np.linalg.norm(points.mean(0) - box.corners.mean(0))
                                     for box in boxes]))
            layer = nearest + 1 if ahead[nearest] else nearest
        layers[layer].append((rank, float(points.mean(axis=0) @ eye), artist))
    order = []
    for b, layer in enumerate(layers):
        order += [a for *_, a in sorted(layer, key=lambda item: item[:2])]
        if b < len(boxes):
            order += boxes[b].artists
    return order
