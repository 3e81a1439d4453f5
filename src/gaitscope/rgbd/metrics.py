"""The TUM RGB-D benchmark's trajectory metrics: absolute trajectory error after rigid
alignment (Horn/Umeyama) and relative pose error (Sturm et al. 2012)."""

from __future__ import annotations

import numpy as np

from gaitscope.errors import InvalidInput
from gaitscope.rgbd._features import rotation_angle_deg

__all__ = ["align_rigid", "ate_rmse", "relative_pose_error"]


def align_rigid(est_m: np.ndarray, ref_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rigid ``(R, t)`` minimising ``Σ ‖ref − (R est + t)‖²`` (Horn/Umeyama, no scale).

    ``est_m``, ``ref_m``: positions ``(F, 3)``; rows with NaN in either are skipped.
    """
    a, b = np.asarray(est_m, float), np.asarray(ref_m, float)
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    if ok.sum() < 3:
        raise InvalidInput(f"need ≥ 3 common finite positions, got {int(ok.sum())}",
                           source="align_rigid", field="est_m")
    ca, cb = a[ok].mean(axis=0), b[ok].mean(axis=0)
    from scipy.spatial.transform import Rotation  # slow to import (~0.5 s): on use

    rot = Rotation.align_vectors(b[ok] - cb, a[ok] - ca)[0].as_matrix()
    return rot, cb - rot @ ca


def ate_rmse(est_m: np.ndarray, ref_m: np.ndarray) -> float:
    """Absolute trajectory error: RMS of ``‖ref − (R est + t)‖`` after :func:`align_rigid`.

    ``est_m``, ``ref_m``: camera centres ``(F, 3)``, metres; NaN rows (lost) skipped.
    """
    R, t = align_rigid(est_m, ref_m)
    e = np.linalg.norm(np.asarray(ref_m) - (np.asarray(est_m) @ R.T + t), axis=1)
    return float(np.sqrt(np.nanmean(e ** 2)))


def relative_pose_error(R_est: np.ndarray, t_est: np.ndarray, R_ref: np.ndarray,
                        t_ref: np.ndarray, *, delta: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """TUM relative pose error over ``delta`` frames.

    With camera → world poses ``Q`` (truth) and ``P`` (estimate),
    ``E_i = (Q_i⁻¹ Q_{i+Δ})⁻¹ (P_i⁻¹ P_{i+Δ})``.

    Parameters
    ----------
    R_est, t_est, R_ref, t_ref
        World → camera poses ``(F, 3, 3)``, ``(F, 3)``.

    Returns
    -------
    trans_m, rot_deg
        ``(F − Δ,)`` each: ‖translation of E_i‖ and its rotation angle (NaN: lost).
    """
    def h(R, t):
        T = np.tile(np.eye(4), (len(R), 1, 1))
        T[:, :3, :3], T[:, :3, 3] = R, t
        return T

    Te, Tr = h(np.asarray(R_est), np.asarray(t_est)), h(np.asarray(R_ref), np.asarray(t_ref))
    bad = ~np.isfinite(Te).all(axis=(1, 2))
    Te[bad] = np.eye(4)
    # Q_i⁻¹ Q_{i+Δ} = T_i T_{i+Δ}⁻¹ for world → camera T
    rel_e = Te[:-delta] @ np.linalg.inv(Te[delta:])
    rel_r = Tr[:-delta] @ np.linalg.inv(Tr[delta:])
    E = np.linalg.inv(rel_r) @ rel_e
    lost = bad[:-delta] | bad[delta:]
    trans, rot = np.linalg.norm(E[:, :3, 3], axis=1), rotation_angle_deg(E[:, :3, :3])
    trans[lost], rot[lost] = np.nan, np.nan
    return trans, rot
