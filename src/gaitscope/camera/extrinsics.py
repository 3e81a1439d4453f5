"""Extrinsic calibration of a camera rig from checkerboard views seen by several cameras.

Each camera's intrinsics are known (from :class:`~gaitscope.camera.IntrinsicCalibration`);
what is sought is every camera's pose in one world frame, that of camera 0.  The board
is shown to the rig in several poses ("views"); in each view some of the cameras see it.

:class:`ExtrinsicCalibration` proceeds in two steps:

1. **Initialisation.**  ``cv2.solvePnP`` gives the board → camera pose of every view a
   camera sees.  Two cameras ``a`` and ``c`` that see the same view ``v`` are related
   by ``R_ca = R_cv R_avᵀ``, ``t_ca = t_cv − R_ca t_av``; over all the views they share,
   the rotation is averaged (chordal mean, projected back onto SO(3)) and the
   translation is the component-wise median.  Cameras are chained to camera 0 along a
   maximum spanning tree of the "shares views with" graph (edge weight: the number of
   shared views), so a camera linked only through others is still placed.  Each board's
   world pose is the mean of what the cameras that see it imply.
2. **Bundle adjustment** (``refine=True``).  The poses of cameras 1 … C−1 and of every
   board are refined together with ``scipy.optimize.least_squares`` (``method="trf"``,
   a sparse ``jac_sparsity`` over camera and board poses; intrinsics fixed), minimising
   the reprojection error of all observed corners, optionally with a robust (e.g.
   Huber) loss.  Rotations are updated multiplicatively, ``R = exp([δ]×) R₀``, so the
   parameters stay small and far from the Rodrigues singularity at π.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from gaitscope.data.camera import Camera, CameraRig
from gaitscope.errors import CalibrationError, InvalidInput

__all__ = ["ExtrinsicCalibration"]

_SOURCE = "ExtrinsicCalibration"


def _rodrigues_batch(rvecs: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(m, 3, 3)`` of Rodrigues vectors ``(m, 3)``."""
    theta = np.linalg.norm(rvecs, axis=1)
    small = theta < 1e-12
    safe = np.where(small, 1.0, theta)
    k = rvecs / safe[:, None]
    Kx = np.zeros((len(rvecs), 3, 3))
    Kx[:, 0, 1], Kx[:, 0, 2] = -k[:, 2], k[:, 1]
    Kx[:, 1, 0], Kx[:, 1, 2] = k[:, 2], -k[:, 0]
    Kx[:, 2, 0], Kx[:, 2, 1] = -k[:, 1], k[:, 0]
    s = np.where(small, 0.0, np.sin(theta))[:, None, None]
    c = np.where(small, 0.0, 1.0 - np.cos(theta))[:, None, None]
    return np.eye(3) + s * Kx + c * (Kx @ Kx)


def _mean_rotation(Rs: np.ndarray) -> np.ndarray:
    """Chordal L2 mean ``(3, 3)`` of rotations ``(m, 3, 3)``."""
    U, _, Vt = np.linalg.svd(Rs.sum(axis=0))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


class ExtrinsicCalibration:
    """Calibrate the poses of a rig's cameras from shared checkerboard views.

    Parameters
    ----------
    inner_corners
        ``(columns, rows)`` of inner corners; corner ``(i, j)`` is at board point
        ``(i · square_m, j · square_m, 0)`` and is row ``j · columns + i`` of a view's
        corner array (as :func:`cv2.findChessboardCorners` orders them).
    square_m
        Side of a square, metres.
    refine
        Refine the chained PnP initialisation by bundle adjustment.
    loss
        ``least_squares`` loss: ``"linear"`` (least squares) or a robust one,
        ``"soft_l1"`` (recommended: converges in a few dozen evaluations), ``"huber"``
        (can need many more than the 200 evaluations allowed), ``"cauchy"`` …
    f_scale_px
        Residual (pixels) at which a robust loss starts to down-weight.

    Attributes
    ----------
    rig_ : CameraRig
        The cameras with their given intrinsics and the calibrated world → camera
        poses; camera 0 defines the world frame (``R = I``, ``t = 0``).
    rms_px_ : float
        RMS reprojection error over all observed corners, ``sqrt(Σ ‖e‖² / n)``, pixels.
    initial_rms_px_ : float
        The same for the chained PnP initialisation.
    per_view_error_px_ : np.ndarray
        ``(n_cameras, n_views)`` RMS reprojection error of each camera's view, pixels;
        NaN where the camera does not see the board.
    board_R_, board_t_m_ : np.ndarray
        World pose of each view's board, board → world, ``(n_views, 3, 3)`` and
        ``(n_views, 3)`` metres; NaN for views no camera sees.
    n_iterations_ : int
        Residual evaluations the bundle adjustment used (0 with ``refine=False``).
    """

    def __init__(self, inner_corners: tuple[int, int] = (9, 6), square_m: float = 0.025, *,
                 refine: bool = True, loss: str = "linear", f_scale_px: float = 1.0) -> None:
        self.inner_corners = inner_corners
        self.square_m = square_m
        self.refine = refine
        self.loss = loss
        self.f_scale_px = f_scale_px

    # -- public ------------------------------------------------------------------------
    def calibrate(self, corners_per_camera: Sequence[Sequence[np.ndarray | None]],
                  cameras: CameraRig | Sequence[Camera]) -> ExtrinsicCalibration:
        """Estimate every camera's pose relative to camera 0.

        Parameters
        ----------
        corners_per_camera
            For each camera (in the order of ``cameras``), for each view (the same
            number of views for every camera), the board's corners ``(n, 2)`` in
            pixels with ``n = columns · rows``, or None where the camera does not see
            the board.  Rows with NaN are treated as corners not found.
        cameras
            The cameras with known intrinsics (``K``, ``dist``); their poses are ignored.

        Returns
        -------
        ExtrinsicCalibration
            ``self``, with ``rig_``, ``rms_px_``, ``per_view_error_px_`` … set.

        Raises
        ------
        CalibrationError
            A camera shares no view with the others (or sees no board at all).
        InvalidInput
            Inconsistent numbers of cameras or views, or corner arrays of wrong shape.
        """
        cams = list(cameras.cameras if isinstance(cameras, CameraRig) else cameras)
        obj = self._object_points()
        obs = self._observations(corners_per_camera, cams, len(obj))
        n_view = obs.shape[1]
        R_cv, t_cv, seen = self._pnp(obs, cams, obj)
        R_c, t_c = self._chain(R_cv, t_cv, seen, cams)
        R_w, t_w = self._boards(R_cv, t_cv, seen, R_c, t_c)
        self.initial_rms_px_ = self._rms(self._residuals_for(cams, R_c, t_c, R_w, t_w, obs,
                                                             seen, obj))
        self.n_iterations_ = 0
        if self.refine:
            R_c, t_c, R_w, t_w = self._bundle_adjust(cams, R_c, t_c, R_w, t_w, obs, seen, obj)
        res = self._residuals_for(cams, R_c, t_c, R_w, t_w, obs, seen, obj)
        self.rms_px_ = self._rms(res)
        per_view = np.full((len(cams), n_view), np.nan)
        for (c, v), r in res.items():
            per_view[c, v] = self._rms({(c, v): r})
        self.per_view_error_px_ = per_view
        self.rig_ = CameraRig(tuple(cam.with_pose(R, t)
                                    for cam, R, t in zip(cams, R_c, t_c, strict=True)))
        used = seen.any(axis=0)
        self.board_R_ = np.where(used[:, None, None], R_w, np.nan)
        self.board_t_m_ = np.where(used[:, None], t_w, np.nan)
        return self

    # -- steps -------------------------------------------------------------------------
    def _object_points(self) -> np.ndarray:
        try:
            cols, rows = (int(v) for v in self.inner_corners)
        except (TypeError, ValueError):
            raise InvalidInput(f"expected (columns, rows), got {self.inner_corners!r}",
                               source=_SOURCE, field="inner_corners") from None
        if cols < 2 or rows < 2:
            raise InvalidInput(f"expected at least 2 × 2 inner corners, got {cols} × {rows}",
                               source=_SOURCE, field="inner_corners")
        sq = float(self.square_m)
        if not np.isfinite(sq) or sq <= 0:
            raise InvalidInput(f"must be > 0, got {self.square_m!r}", source=_SOURCE,
                               field="square_m")
        j, i = np.mgrid[0:rows, 0:cols]
        return np.stack([i.ravel() * sq, j.ravel() * sq, np.zeros(i.size)], axis=-1)

    @staticmethod
    def _observations(corners_per_camera, cams: list[Camera], n: int) -> np.ndarray:
        """Corners as ``(n_cameras, n_views, n, 2)``, NaN where not seen."""
        for cam in cams:
            if not isinstance(cam, Camera):
                raise InvalidInput(f"expected Camera, got {type(cam).__name__}",
                                   source=_SOURCE, field="cameras")
        if len(cams) < 2:
            raise InvalidInput(f"need at least 2 cameras, got {len(cams)}", source=_SOURCE,
                               field="cameras")
        per_cam = [list(views) for views in corners_per_camera]
        if len(per_cam) != len(cams):
            raise InvalidInput(f"{len(per_cam)} corner lists for {len(cams)} cameras",
                               source=_SOURCE, field="corners_per_camera")
        n_view = len(per_cam[0])
        if any(len(views) != n_view for views in per_cam):
            raise InvalidInput("every camera needs the same number of views, got "
                               f"{[len(v) for v in per_cam]}", source=_SOURCE,
                               field="corners_per_camera")
        out = np.full((len(cams), n_view, n, 2), np.nan)
        for c, views in enumerate(per_cam):
            for v, corners in enumerate(views):
                if corners is None:
                    continue
                a = np.asarray(corners, dtype=float).reshape(-1, 2)
                if a.shape != (n, 2):
                    raise InvalidInput(f"camera {cams[c].name!r}, view {v}: expected ({n}, 2) "
                                       f"corners, got {np.shape(corners)}", source=_SOURCE,
                                       field="corners_per_camera")
                out[c, v] = a
        return out

    @staticmethod
    def _pnp(obs: np.ndarray, cams: list[Camera], obj: np.ndarray):
        """Board → camera poses ``(C, V, 3, 3)``, ``(C, V, 3)`` and seen mask ``(C, V)``."""
        n_cam, n_view = obs.shape[:2]
        R = np.tile(np.eye(3), (n_cam, n_view, 1, 1))
        t = np.zeros((n_cam, n_view, 3))
        seen = np.zeros((n_cam, n_view), bool)
        for c, cam in enumerate(cams):
            for v in range(n_view):
                ok = np.isfinite(obs[c, v]).all(axis=1)
                if ok.sum() < 4:
                    continue
                o, p = obj[ok], obs[c, v][ok]
                found, rvec, tvec = cv2.solvePnP(o, p, cam.K, cam.dist,
                                                 flags=cv2.SOLVEPNP_IPPE)
                if not found:
                    continue
                found, rvec, tvec = cv2.solvePnP(o, p, cam.K, cam.dist, rvec, tvec, True,
                                                 flags=cv2.SOLVEPNP_ITERATIVE)
                if not found or not (np.isfinite(rvec).all() and np.isfinite(tvec).all()):
                    continue
                R[c, v] = cv2.Rodrigues(rvec)[0]
                t[c, v] = tvec.reshape(3)
                seen[c, v] = True
        return R, t, seen

    @staticmethod
    def _chain(R_cv, t_cv, seen, cams):
        """World → camera poses ``(C, 3, 3)``, ``(C, 3)`` chained along a spanning tree."""
        n_cam = len(cams)
        shared = (seen[:, None, :] & seen[None, :, :]).sum(axis=2)
        np.fill_diagonal(shared, 0)
        R_c = np.tile(np.eye(3), (n_cam, 1, 1))
        t_c = np.zeros((n_cam, 3))
        placed = {0}
        while len(placed) < n_cam:
            best = None  # (shared views, placed camera a, new camera c)
            for a in placed:
                for c in range(n_cam):
                    if c not in placed and shared[a, c] > 0 \
                            and (best is None or shared[a, c] > best[0]):
                        best = (shared[a, c], a, c)
            if best is None:
                lonely = [cams[c].name for c in range(n_cam) if c not in placed]
                raise CalibrationError(
                    f"{_SOURCE}: camera(s) {', '.join(map(repr, lonely))} share no board view "
                    f"with camera {cams[0].name!r} or any camera linked to it")
            _, a, c = best
            both = seen[a] & seen[c]
            R_rel = R_cv[c, both] @ np.swapaxes(R_cv[a, both], 1, 2)
            t_rel = t_cv[c, both] - np.einsum("mij,mj->mi", R_rel, t_cv[a, both])
            R_ca = _mean_rotation(R_rel)
            t_ca = np.median(t_rel, axis=0)
            R_c[c] = R_ca @ R_c[a]
            t_c[c] = R_ca @ t_c[a] + t_ca
            placed.add(c)
        return R_c, t_c

    @staticmethod
    def _boards(R_cv, t_cv, seen, R_c, t_c):
        """Board → world poses ``(V, 3, 3)``, ``(V, 3)`` averaged over the seeing cameras."""
        n_view = seen.shape[1]
        R_w = np.tile(np.eye(3), (n_view, 1, 1))
        t_w = np.zeros((n_view, 3))
        for v in range(n_view):
            cs = np.flatnonzero(seen[:, v])
            if cs.size == 0:
                continue
            Rs = np.swapaxes(R_c[cs], 1, 2) @ R_cv[cs, v]
            ts = np.einsum("mji,mj->mi", R_c[cs], t_cv[cs, v] - t_c[cs])
            R_w[v] = _mean_rotation(Rs)
            t_w[v] = ts.mean(axis=0)
        return R_w, t_w

    @staticmethod
    def _residuals_for(cams, R_c, t_c, R_w, t_w, obs, seen, obj):
        """Reprojection errors ``{(camera, view): (n_found, 2)}``, pixels."""
        out = {}
        for c, v in zip(*np.nonzero(seen), strict=True):
            ok = np.isfinite(obs[c, v]).all(axis=1)
            X = obj[ok] @ R_w[v].T + t_w[v]
            cam = cams[c].with_pose(R_c[c], t_c[c])
            out[(int(c), int(v))] = cam.project(X) - obs[c, v][ok]
        return out

    @staticmethod
    def _rms(res: dict) -> float:
        if not res:
            return float("nan")
        e = np.concatenate(list(res.values()))
        return float(np.sqrt(np.nansum(e * e) / len(e)))

    def _bundle_adjust(self, cams, R_c, t_c, R_w, t_w, obs, seen, obj):
        """Refine camera poses 1 … C−1 and all board poses; camera 0 stays fixed."""
        from scipy.optimize import least_squares  # slow to import: on use
        from scipy.sparse import lil_matrix

        n_cam, n_view = seen.shape
        views = np.flatnonzero(seen.any(axis=0))
        view_slot = {int(v): k for k, v in enumerate(views)}
        n_cp = 6 * (n_cam - 1)
        n_par = n_cp + 6 * len(views)
        # one block per observed (camera, view): its corner indices and pixels
        blocks = []
        for c, v in zip(*np.nonzero(seen), strict=True):
            ok = np.isfinite(obs[c, v]).all(axis=1)
            blocks.append((int(c), int(v), np.flatnonzero(ok), obs[c, v][ok]))
        n_res = 2 * sum(len(b[2]) for b in blocks)
        # gather per-residual-point arrays for a vectorised projection
        pt_cam = np.concatenate([np.full(len(b[2]), b[0]) for b in blocks])
        pt_slot = np.concatenate([np.full(len(b[2]), view_slot[b[1]]) for b in blocks])
        pt_obj = np.concatenate([obj[b[2]] for b in blocks])
        pt_uv = np.concatenate([b[3] for b in blocks])
        Ks = np.stack([cam.K for cam in cams])[pt_cam]
        dists = np.stack([cam.dist for cam in cams])[pt_cam]

        sparsity = lil_matrix((n_res, n_par), dtype=int)
        rows = np.arange(len(pt_cam))
        for k in range(6):
            sl = pt_slot * 6 + n_cp + k
            sparsity[2 * rows, sl] = 1
            sparsity[2 * rows + 1, sl] = 1
            moving = pt_cam > 0
            cl = (pt_cam[moving] - 1) * 6 + k
            sparsity[2 * rows[moving], cl] = 1
            sparsity[2 * rows[moving] + 1, cl] = 1

        R0c, t0c = R_c[1:].copy(), t_c[1:].copy()
        R0w, t0w = R_w[views].copy(), t_w[views].copy()

        def unpack(x):
            cp = x[:n_cp].reshape(-1, 6)
            bp = x[n_cp:].reshape(-1, 6)
            Rc = np.concatenate([np.eye(3)[None], _rodrigues_batch(cp[:, :3]) @ R0c])
            tc = np.concatenate([np.zeros((1, 3)), t0c + cp[:, 3:]])
            Rw = _rodrigues_batch(bp[:, :3]) @ R0w
            tw = t0w + bp[:, 3:]
            return Rc, tc, Rw, tw

        def residuals(x):
            Rc, tc, Rw, tw = unpack(x)
            Xw = np.einsum("nij,nj->ni", Rw[pt_slot], pt_obj) + tw[pt_slot]
            Xc = np.einsum("nij,nj->ni", Rc[pt_cam], Xw) + tc[pt_cam]
            z = np.where(Xc[:, 2] > 1e-9, Xc[:, 2], 1e-9)
            x_, y_ = Xc[:, 0] / z, Xc[:, 1] / z
            k1, k2, p1, p2, k3 = dists.T
            r2 = x_ * x_ + y_ * y_
            radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
            xd = x_ * radial + 2 * p1 * x_ * y_ + p2 * (r2 + 2 * x_ * x_)
            yd = y_ * radial + p1 * (r2 + 2 * y_ * y_) + 2 * p2 * x_ * y_
            u = Ks[:, 0, 0] * xd + Ks[:, 0, 1] * yd + Ks[:, 0, 2]
            vv = Ks[:, 1, 1] * yd + Ks[:, 1, 2]
            return np.stack([u - pt_uv[:, 0], vv - pt_uv[:, 1]], axis=1).ravel()

        try:
            sol = least_squares(residuals, np.zeros(n_par), jac_sparsity=sparsity.tocsr(),
                                method="trf", loss=self.loss, f_scale=float(self.f_scale_px),
                                x_scale="jac", xtol=1e-8, ftol=1e-8, gtol=1e-8,
                                max_nfev=200)
        except ValueError as exc:
            raise InvalidInput(str(exc), source=_SOURCE, field="loss") from None
        if not np.isfinite(sol.x).all():
            raise CalibrationError(f"{_SOURCE}: bundle adjustment diverged")
        Rc, tc, Rw, tw = unpack(sol.x)
        R_w, t_w = R_w.copy(), t_w.copy()
        R_w[views], t_w[views] = Rw, tw
        self.n_iterations_ = int(sol.nfev)
        return Rc, tc, R_w, t_w
