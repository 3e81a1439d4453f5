"""Gait events (heel strikes, toe offs, and other marked instants)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitscope.data.validate import frozen_array, set_frozen
from gaitscope.errors import InvalidInput

__all__ = ["Events", "EVENT_KINDS", "SIDES"]

EVENT_KINDS = ("heel_strike", "toe_off", "general")
"""Allowed event kinds; ``general`` is any other marked instant (C3D 'General' events)."""
SIDES = ("L", "R", "")
"""Allowed sides; ``""`` for an event of no side."""


@dataclass(frozen=True, eq=False)
class Events:
    """A time-sorted list of events.

    Parameters
    ----------
    time_s
        Shape ``(n,)``, seconds on the clock of the trial's ``Motion``; finite.
    side
        Shape ``(n,)``: ``"L"``, ``"R"`` or ``""``.
    kind
        Shape ``(n,)``: one of :data:`EVENT_KINDS`.
    label
        Shape ``(n,)``: the original label (e.g. ``"Foot Strike"``), kept for writers.
        Defaults to ``kind``.

    The events are sorted by time on construction (stable, so ties keep their order).
    """

    time_s: np.ndarray
    side: np.ndarray
    kind: np.ndarray
    label: np.ndarray | None = None

    def __post_init__(self) -> None:
        owner = "Events"
        t = frozen_array(self.time_s, owner, "time_s", ndim=1)
        if np.isnan(t).any():
            raise InvalidInput("event times must be finite", source=owner, field="time_s")
        side = np.array(self.side, dtype=object).reshape(-1)
        kind = np.array(self.kind, dtype=object).reshape(-1)
        label = (kind.copy() if self.label is None
                 else np.array(self.label, dtype=object).reshape(-1))
        for field, arr in (("side", side), ("kind", kind), ("label", label)):
            if arr.shape != t.shape:
                raise InvalidInput(f"expected {t.shape[0]} entries (one per time), "
                                   f"got {arr.shape[0]}", source=owner, field=field)
        bad = [s for s in side if s not in SIDES]
        if bad:
            raise InvalidInput(f"must be 'L', 'R' or '', got {bad[0]!r}", source=owner,
                               field="side")
        bad = [k for k in kind if k not in EVENT_KINDS]
        if bad:
            raise InvalidInput(f"must be one of {EVENT_KINDS}, got {bad[0]!r}",
                               source=owner, field="kind")
        order = np.argsort(t, kind="stable")
        for name, arr in (("time_s", t), ("side", side), ("kind", kind), ("label", label)):
            arr = np.array(arr[order])
            arr.setflags(write=False)
            set_frozen(self, name, arr)

    @classmethod
    def empty(cls) -> Events:
        return cls(np.zeros(0), np.zeros(0, dtype=object), np.zeros(0, dtype=object))

    def __len__(self) -> int:
        return self.time_s.shape[0]

    def __repr__(self) -> str:
        counts = ", ".join(f"{k}={int((self.kind == k).sum())}" for k in EVENT_KINDS
                           if (self.kind == k).any())
        return f"Events({len(self)}: {counts or 'none'})"

    def mask(self, *, side: str | None = None, kind: str | None = None) -> np.ndarray:
        """Boolean mask of the events of ``side`` and/or ``kind``."""
        m = np.ones(len(self), dtype=bool)
        if side is not None:
            m &= self.side == side
        if kind is not None:
            m &= self.kind == kind
        return m

    def times(self, *, side: str | None = None, kind: str | None = None) -> np.ndarray:
        """Times of the events of ``side`` and/or ``kind``, sorted, seconds."""
        return self.time_s[self.mask(side=side, kind=kind)]

    def select(self, *, side: str | None = None, kind: str | None = None) -> Events:
        """The events of ``side`` and/or ``kind``."""
        m = self.mask(side=side, kind=kind)
        return Events(self.time_s[m], self.side[m], self.kind[m], self.label[m])

    def shifted(self, dt_s: float) -> Events:
        """The same events ``dt_s`` seconds later."""
        return Events(self.time_s + dt_s, self.side, self.kind, self.label)
