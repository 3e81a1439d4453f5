"""Footprints, foot regions, loads and equal-load moments of a pressure walkway (seed 000).

Seed 000 (Dai, Wang & Zhang, vision–tactile fusion) reads three things off the
walkway: the regional load curves of each foot (§2.1.1, Figs. 4 and 6), the moments
``t_j`` at which the left and right feet carry equal loads (§2.1.1), and the pressure
peak of each footprint, taken as the phalangeal end *M* (§2.2.1, Fig. 9, Table 4).

Conventions
    Walkway coordinates are the seed's O2-xy in metres (§2.1.2): x along the walk
    (edge *bc*, the mat's rows), y across it (edge *ba*, the mat's columns).  Sensel
    ``(row, col)`` of :class:`~gaitscope.data.Pressure` is centred at
    ``sensing_offset_m + ((row + ½) pitch_row, (col + ½) pitch_col)``.  The seed's
    eq. (6) indices ``(i, j)`` count sensors along *ba* and *bc*, i.e. ``(col, row)``.

Segmentation
    Sensels whose peak pressure over the pass exceeds ``threshold_kpa`` are labelled
    in connected regions (:func:`scipy.ndimage.label`, 8-connectivity, after a binary
    closing that bridges ``bridge_sensels`` empty sensels so that toes stay joined to
    the forefoot).  A region loaded in several separate time intervals is several
    successive steps on the same spot and is split at the unloaded gaps.

Sides
    The progression line is the least-squares line through the footprint centroids,
    oriented from the first to the last step.  A footprint left of it is a left foot;
    where two successive steps get the same side, the one nearer the line is flipped
    (gait alternates).  A single footprint gets its side from its midfoot: the arch
    leaves the medial midfoot unloaded, so the midfoot load lies lateral of the axis.

Regions (assumption)
    Fig. 4 of the seed ("Definition of pressure region on the plantar pressure
    integration map") shows heel, midfoot and forefoot, but the OCR'd text gives no
    proportions.  We use the common split of the foot length along its long axis,
    heel < 30 %, midfoot 30–60 %, forefoot ≥ 60 % (``region_edges=(0.3, 0.6)``; the
    twin renders 30 / 25 / 45 %, :data:`gaitscope.sim.walkway.REGIONS`).  The long axis
    is the principal axis of the footprint's peak-pressure image, oriented the way its
    centre of pressure rolls; the length is the footprint's extent along it.

M (seed 000 §2.2.1)
    "The highest point [of the plantar pressure distribution] means the main stress
    point, which is considered as the position of the phalangeal end M"; Table 4 gives
    it as whole sensor indices.  We take the sensel of highest pressure over the
    step's frames (``m_sensel``, its centre ``m_m``) and, as a generalisation, a
    sub-sensel estimate ``m_refined_m`` by a separable parabola through the 3 × 3
    neighbourhood of the peak image.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitscope.data import Pressure
from gaitscope.errors import InvalidInput
from gaitscope.filters import true_runs

__all__ = ["Footprint", "FootprintAnalysis", "REGION_NAMES", "equal_load_moments"]

REGION_NAMES = ("heel", "midfoot", "forefoot")
_SOURCE = "FootprintAnalysis"


@dataclass(frozen=True, eq=False)
class Footprint:
    """One step on the walkway (walkway coordinates, metres; times in seconds).

    Attributes
    ----------
    side
        ``"L"`` or ``"R"``.
    start_s, end_s
        First and last loaded frame.
    label
        Region label in :attr:`FootprintAnalysis.labels_`.
    sensels
        ``(n, 2)`` ``(row, col)`` indices of the footprint's sensels.
    on_edge
        The footprint touches the border of the sensing area (partly off the mat).
    axis
        Unit long axis heel → toes, ``(2,)``.
    heel_m
        Rear end of the footprint on its axis, ``(2,)``.
    length_m
        Extent along the axis.
    regions_m
        Corners of the heel, midfoot and forefoot boxes, ``(3, 4, 2)``.
    force_n
        Force of the step per frame of the pass, ``(frames,)`` (0 outside the step).
    region_force_n
        Force per region, ``(frames, 3)``.
    cop_m
        Centre of pressure, ``(frames, 2)``; NaN while unloaded.
    m_sensel
        ``(row, col)`` of the pressure peak (seed 000 §2.2.1).
    m_m, m_refined_m
        Centre of that sensel and the sub-sensel peak, ``(2,)``.
    peak_s
        Time of the peak pressure.
    onset_s, offset_s
        Sub-frame contact and lift-off: the step's force extrapolated linearly to zero
        from its first (last) two loaded frames, at most one frame before ``start_s``
        (after ``end_s``); half a frame where the load does not rise (fall) there.
        Removes most of the frame quantisation from the stance interval (used by
        :mod:`gaitscope.tactile.stance`).
    """

    side: str
    start_s: float
    end_s: float
    label: int
    sensels: np.ndarray
    on_edge: bool
    axis: np.ndarray
    heel_m: np.ndarray
    length_m: float
    regions_m: np.ndarray
    force_n: np.ndarray
    region_force_n: np.ndarray
    cop_m: np.ndarray
    m_sensel: tuple[int, int]
    m_m: np.ndarray
    m_refined_m: np.ndarray
    peak_s: float
    onset_s: float
    offset_s: float


def equal_load_moments(times_s: np.ndarray, left_n: np.ndarray, right_n: np.ndarray,
                       loaded: np.ndarray | None = None) -> np.ndarray:
    """Moments where the left and right loads are equal (seed 000 §2.1.1, t_j).

    The load difference ``left − right`` changes sign between two frames; the moment
    is where its linear interpolation crosses zero (sub-frame).

    Parameters
    ----------
    times_s
        Frame times, ``(frames,)``.
    left_n, right_n
        Loads of the two feet, ``(frames,)``, newtons.
    loaded
        ``(frames,)`` bool, frames where both feet are down (default: both > 0).  Only
        crossings between two such frames count, so that swing (both 0) is not one.

    Returns
    -------
    np.ndarray
        ``(k,)`` seconds, increasing.
    """
    t = np.asarray(times_s, float)
    d = np.asarray(left_n, float) - np.asarray(right_n, float)
    both = (np.asarray(left_n) > 0) & (np.asarray(right_n) > 0) if loaded is None \
        else np.asarray(loaded, bool)
    a, b = d[:-1], d[1:]
    k = np.flatnonzero(both[:-1] & both[1:] & (np.sign(a) != np.sign(b)) & (b != 0)
                       & np.isfinite(a) & np.isfinite(b))
    return t[k] + a[k] / (a[k] - b[k]) * (t[k + 1] - t[k])


class FootprintAnalysis:
    """Segment a walkway pass into steps and analyse each (seed 000 §2.1, §2.2.1).

    Parameters
    ----------
    threshold_kpa
        A sensel belongs to a footprint where its peak pressure exceeds this.
    min_sensels
        Regions with fewer sensels are noise and dropped.
    bridge_sensels
        Gaps of this many empty sensels inside a footprint are bridged (closing).
    region_edges
        Heel/midfoot and midfoot/forefoot borders, fractions of the foot length from
        the heel (assumed 30 % / 60 %, module notes).
    sensing_offset_m
        Walkway coordinates of the sensing area's corner nearest *b* (the corner of
        sensel (0, 0)); ``(0, 0)`` puts O2 on the first sensor as seed 000 Table 4 does.
    max_missing_fraction
        Largest tolerated fraction of NaN readings (dead sensels, read as 0).
    min_gap_s
        A region unloaded for at least this long between two loaded intervals holds two
        successive steps; shorter gaps are flicker within one step.
    min_duration_s
        Loaded intervals shorter than this are dropped (a toe brushing the mat edge).

    Attributes
    ----------
    steps_
        The :class:`Footprint` list, in time order.
    labels_
        Region label of each sensel, ``(rows, cols)``, 0 = none.
    force_n_
        Load of the left and right feet, ``(frames, 2)`` (columns L, R).
    total_force_n_
        All sensels, ``(frames,)``.
    cop_m_
        Centre of pressure of the whole mat, ``(frames, 2)``; NaN when unloaded.
    equal_load_s_
        The moments t_j of equal left and right load, ``(k,)``.
    equal_load_complete_
        ``(k,)`` bool: both footprints of that double support are wholly on the mat.
    times_s_
        Frame times, ``(frames,)``.
    """

    def __init__(self, *, threshold_kpa: float = 1.0, min_sensels: int = 8,
                 bridge_sensels: int = 1, region_edges: tuple[float, float] = (0.30, 0.60),
                 sensing_offset_m: tuple[float, float] = (0.0, 0.0),
                 max_missing_fraction: float = 0.01, min_gap_s: float = 0.1,
                 min_duration_s: float = 0.1) -> None:
        self.threshold_kpa, self.min_sensels = threshold_kpa, min_sensels
        self.bridge_sensels, self.region_edges = bridge_sensels, region_edges
        self.sensing_offset_m, self.max_missing_fraction = sensing_offset_m, max_missing_fraction
        self.min_gap_s, self.min_duration_s = min_gap_s, min_duration_s

    # ------------------------------------------------------------------ fit
    def fit(self, pressure: Pressure) -> FootprintAnalysis:
        """Analyse ``pressure`` (``kpa (frames, rows, cols)``); returns ``self``.

        Raises
        ------
        InvalidInput
            Not a Pressure, under 2 frames, too many NaN readings, bad parameters or
            no footprint found.
        """
        from scipy import ndimage  # slow to import (~0.5 s): on use

        kpa, edges, off = self._check(pressure)
        n, rows, cols = kpa.shape
        pitch = np.asarray(pressure.pitch_m, float)
        area = pressure.sensel_area_m2
        times = pressure.times_s
        centres = off + (np.stack(np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij"),
                                  axis=-1) + 0.5) * pitch                    # (rows, cols, 2)
        peak = kpa.max(axis=0)
        mask = peak > self.threshold_kpa
        if self.bridge_sensels > 0:
            s = 2 * int(self.bridge_sensels) + 1
            mask = ndimage.binary_closing(mask, np.ones((s, s), bool)) | mask
        labels, n_lab = ndimage.label(mask, np.ones((3, 3), bool))
        flat = kpa.reshape(n, -1)
        gap = int(np.ceil(self.min_gap_s * pressure.rate_hz - 1e-9))
        shortest = int(np.ceil(self.min_duration_s * pressure.rate_hz - 1e-9))
        steps_raw = []
        for lab in range(1, n_lab + 1):
            cells = np.flatnonzero(labels.ravel() == lab)
            if len(cells) < self.min_sensels:
                labels[labels == lab] = 0
                continue
            on = flat[:, cells].sum(axis=1) > self.threshold_kpa     # successive steps:
            steps_raw += [(lab, cells, a, b) for a, b in _runs(on, gap, shortest)]
        if not steps_raw:
            raise InvalidInput(f"no footprint above {self.threshold_kpa:g} kPa",
                               source=_SOURCE, field="kpa")
        steps_raw.sort(key=lambda s: s[2])
        geo = [self._geometry(kpa, c, a, b, centres, rows, cols) for _, c, a, b in steps_raw]
        direction = _progression([g["centroid"] for g in geo], [g["axis"] for g in geo])
        sides = _sides([g["centroid"] for g in geo], [g["arch"] for g in geo], direction)
        steps = [self._step(kpa, times, centres, area, edges, lab, cells, a, b, g["axis"], side,
                            g["on_edge"], pitch)
                 for (lab, cells, a, b), g, side in zip(steps_raw, geo, sides, strict=True)]
        self.steps_, self.labels_, self.times_s_ = steps, labels, times
        self.force_n_ = force = np.stack([sum((st.force_n for st in steps if st.side == side),
                                              np.zeros(n)) for side in "LR"], axis=1)
        self.total_force_n_ = flat.sum(axis=1) * 1e3 * area
        tot = flat.sum(axis=1, keepdims=True)
        self.cop_m_ = flat / np.where(tot > 0, tot, np.nan) @ centres.reshape(-1, 2)
        self.equal_load_s_ = equal_load_moments(times, force[:, 0], force[:, 1])
        self.equal_load_complete_ = np.array([self._complete_at(t)
                                              for t in self.equal_load_s_], bool)
        return self

    # ------------------------------------------------------------------ helpers
    def _check(self, pressure: Pressure) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not isinstance(pressure, Pressure):
            raise InvalidInput(f"expected a Pressure, got {type(pressure).__name__}",
                               source=_SOURCE, field="pressure")
        if pressure.n_frames < 2 or min(pressure.shape) < 3:
            raise InvalidInput(f"need ≥ 2 frames of ≥ 3 × 3 sensels, got {pressure!r}",
                               source=_SOURCE, field="kpa")
        edges = np.asarray(self.region_edges, float)
        if edges.shape != (2,) or not (0 < edges[0] < edges[1] < 1):
            raise InvalidInput(f"expected 0 < heel edge < forefoot edge < 1, got "
                               f"{self.region_edges!r}", source=_SOURCE, field="region_edges")
        off = np.asarray(self.sensing_offset_m, float)
        if off.shape != (2,) or not np.isfinite(off).all():
            raise InvalidInput(f"expected walkway (x, y), got {self.sensing_offset_m!r}",
                               source=_SOURCE, field="sensing_offset_m")
        if not (np.isfinite(self.threshold_kpa) and self.threshold_kpa >= 0):
            raise InvalidInput(f"must be finite and ≥ 0, got {self.threshold_kpa!r}",
                               source=_SOURCE, field="threshold_kpa")
        kpa = np.asarray(pressure.kpa, float)
        bad = np.isnan(kpa)
        if not (frac := float(bad.mean())) <= self.max_missing_fraction:
            raise InvalidInput(f"{frac:.1%} of the readings are NaN, more than "
                               f"{self.max_missing_fraction:.1%}", source=_SOURCE, field="kpa")
        return np.where(bad, 0.0, kpa), edges, off

    def _geometry(self, kpa, cells, a, b, centres, rows, cols) -> dict:
        rc = np.stack(np.unravel_index(cells, (rows, cols)), axis=-1)
        load = kpa[a:b + 1].reshape(b + 1 - a, -1)[:, cells]          # (frames, n)
        img, xy = load.max(axis=0), centres.reshape(-1, 2)[cells]
        w = img / img.sum()
        c = w @ xy
        cov = (xy - c).T @ ((xy - c) * w[:, None])
        axis = np.linalg.eigh(cov)[1][:, -1]
        tot = load.sum(axis=1)
        cop = (load[tot > 0] @ xy) / tot[tot > 0, None]
        if len(cop) >= 2 and (cop[-1] - cop[0]) @ axis < 0:    # the COP rolls heel → toes
            axis = -axis
        on_edge = bool((rc.min(0) == 0).any() | (rc[:, 0] == rows - 1).any()
                       | (rc[:, 1] == cols - 1).any())
        u = (xy - c) @ axis
        lo, hi = u.min(), u.max()
        mid = (u > lo + 0.3 * (hi - lo)) & (u < lo + 0.6 * (hi - lo))
        left = np.array([-axis[1], axis[0]])
        arch = float((w[mid] @ ((xy[mid] - c) @ left)) / max(w[mid].sum(), 1e-12))
        return {"centroid": c, "axis": axis, "on_edge": on_edge, "arch": arch}

    def _step(self, kpa, times, centres, area, edges, lab, cells, a, b, axis, side,
              on_edge, pitch) -> Footprint:
        n, rows, cols = kpa.shape
        flat = kpa.reshape(n, -1)[:, cells].copy()
        flat[:a], flat[b + 1:] = 0.0, 0.0
        xy = centres.reshape(-1, 2)[cells]
        half = 0.5 * float(np.abs(axis) @ pitch)               # half a sensel along the axis
        u = xy @ axis
        u0, length = u.min() - half, float(u.max() - u.min() + 2 * half)
        left = np.array([-axis[1], axis[0]])
        v = xy @ left
        v0, v1 = v.min() - half, v.max() + half
        band = np.searchsorted(edges, (u - u0) / length, side="right")  # 0, 1, 2
        force = flat.sum(axis=1) * 1e3 * area
        region = np.stack([flat[:, band == r].sum(axis=1) for r in range(3)], 1) * 1e3 * area
        with np.errstate(invalid="ignore", divide="ignore"):
            cop = (flat @ xy) / flat.sum(axis=1, keepdims=True)
        cop[force <= 0] = np.nan
        bounds = np.r_[0.0, edges, 1.0] * length + u0
        boxes = np.array([[uu * axis + vv * left for uu, vv in
                           ((bounds[r], v0), (bounds[r + 1], v0), (bounds[r + 1], v1),
                            (bounds[r], v1))] for r in range(3)])
        k_frame, k_cell = np.unravel_index(int(np.argmax(flat)), flat.shape)
        row, col = (int(x) for x in np.unravel_index(cells[k_cell], (rows, cols)))
        m_m = centres[row, col].copy()
        img = kpa[a:b + 1].max(axis=0)
        dt = float(times[1] - times[0]) if n > 1 else 0.0
        rise = force[a + 1] - force[a] if b > a else 0.0
        fall = force[b - 1] - force[b] if b > a else 0.0
        first = force[a] / rise if rise > 0 else 0.5       # not rising: half a frame
        last = force[b] / fall if fall > 0 else 0.5
        m_ref = m_m + pitch * np.array([_parabola(img, row, col, 0),
                                        _parabola(img, row, col, 1)])
        return Footprint(side=side, start_s=float(times[a]), end_s=float(times[b]), label=lab,
                         sensels=np.stack([cells // cols, cells % cols], axis=-1),
                         on_edge=on_edge, axis=axis, heel_m=u0 * axis + v.mean() * left,
                         length_m=length, regions_m=boxes, force_n=force,
                         region_force_n=region, cop_m=cop, m_sensel=(row, col), m_m=m_m,
                         m_refined_m=m_ref, peak_s=float(times[k_frame]),
                         onset_s=float(times[a] - dt * min(first, 1.0)),
                         offset_s=float(times[b] + dt * min(last, 1.0)))

    def _complete_at(self, t: float) -> bool:
        down = [s for s in self.steps_ if s.start_s <= t <= s.end_s]
        return len(down) >= 2 and not any(s.on_edge for s in down)


def _runs(on: np.ndarray, gap: int, shortest: int) -> list[tuple[int, int]]:
    """``(first, last)`` frame of each run of True in ``on``; runs less than ``gap``
    frames apart are merged, then runs under ``shortest`` frames dropped."""
    starts, ends = true_runs(on)
    runs = [[a, b] for a, b in zip(starts, ends - 1, strict=True)]
    merged: list[list[int]] = []
    for a, b in runs:
        if merged and a - merged[-1][1] - 1 < gap:
            merged[-1][1] = b
        else:
            merged.append([a, b])
    return [(int(a), int(b)) for a, b in merged if b - a + 1 >= shortest]


def _parabola(img: np.ndarray, r: int, c: int, ax: int) -> float:
    """Sub-sensel offset of the peak at ``(r, c)`` along ``ax``, in [−½, ½] sensels."""
    idx = [r, c]
    if idx[ax] == 0 or idx[ax] == img.shape[ax] - 1:
        return 0.0
    lo, hi = list(idx), list(idx)
    lo[ax] -= 1
    hi[ax] += 1
    ym, y0, yp = img[tuple(lo)], img[r, c], img[tuple(hi)]
    den = ym - 2 * y0 + yp
    return float(np.clip(0.5 * (ym - yp) / den, -0.5, 0.5)) if den < 0 else 0.0


def _progression(centroids: list[np.ndarray], axes: list[np.ndarray]) -> np.ndarray:
    """Unit walking direction: first → last footprint, else the first foot's axis."""
    c = np.asarray(centroids)
    if len(c) >= 2 and np.linalg.norm(c[-1] - c[0]) > 1e-9:
        centred = c - c.mean(axis=0)
        d = np.linalg.svd(centred, full_matrices=False)[2][0]
        return d if d @ (c[-1] - c[0]) >= 0 else -d
    return np.asarray(axes[0], float)


def _sides(centroids: list[np.ndarray], arch: list[float], direction: np.ndarray) -> list[str]:
    """Left / right of each footprint (module notes: line, alternation, arch)."""
    c = np.asarray(centroids)
    left = np.array([-direction[1], direction[0]])
    if len(c) == 1:
        return ["L" if arch[0] > 0 else "R"]             # lateral midfoot band
    off = (c - c.mean(axis=0)) @ left
    sides = ["L" if o > 0 else "R" for o in off]
    for k in range(1, len(sides)):
        if sides[k] == sides[k - 1]:
            j = k if abs(off[k]) < abs(off[k - 1]) else k - 1
            sides[j] = "R" if sides[j] == "L" else "L"
    return sides
