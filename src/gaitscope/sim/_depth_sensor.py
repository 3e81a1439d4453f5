"""The depth sensor's error model: noise growing with z², millimetre steps, and holes.

Structured-light and stereo depth cameras (Kinect, RealSense) share these faults:

- random error growing with the square of the distance, σ_z = k z², because depth
  comes from disparity (Khoshelham & Oude Elberink 2012, *Sensors* 12:1437, report
  ~4 cm at 5 m for Kinect v1: k ≈ 1.5e-3 m⁻¹);
- values stored in whole millimetres (the 16-bit PNGs of :mod:`gaitscope.io.depth`);
- no return outside the working range (0.4–8 m), at depth discontinuities (the
  projector's shadow and mixed pixels on silhouettes), on surfaces seen at grazing
  incidence, and as scattered speckle dropouts.

Every random draw comes from the caller's :class:`numpy.random.Generator`, always the
same number of draws in the same order, so one seed gives one image.
"""

from __future__ import annotations

import numpy as np

__all__ = ["depth_edges", "sensor_depth"]


def depth_edges(z_m: np.ndarray, jump: float) -> np.ndarray:
    """Pixels beside a depth discontinuity, ``(H, W)`` bool.

    A pixel is on an edge when one of its 4 neighbours differs in depth by more than
    ``jump`` times the nearer of the two depths (both pixels of the pair are marked).
    """
    z = np.asarray(z_m, float)
    edge = np.zeros(z.shape, bool)
    with np.errstate(invalid="ignore"):
        dx = np.abs(np.diff(z, axis=1)) > jump * np.fmin(z[:, 1:], z[:, :-1])
        dy = np.abs(np.diff(z, axis=0)) > jump * np.fmin(z[1:], z[:-1])
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:] |= dy
    edge[:-1] |= dy
    return edge


def sensor_depth(z_true_m: np.ndarray, cos_incidence: np.ndarray, rng: np.random.Generator,
                 *, noise_per_m: float, quantum_m: float, range_m: tuple[float, float],
                 speckle_fraction: float, edge_dropout: float, edge_jump: float,
                 grazing_deg: tuple[float, float]) -> np.ndarray:
    """What the sensor reports for a true depth image.

    Parameters
    ----------
    z_true_m
        True depth (distance along the optical axis) ``(H, W)``, metres; NaN = nothing.
    cos_incidence
        ``|cos|`` of the angle between each pixel's ray and the surface normal ``(H, W)``.
    rng
        Source of the noise and the dropouts (4 draws of ``H × W`` float32 values).
    noise_per_m
        ``k`` of σ_z = k z² (m⁻¹).
    quantum_m
        Output step (1 mm); 0 keeps the noisy value.
    range_m
        ``(min, max)`` working range; depths outside it are NaN.
    speckle_fraction
        Probability that any pixel drops out.
    edge_dropout
        Probability that a pixel on a depth discontinuity drops out.
    edge_jump
        Relative jump that makes a discontinuity (see :func:`depth_edges`).
    grazing_deg
        ``(start, full)``: the dropout probability grows linearly from 0 at ``start``
        to 1 at ``full`` degrees of incidence.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float64 metres, NaN where there is no return.
    """
    z = np.asarray(z_true_m, float)
    gauss = rng.standard_normal(z.shape, dtype=np.float32)
    u = rng.random((3, *z.shape), dtype=np.float32)
    out = z + noise_per_m * z * z * gauss
    if quantum_m > 0:
        out = np.round(out / quantum_m) * quantum_m
    g0, g1 = grazing_deg
    cos = np.asarray(cos_incidence, float)
    p_graze = np.zeros(z.shape, np.float32)
    steep = cos < np.cos(np.radians(g0))          # only these can drop out for grazing
    theta = np.degrees(np.arccos(np.clip(cos[steep], 0.0, 1.0)))
    p_graze[steep] = np.clip((theta - g0) / max(g1 - g0, 1e-9), 0.0, 1.0)
    holes = (u[0] < speckle_fraction) | (u[1] < p_graze)
    holes |= depth_edges(z, edge_jump) & (u[2] < edge_dropout)
    with np.errstate(invalid="ignore"):
        holes |= ~((out >= range_m[0]) & (out <= range_m[1]))
    out[holes] = np.nan
    return out


def in_range(z_m: np.ndarray, range_m: tuple[float, float]) -> np.ndarray:
    """``z_m`` with NaN outside the working range (the noiseless sensor)."""
    z = np.array(z_m, float)
    with np.errstate(invalid="ignore"):
        z[~((z >= range_m[0]) & (z <= range_m[1]))] = np.nan
    return z
