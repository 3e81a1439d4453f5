"""The plantar load model of the twin's walkway (see :mod:`gaitscope.sim.walkway`).

Stance intervals from the trial's events (or floor contact), the double supports
between them, each foot's vertical force (a double hump summing to body weight, handed
from the trailing to the leading foot by a smoothstep in double support), the planted
heel and M anchors of each footprint, the heel → midfoot → forefoot roll-over, and the
foot-shaped outline with its load components (heel pad, midfoot band, metatarsal heads
with the peak at the second, M, and toes).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from gaitscope.data import Events, Motion
from gaitscope.errors import InvalidInput
from gaitscope.sim.walking import BALL_FRACTION

__all__ = ["LIFT_M", "PLANTED_M", "SensorGrid", "FootModel", "find_stances", "double_supports",
           "foot_forces", "stance_anchors", "load_shares"]

_REGION_EDGES = np.array([0.30, 0.55])
_EDGE_M = 0.002     # width of the footprint outline's soft edge
LIFT_M = 0.010
"""A heel / M point this far (metres) above its planted height carries no load."""
PLANTED_M = 0.002
"""A point within this (metres) of its lowest height is planted."""
# outline: distance from the heel, lateral and medial half-widths, all / foot length
_PROFILE = np.array([
    [0.0, .02, .06, .12, .20, .28, .36, .45, .55, .63, .72, .80, .88, .95, 1.0],
    [0.0, .07, .11, .13, .13, .12, .12, .13, .15, .17, .17, .15, .11, .07, .03],
    [0.0, .07, .11, .13, .12, .08, .02, .00, .06, .16, .21, .20, .19, .16, .10]])
# the load components heel, midfoot, forefoot, toes: mixtures of Gaussians cut by the
# outline, (component, mass fraction, u, medial v, σu, σv) / foot length; σv = 0: flat
_KERNELS = ((0, 0.45, 0.13, 0.0, 0.08, 0.0),      # heel, whole pad
            (0, 0.55, 0.12, 0.0, 0.06, 0.07),     # heel, under the calcaneus
            (1, 1.00, 0.45, 0.0, 0.08, 0.0),      # midfoot (the outline's lateral band)
            (2, 0.25, 0.72, 0.0, 0.07, 0.0),      # forefoot, whole width
            (2, 0.30, 0.72, 0.0, 0.05, 0.12),     # metatarsal heads
            (2, 0.45, 0.72, 0.0, 0.035, 0.035),   # second metatarsal head M: the peak
            (3, 0.30, 0.92, 0.0, 0.04, 0.0),      # toes, whole width
            (3, 0.50, 0.91, 0.10, 0.035, 0.05),   # hallux
            (3, 0.20, 0.89, -0.06, 0.03, 0.07))   # lesser toes


class SensorGrid(Protocol):
    """The sensing area a footprint is rendered on (a :class:`~gaitscope.sim.walkway.Walkway`).

    Walkway coordinates, metres: ``rows × cols`` square sensors of side ``pitch_m``
    starting at ``sensing_offset_m``; ``on_sensors(xy (..., 2)) -> (...)`` bool.
    """

    pitch_m: float
    rows: int
    cols: int
    sensing_offset_m: tuple[float, float] | None

    def on_sensors(self, xy_m: np.ndarray) -> np.ndarray: ...


def _smoothstep(x: np.ndarray, a: float, b: float) -> np.ndarray:
    s = np.clip((np.asarray(x, float) - a) / (b - a), 0.0, 1.0)
    return s * s * (3 - 2 * s)


def find_stances(motion: Motion, events: Events | None) -> list[list]:
    """``[side, start_s, end_s, complete]`` of each stance, sorted by start.

    Without events, a foot is down while its lowest point is within ``LIFT_M`` of its
    lowest height.  Stances cut by the recording's edges get the mean stance time.
    """
    if events is None or not len(events):
        times, sides, kinds = [], [], []
        t = motion.times_s
        for s in "LR":
            low = np.fmin(motion[f"heel_{s.lower()}"][:, 2], motion[f"toe_{s.lower()}"][:, 2])
            h = low - (np.nanmin(low) + LIFT_M)
            for kind, edge in (("heel_strike", (h[:-1] >= 0) & (h[1:] < 0)),
                               ("toe_off", (h[:-1] < 0) & (h[1:] >= 0))):
                i = np.flatnonzero(edge)
                times += (t[i] + h[i] / (h[i] - h[i + 1]) * (t[i + 1] - t[i])).tolist()
                sides += [s] * len(i)
                kinds += [kind] * len(i)
        events = Events(times, sides, kinds)
    out: list[list] = []
    for s in "LR":
        start = math.nan
        ev = events.select(side=s)
        for t, kind in zip(ev.time_s, ev.kind, strict=True):
            if kind == "heel_strike":
                start = float(t)
            elif kind == "toe_off" and not start >= t:
                out.append([s, start, float(t), not math.isnan(start)])
                start = math.nan
        if not math.isnan(start):
            out.append([s, start, math.nan, False])
    if any(not st[3] for st in out):
        full = [e - b for _, b, e, ok in out if ok]
        if not full:
            raise InvalidInput("no complete stance (heel strike → toe off) to time the ones "
                               "cut by the recording's edges", source="render_pressure",
                               field="events")
        mean = float(np.mean(full))
        for st in out:
            st[1] = st[2] - mean if math.isnan(st[1]) else st[1]
            st[2] = st[1] + mean if math.isnan(st[2]) else st[2]
    return sorted(out, key=lambda st: st[1])


def double_supports(stances: list[list]) -> list[tuple[float, float, int, int]]:
    """``(start_s, end_s, leading foot, trailing foot)`` (0 = L, 1 = R) of each overlap."""
    out = []
    for _, a0, a1, _ in (st for st in stances if st[0] == "L"):
        for _, b0, b1, _ in (st for st in stances if st[0] == "R"):
            if min(a1, b1) > max(a0, b0):
                out.append((max(a0, b0), min(a1, b1), *((0, 1) if a0 > b0 else (1, 0))))
    return sorted(out)


def foot_forces(times: np.ndarray, stances: list[list], ds: list[tuple], bw: float,
                 swing: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertical force of each foot ``(frames, 2)`` and its stance index (−1: swing)."""
    c = np.array([(a + b) / 2 for a, b, _, _ in ds])
    starts = np.sort([st[1] for st in stances])
    period = (float(np.median(np.diff(c))) if len(c) >= 2 else
              float(np.median(np.diff(starts))) if len(starts) >= 2 else 0.55)
    c = c if len(c) else times[:1]
    n0 = max(math.ceil((c[0] - times[0]) / period), 0) + 1
    n1 = max(math.ceil((times[-1] - c[-1]) / period), 0) + 1
    knots = np.concatenate([c[0] - period * np.arange(n0, 0, -1), c,
                            c[-1] + period * np.arange(1, n1 + 1)])
    psi = np.interp(times, knots, np.arange(len(knots), dtype=float))   # step phase
    share = np.zeros((len(times), 2))
    active = np.full((len(times), 2), -1)
    for k, (side, start, end, _) in enumerate(stances):
        m = (times >= start) & (times <= end)
        share[m, "LR".index(side)] = 1.0
        active[m, "LR".index(side)] = k
    for t0, t1, lead, trail in ds:
        m = (times >= t0) & (times <= t1)
        share[m, lead] = _smoothstep(times[m], t0, t1)
        share[m, trail] = 1.0 - share[m, lead]
    return share * (bw * (1.0 + swing * np.cos(2 * np.pi * psi)))[:, None], active


def stance_anchors(motion: Motion, stances: list[list], planted: dict[str, float]
             ) -> list[tuple[np.ndarray, np.ndarray] | None]:
    """Lab ``(x, y)`` of the planted heel and M of each stance (None: no frames in it).

    A point never planted within the recording (a stance cut by its start or end) is
    placed from the other by the heel→M vector of the same foot's nearest stance that
    has both, or failing that by the stance's own mean heel→M vector.
    """
    t = motion.times_s
    found: list[dict | None] = []
    for side, start, end, _ in stances:
        during = (t >= start) & (t <= end)
        if not during.any():
            found.append(None)
            continue
        pts = {p: motion[f"{p}_{side.lower()}"][during] for p in ("heel", "toe")}
        xy = {}
        for p, xyz in pts.items():
            down = xyz[:, 2] <= planted[f"{p}_{side.lower()}"] + PLANTED_M
            xy[p] = np.nanmedian(xyz[down, :2], axis=0) if down.any() else None
        vec = np.nanmean(pts["toe"][:, :2] - pts["heel"][:, :2], axis=0)
        xy["vec"] = vec / np.hypot(*vec) * np.nanmedian(np.linalg.norm(pts["toe"] - pts["heel"],
                                                                       axis=1))
        xy["heel_any"] = np.nanmedian(pts["heel"][:, :2], axis=0)
        found.append(xy)
    full = [k for k, f in enumerate(found)
            if f is not None and f["heel"] is not None and f["toe"] is not None]
    out: list[tuple[np.ndarray, np.ndarray] | None] = []
    for k, f in enumerate(found):
        if f is None or k in full:
            out.append(None if f is None else (f["heel"], f["toe"]))
            continue
        same = [i for i in full if stances[i][0] == stances[k][0]]
        vec = f["vec"]
        if same:
            near = found[min(same, key=lambda i: abs(i - k))]
            vec = near["toe"] - near["heel"]
        if f["toe"] is not None:
            out.append((f["toe"] - vec, f["toe"]))
        else:
            heel = f["heel"] if f["heel"] is not None else f["heel_any"]
            out.append((heel, heel + vec))
    return out


def load_shares(s: np.ndarray, c_heel: np.ndarray, c_m: np.ndarray) -> np.ndarray:
    """Load fractions of heel, midfoot, forefoot and toes over a stance, ``(frames, 4)``.

    The forefoot takes over from the heel as the stance phase ``s`` goes 0.15 → 0.65,
    the toes take up to a quarter of it towards toe off, the midfoot some while heel and
    M (contacts ``c_heel``, ``c_m`` in [0, 1]) are both down.  A lifted point carries
    nothing; where neither is down (or contact is unknown) the phase alone decides.
    """
    f = _smoothstep(s, 0.15, 0.65)
    toe = 0.25 * _smoothstep(s, 0.6, 1.0)
    raw = np.stack([c_heel * (1 - f), 0.15 * np.fmin(c_heel, c_m), c_m * f * (1 - toe),
                    c_m * f * toe], axis=-1)
    by_phase = np.stack([1 - f, np.zeros_like(f), f * (1 - toe), f * toe], axis=-1)
    total = raw.sum(axis=-1, keepdims=True)
    ok = np.isfinite(total) & (total > 1e-6)
    return np.where(ok, raw / np.where(ok, total, 1.0), by_phase)


class FootModel:
    """A footprint: outline, four load components of 1 N each, their COPs and regions.

    Foot coordinates: ``u`` from the heel along the foot, ``v`` to its left, metres.
    """

    def __init__(self, side: str, heel_xy: np.ndarray, m_xy: np.ndarray) -> None:
        dist = float(np.hypot(*(m_xy - heel_xy)))
        if not dist > 0.02:
            raise InvalidInput(f"the {side} heel and M points are {dist * 1e3:.1f} mm apart "
                               "on the floor", source="render_pressure",
                               field=f"toe_{side.lower()}")
        self.side, self.heel, self.dir = side, heel_xy, (m_xy - heel_xy) / dist
        self.left = np.array([-self.dir[1], self.dir[0]])
        self.L = dist / BALL_FRACTION
        h, pad = self.L / 200, 5 * _EDGE_M
        u, v = np.meshgrid(np.arange(-pad, self.L + pad, h),
                           np.arange(-0.22 * self.L - pad, 0.22 * self.L + pad, h), indexing="ij")
        self._grid = (u, v, h * h)
        self._mass = self._kernels(u, v, mixed=False).sum(axis=(1, 2)) * h * h
        G = self._kernels(u, v)
        total = G.sum(axis=(1, 2))
        cu, cv = ((G * w).sum(axis=(1, 2)) / total for w in (u, v))
        self.cop = heel_xy + cu[:, None] * self.dir + cv[:, None] * self.left     # (4, 2)
        band = np.searchsorted(_REGION_EDGES * self.L, u, side="right")
        self.region = np.stack([(G * (band == r)).sum(axis=(1, 2)) for r in range(3)],
                               axis=1) / total[:, None]                          # (4, 3)

    def _edges(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Left and right edges of the outline at ``u``: ``v`` bounds, metres."""
        uL = np.clip(u / self.L, 0.0, 1.0)
        lat, med = (np.interp(uL, _PROFILE[0], _PROFILE[i]) * self.L for i in (1, 2))
        return (med, -lat) if self.side == "R" else (lat, -med)  # medial: a right foot's left

    def outline_weight(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The soft outline, 1 inside and 0 outside, at foot coordinates."""
        def inside(x: np.ndarray) -> np.ndarray:
            return 0.5 * (1.0 + np.tanh(x / (2 * _EDGE_M)))

        left, right = self._edges(u)
        return inside(u) * inside(self.L - u) * inside(left - v) * inside(v - right)

    def _kernels(self, u: np.ndarray, v: np.ndarray, *, mixed: bool = True) -> np.ndarray:
        """The load components ``(4, ...)`` in 1/m² (``mixed=False``: each raw kernel)."""
        L, S = self.L, self.outline_weight(u, v)
        sgn = 1.0 if self.side == "R" else -1.0
        G = np.zeros((4 if mixed else len(_KERNELS),) + np.shape(u))
        for i, (comp, w, cu, cv, su, sv) in enumerate(_KERNELS):
            z2 = ((u - cu * L) / (su * L)) ** 2
            if sv:
                z2 = z2 + ((v - sgn * cv * L) / (sv * L)) ** 2
            g = np.exp(-0.5 * z2) * S
            if mixed:
                G[comp] += w / self._mass[i] * g
            else:
                G[i] = g
        return G

    def density(self, xy: np.ndarray) -> np.ndarray:
        """The load components at walkway points ``(..., 2)``: ``(4, ...)``, 1/m²."""
        rel = np.asarray(xy, float) - self.heel
        return self._kernels(rel @ self.dir, rel @ self.left)

    def outline(self, n: int = 41) -> np.ndarray:
        """Footprint polygon in walkway coordinates, ``(2 n, 2)``."""
        u = np.linspace(0.0, self.L, n)
        left, right = self._edges(u)
        uu, vv = np.r_[u, u[::-1]], np.r_[left, right[::-1]]
        return self.heel + uu[:, None] * self.dir + vv[:, None] * self.left

    def coverage(self, walkway: SensorGrid) -> float:
        """Fraction of the footprint's area on the sensors."""
        u, v, _ = self._grid
        S = self.outline_weight(u, v)
        xy = self.heel + u[..., None] * self.dir + v[..., None] * self.left
        return float((S * walkway.on_sensors(xy)).sum() / S.sum())

    def cells(self, walkway: SensorGrid, supersample: int) -> tuple[np.ndarray, np.ndarray]:
        """Flat indices of the sensors under the footprint, ``(n,)``, and their mean
        load components, ``(4, n)`` in 1/m²."""
        poly, p = self.outline(), walkway.pitch_m
        off = np.asarray(walkway.sensing_offset_m)
        lo = np.maximum(np.floor((poly.min(axis=0) - off) / p).astype(int) - 1, 0)
        hi = np.minimum(np.floor((poly.max(axis=0) - off) / p).astype(int) + 2,
                        [walkway.rows, walkway.cols])
        rr, cc = (a.ravel() for a in np.meshgrid(np.arange(lo[0], hi[0]),
                                                 np.arange(lo[1], hi[1]), indexing="ij"))
        sub = ((np.arange(supersample) + 0.5) / supersample - 0.5) * p
        d = np.stack(np.meshgrid(sub, sub, indexing="ij"), axis=-1).reshape(-1, 2)
        centres = off + (np.stack([rr, cc], axis=-1) + 0.5) * p
        return rr * walkway.cols + cc, self.density(centres[:, None] + d).mean(axis=-1)
