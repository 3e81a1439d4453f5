"""Pinhole cameras with Brown–Conrady distortion, and ordered rigs of them."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace

import numpy as np

from gaitscope.data.validate import frozen_array, names_tuple, set_frozen
from gaitscope.errors import InvalidInput

__all__ = ["Camera", "CameraRig", "PoseSequence", "rodrigues_to_matrix", "matrix_to_rodrigues"]


def rodrigues_to_matrix(rvec: np.ndarray) -> np.ndarray:
    """Rotation matrix ``(3, 3)`` of a Rodrigues (axis × angle) vector ``(3,)``."""
    import cv2

    R, _ = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64).reshape(3, 1))
    return R


def matrix_to_rodrigues(R: np.ndarray) -> np.ndarray:
    """Rodrigues vector ``(3,)`` of a rotation matrix ``(3, 3)``.

    Uses ``θ = atan2(‖v‖, (tr R − 1) / 2)`` with ``v`` the axial vector of the
    antisymmetric part of ``R``, which is accurate to machine precision for small
    angles (where OpenCV's ``Rodrigues`` loses digits); near θ = π, where ``v``
    vanishes, it defers to OpenCV.
    """
    R = np.asarray(R, dtype=np.float64)
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = float(np.linalg.norm(v))
    c = (np.trace(R) - 1.0) / 2.0
    if c > -0.99:
        return v * (np.arctan2(s, c) / s) if s > 0 else np.zeros(3)
    import cv2

    rvec, _ = cv2.Rodrigues(R)
    return rvec.reshape(3)


@dataclass(frozen=True, eq=False)
class PoseSequence:
    """Per-frame world → camera poses ``R (F, 3, 3)`` and ``t (F, 3)`` (NaN where
    unknown), and what derives from them; a camera path of the twin and a localized
    trajectory add their own fields."""

    R: np.ndarray
    t: np.ndarray

    @property
    def R_cw(self) -> np.ndarray:
        """Rotations camera → world ``(frames, 3, 3)`` (the transposes of ``R``)."""
        return np.swapaxes(self.R, 1, 2)

    @property
    def centers_m(self) -> np.ndarray:
        """Optical centres in the world ``(frames, 3)``: ``−Rᵀ t``."""
        return -np.einsum("fji,fj->fi", self.R, self.t)


@dataclass(frozen=True, eq=False)
class Camera:
    """A calibrated camera: intrinsics, lens distortion and pose.

    The model is OpenCV's (and Bouguet's, seed 002 §4.3): a world point ``X`` maps
    to camera coordinates ``x_c = R X + t``; normalised ``(x, y) = x_c[:2] / x_c[2]``;
    with ``r² = x² + y²`` and ``dist = (k1, k2, p1, p2, k3)``::

        x_d = x (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2 x²)
        y_d = y (1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2 y²) + 2 p2 x y
        (u, v, 1) = K (x_d, y_d, 1)

    ``K[0, 1] = fx * alpha_c`` holds the skew.  Pixel ``(0, 0)`` is the centre of the
    top-left pixel.

    Parameters
    ----------
    name
        Camera name, unique within a rig.
    size
        Image ``(width, height)`` in pixels.
    K
        Intrinsic matrix ``(3, 3)``, upper triangular, ``K[2, 2] = 1``, ``fx, fy > 0``.
    dist
        ``(k1, k2, p1, p2, k3)``; 4 values are accepted (``k3 = 0``).
    R
        Rotation world → camera ``(3, 3)``, proper (det +1).
    t
        Translation world → camera ``(3,)``, metres.
    """

    name: str
    size: tuple[int, int]
    K: np.ndarray
    dist: np.ndarray
    R: np.ndarray
    t: np.ndarray

    def __post_init__(self) -> None:
        owner = f"Camera {self.name!r}"
        if not isinstance(self.name, str) or not self.name:
            raise InvalidInput("must be a non-empty string", source="Camera", field="name")
        try:
            w, h = (int(v) for v in self.size)
            ok = w > 0 and h > 0 and np.allclose(self.size, (w, h))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise InvalidInput(f"expected (width, height) in whole pixels > 0, got {self.size!r}",
                               source=owner, field="size")
        K = frozen_array(self.K, owner, "K", ndim=2, last=(3, 3))
        if not np.isfinite(K).all() or K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0 \
                or K[2, 2] != 1 or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise InvalidInput("must be upper triangular with fx, fy > 0 and K[2,2] = 1, "
                               f"got {K.tolist()}", source=owner, field="K")
        dist = np.asarray(self.dist, dtype=float).reshape(-1)
        if dist.shape[0] == 4:
            dist = np.append(dist, 0.0)
        dist = frozen_array(dist, owner, "dist", ndim=1, last=(5,))
        if not np.isfinite(dist).all():
            raise InvalidInput("must be finite", source=owner, field="dist")
        R = frozen_array(self.R, owner, "R", ndim=2, last=(3, 3))
        if not np.isfinite(R).all() or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) \
                or np.linalg.det(R) < 0:
            raise InvalidInput("must be a proper rotation matrix (R Rᵀ = I, det = +1)",
                               source=owner, field="R")
        t = frozen_array(np.asarray(self.t, dtype=float).reshape(-1), owner, "t", ndim=1, last=(3,))
        if not np.isfinite(t).all():
            raise InvalidInput("must be finite", source=owner, field="t")
        set_frozen(self, "size", (w, h))
        for name, value in (("K", K), ("dist", dist), ("R", R), ("t", t)):
            set_frozen(self, name, value)

    @classmethod
    def from_rvec(cls, name: str, size: tuple[int, int], K: np.ndarray, dist: np.ndarray,
                  rvec: np.ndarray, t: np.ndarray) -> Camera:
        """Build from a Rodrigues rotation vector ``rvec (3,)`` instead of ``R``."""
        rvec = np.asarray(rvec, dtype=float).reshape(-1)
        if rvec.shape != (3,) or not np.isfinite(rvec).all():
            raise InvalidInput(f"expected 3 finite numbers, got {rvec.tolist()}",
                               source=f"Camera {name!r}", field="rotation")
        return cls(name, size, K, dist, rodrigues_to_matrix(rvec), t)

    def __repr__(self) -> str:
        return (f"Camera({self.name!r}, {self.size[0]}×{self.size[1]}, "
                f"f=({self.K[0, 0]:.1f}, {self.K[1, 1]:.1f}), "
                f"centre={self.center.round(3).tolist()})")

    # -- derived -------------------------------------------------------------------
    @property
    def rvec(self) -> np.ndarray:
        """Rodrigues vector of ``R``, shape ``(3,)``."""
        return matrix_to_rodrigues(self.R)

    @property
    def P(self) -> np.ndarray:
        """Projection matrix ``K [R | t]``, shape ``(3, 4)`` (ignores distortion)."""
        return self.K @ np.hstack([self.R, self.t[:, None]])

    @property
    def center(self) -> np.ndarray:
        """Optical centre in world coordinates, ``-Rᵀ t``, shape ``(3,)``."""
        return -self.R.T @ self.t

    def with_pose(self, R: np.ndarray, t: np.ndarray) -> Camera:
        return replace(self, R=R, t=t)

    # -- maths ---------------------------------------------------------------------
    def to_camera(self, points: np.ndarray) -> np.ndarray:
        """World points ``(..., 3)`` → camera coordinates ``(..., 3)``."""
        return np.asarray(points, dtype=float) @ self.R.T + self.t

    def distort(self, xy: np.ndarray) -> np.ndarray:
        """Apply the lens model to normalised coordinates ``(..., 2)``."""
        k1, k2, p1, p2, k3 = self.dist
        x, y = xy[..., 0], xy[..., 1]
        r2 = x * x + y * y
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return np.stack([xd, yd], axis=-1)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project world points ``(..., 3)`` (metres) to pixels ``(..., 2)``.

        Points at or behind the camera plane (``z_c ≤ 0``) and NaN points give NaN.
        """
        pc = self.to_camera(points)
        z = pc[..., 2:3]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = np.where(z > 0, pc[..., :2] / z, np.nan)
        xd = self.distort(xy)
        K = self.K
        u = K[0, 0] * xd[..., 0] + K[0, 1] * xd[..., 1] + K[0, 2]
        v = K[1, 1] * xd[..., 1] + K[1, 2]
        return np.stack([u, v], axis=-1)

    def undistort_points(self, uv: np.ndarray, *, normalised: bool = True) -> np.ndarray:
        """Remove lens distortion from pixel points ``(..., 2)``.

        Returns normalised image coordinates ``(..., 2)`` (``normalised=True``) or ideal
        pixel coordinates ``K (x, y, 1)`` otherwise.  NaN in, NaN out.  Uses OpenCV's
        iterative inversion of the lens model (skew handled here: OpenCV ignores it).
        """
        import cv2

        uv = np.asarray(uv, dtype=float)
        flat = uv.reshape(-1, 2)
        out = np.full_like(flat, np.nan)
        ok = np.isfinite(flat).all(axis=1)
        if ok.any():
            # OpenCV ignores the skew K[0, 1]; remove K ourselves, let OpenCV invert the lens.
            K = self.K
            yd = (flat[ok, 1] - K[1, 2]) / K[1, 1]
            xd = (flat[ok, 0] - K[0, 2] - K[0, 1] * yd) / K[0, 0]
            criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-14)
            und = cv2.undistortPoints(np.stack([xd, yd], -1).reshape(-1, 1, 2), np.eye(3),
                                      self.dist, None, None, None, criteria).reshape(-1, 2)
            if not normalised:
                und = np.stack([K[0, 0] * und[:, 0] + K[0, 1] * und[:, 1] + K[0, 2],
                                K[1, 1] * und[:, 1] + K[1, 2]], axis=-1)
            out[ok] = und
        return out.reshape(uv.shape)


@dataclass(frozen=True, eq=False)
class CameraRig:
    """An ordered set of cameras sharing one world frame.

    Parameters
    ----------
    cameras
        The cameras, with unique names.
    """

    cameras: tuple[Camera, ...]

    def __post_init__(self) -> None:
        cams = tuple(self.cameras)
        for c in cams:
            if not isinstance(c, Camera):
                raise InvalidInput(f"expected Camera, got {type(c).__name__}",
                                   source="CameraRig", field="cameras")
        names_tuple((c.name for c in cams), "CameraRig", "cameras")
        set_frozen(self, "cameras", cams)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.cameras)

    def __len__(self) -> int:
        return len(self.cameras)

    def __iter__(self) -> Iterator[Camera]:
        return iter(self.cameras)

    def __getitem__(self, key: int | str) -> Camera:
        if isinstance(key, str):
            if key not in self.names:
                raise InvalidInput(f"no camera named {key!r}; have {', '.join(self.names)}",
                                   source="CameraRig", field="cameras")
            return self.cameras[self.names.index(key)]
        return self.cameras[key]

    def __repr__(self) -> str:
        return f"CameraRig({', '.join(self.names)})"

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project world points ``(..., 3)`` into every camera: ``(cameras, ..., 2)``."""
        return np.stack([c.project(points) for c in self.cameras])

    def select(self, names: Sequence[str]) -> CameraRig:
        return CameraRig(tuple(self[n] for n in names))
