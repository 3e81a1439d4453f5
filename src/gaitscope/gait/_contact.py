"""Gait events from a contact signal: per-foot force or pressure footprints."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from gaitscope.data.pressure import Pressure
from gaitscope.data.trial import Trial
from gaitscope.errors import InvalidInput
from gaitscope.filters import true_runs
from gaitscope.gait._signals import (
    SIDES_LR,
    _events,
    _motion_of,
)


@dataclass(frozen=True)
class _Contact:
    start_s: float
    end_s: float
    side: str


class ContactEvents:
    """Heel strike and toe off as the start and end of foot contact.

    Parameters
    ----------
    threshold_n
        A foot is in contact while its vertical force exceeds this, newtons.  For a
        pressure walkway a sensel is loaded above ``threshold_kpa``.
    threshold_kpa
        Sensel threshold for pressure data, kPa.
    min_contact_s
        Contacts shorter than this are ignored (noise).
    skip_partial
        Ignore footprints that touch the edge of the sensing area (only part of the
        foot is on it, so its contact times are not the foot's).

    Attributes
    ----------
    events_ : Events
        Heel strikes (contact onsets) and toe offs (contact ends).  Contacts that are
        already loaded in the first frame or still loaded in the last give only the
        event that is observed.
    contacts_ : list
        One record per contact with ``start_s``, ``end_s`` (NaN where unobserved) and
        ``side``.  A pressure contact starts midway between its last unloaded and
        first loaded frame and ends midway between its last loaded and first
        unloaded frame; a force contact is timed at the interpolated threshold
        crossing.
    """

    def __init__(self, *, threshold_n: float = 20.0, threshold_kpa: float = 1.0,
                 min_contact_s: float = 0.1, skip_partial: bool = True) -> None:
        self.skip_partial = skip_partial
        self.threshold_n = threshold_n
        self.threshold_kpa = threshold_kpa
        self.min_contact_s = min_contact_s

    def detect(self, data: Trial | Pressure | Mapping[str, np.ndarray], *,
               rate_hz: float | None = None, t0_s: float = 0.0) -> ContactEvents:
        """Detect contacts; returns ``self``.

        Parameters
        ----------
        data
            A :class:`Pressure` (footprints: connected loaded regions in
            frames × rows × cols; side from the lower heel of ``trial.motion`` at the
            onset when a Trial is given, else from the footprint's side of the walk
            line, taking +col as the walker's left when walking towards +row); a Trial
            with ``pressure``; or a mapping ``{"L": force_n, "R": force_n}`` of
            per-foot vertical forces, each ``(samples,)`` newtons.
        rate_hz, t0_s
            Sampling rate and first-sample time; required (rate) for forces.
        """
        if isinstance(data, Mapping):
            if rate_hz is None:
                raise InvalidInput("per-foot forces need rate_hz", source="ContactEvents",
                                   field="rate_hz")
            contacts = []
            for s, f in data.items():
                if s not in SIDES_LR:
                    raise InvalidInput(f"sides must be 'L'/'R', got {s!r}",
                                       source="ContactEvents", field="data")
                contacts += self._from_force(np.asarray(f, float), s, rate_hz, t0_s)
        else:
            trial = data if isinstance(data, Trial) else None
            pressure = data.pressure if isinstance(data, Trial) else data
            if not isinstance(pressure, Pressure):
                raise InvalidInput("expected a Pressure, a Trial with pressure, or per-foot "
                                   f"forces; got {type(data).__name__}",
                                   source="ContactEvents", field="data")
            contacts = self._from_pressure(pressure, trial)
        times: dict[tuple[str, str], list[float]] = {(s, k): [] for s in SIDES_LR
                                                     for k in ("heel_strike", "toe_off")}
        for c in contacts:
            if np.isfinite(c.start_s):
                times[(c.side, "heel_strike")].append(c.start_s)
            if np.isfinite(c.end_s):
                times[(c.side, "toe_off")].append(c.end_s)
        self.contacts_ = contacts
        self.events_ = _events({k: np.asarray(v) for k, v in times.items()})
        return self

    def _from_force(self, f: np.ndarray, side: str, rate: float, t0: float) -> list[_Contact]:
        on = np.nan_to_num(f, nan=0.0) > self.threshold_n
        out = []
        for a, b in zip(*true_runs(on), strict=True):
            if (b - a) / rate < self.min_contact_s:
                continue
            # sub-sample crossing by linear interpolation of the force
            ta = np.nan if a == 0 else a - 1 + _cross(f[a - 1], f[a], self.threshold_n)
            tb = np.nan if b == len(on) else b - 1 + _cross(f[b - 1], f[b], self.threshold_n)
            out.append(_Contact(t0 + ta / rate, t0 + tb / rate, side))
        return out

    def _from_pressure(self, p: Pressure, trial: Trial | None) -> list[_Contact]:
        from scipy import ndimage  # slow to import (~0.5 s): on use

        loaded = np.nan_to_num(p.kpa, nan=0.0) > self.threshold_kpa
        labels, n = ndimage.label(loaded, structure=np.ones((3, 3, 3), bool))
        if n == 0:
            return []
        objs = ndimage.find_objects(labels)
        heading = 1.0
        prints = []
        for k, sl in enumerate(objs, start=1):
            a, b = sl[0].start, sl[0].stop
            if (b - a) / p.rate_hz < self.min_contact_s:
                continue
            if self.skip_partial and (sl[1].start == 0 or sl[1].stop == p.shape[0]
                                      or sl[2].start == 0 or sl[2].stop == p.shape[1]):
                continue
            _, rr, cc = np.nonzero(labels[sl] == k)
            prints.append((a, b, rr.mean() + sl[1].start, cc.mean() + sl[2].start))
        if len(prints) >= 2:
            order = sorted(prints)
            heading = np.sign(order[-1][2] - order[0][2]) or 1.0
        rows_c = np.array([q[2] for q in prints])
        cols_c = np.array([q[3] for q in prints])
        if len(prints) >= 3 and np.ptp(rows_c) > 0:
            walk_line = np.polyval(np.polyfit(rows_c, cols_c, 1), rows_c)
        else:
            walk_line = np.full(len(prints), cols_c.mean() if len(prints) else 0.0)
        heel_z = None
        if trial is not None and "heel_l" in (m := _motion_of(trial, "ContactEvents")) \
                and "heel_r" in m:
            heel_z = (m, m["heel_l"][:, 2], m["heel_r"][:, 2])
        out = []
        t = p.t0_s + np.arange(p.n_frames + 1) / p.rate_hz
        for (a, b, _, col), mid_col in zip(prints, walk_line, strict=True):
            side = "L" if (col - mid_col) * heading > 0 else "R"
            if heel_z is not None:  # the foot landing is the lower heel at the onset
                m, zl, zr = heel_z
                i = int(np.clip(round((t[a] - m.t0_s) * m.rate_hz), 0, m.n_frames - 1))
                if np.isfinite(zl[i]) and np.isfinite(zr[i]):
                    side = "L" if zl[i] < zr[i] else "R"
            start = np.nan if a == 0 else t[a] - 0.5 / p.rate_hz
            end = np.nan if b == p.n_frames else t[b] - 0.5 / p.rate_hz
            out.append(_Contact(start, end, side))
        return out


def _cross(f0: float, f1: float, level: float) -> float:
    """Fraction in [0, 1] of the way from ``f0`` to ``f1`` where ``level`` is crossed."""
    d = f1 - f0
    if not np.isfinite(d) or d == 0:
        return 0.5
    return float(np.clip((level - f0) / d, 0.0, 1.0))


# --- evaluation -----------------------------------------------------------------------
