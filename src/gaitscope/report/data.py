"""Reading a result folder into what the report shows.

A result folder is what one of the jobs wrote (module notes of
:mod:`gaitscope.report`): the analysis core (``parameters.json``, ``cycles_L.csv``,
``cycles_R.csv``, ``events.csv``, ``analysis.c3d``), with, beside it, the motion
capture's ``reconstruction.json`` and ``trial.c3d``, the RGB-D job's ``rgbd.json``,
``quality.json`` and ``joints.c3d``, or the walkway's ``bones.json``.  A folder with
none of these but sub-folders that have them is a *session*.

Files that are there must be readable: a corrupt one raises
:class:`~gaitscope.errors.InvalidInput` naming the file and the field.  Files that are
missing leave their part ``None`` (the report says "not available").
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["ReportData", "load_result", "find_trials", "MARKER_FILES", "RESULT_FILES"]

RESULT_FILES = ("parameters.json", "bones.json", "rgbd.json", "reconstruction.json")
"""Any of these makes a folder one trial's result folder."""
MARKER_FILES = ("joints.c3d", "trial.c3d", "analysis.c3d")
"""3D trajectory files, in order of preference (the reconstruction before the analysis)."""


@dataclass
class ReportData:
    """One trial's results, as read from its folder.

    Attributes
    ----------
    path
        The result folder.
    name
        Its name (the trial's name in the report).
    setup
        ``"walkway"`` (seed 000), ``"rgbd"`` (seed 001), ``"mocap"`` (camera rig) or
        ``"analysis"`` (the analysis core alone).
    analysis
        ``parameters.json`` (model, parameters, gps_deg, gvs_deg, n_cycles …) or None.
    cycles
        Side → ``(cycles (n, points, angles) degrees, angle names)``.
    events
        ``(time_s (n,), side (n,), kind (n,))`` from ``events.csv``, or None.
    motion
        The trial's points (:class:`~gaitscope.data.Motion`, metres) or None.
    subject
        The :class:`~gaitscope.data.Subject` stored in the C3D, or None.
    marker_file
        The C3D the motion came from.
    reconstruction, rgbd, quality, bones
        ``reconstruction.json``, ``rgbd.json``, ``quality.json``, ``bones.json`` (plain
        data) or None.
    files
        The files found, relative to ``path``.
    """

    path: Path
    name: str
    setup: str
    analysis: dict[str, Any] | None = None
    cycles: dict[str, tuple[np.ndarray, tuple[str, ...]]] = field(default_factory=dict)
    events: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    motion: Any = None
    subject: Any = None
    marker_file: Path | None = None
    reconstruction: dict[str, Any] | None = None
    rgbd: dict[str, Any] | None = None
    quality: dict[str, Any] | None = None
    bones: dict[str, Any] | None = None
    files: list[str] = field(default_factory=list)

    @property
    def parameters(self) -> dict[str, float]:
        """``parameters.json``'s spatiotemporal parameters (empty when not available)."""
        return dict((self.analysis or {}).get("parameters") or {})

    def toe_off_pct(self, side: str) -> np.ndarray:
        """Toe off of ``side`` in % of each of its cycles ``(cycles,)`` (from the events).

        A cycle runs from a heel strike of ``side`` to the next; its toe off is the first
        toe off of that side between them.  Empty when there are no events.
        """
        if self.events is None:
            return np.zeros(0)
        t, s, k = self.events
        hs = np.sort(t[(s == side) & (k == "heel_strike")])
        to = np.sort(t[(s == side) & (k == "toe_off")])
        if len(hs) < 2 or not len(to):
            return np.zeros(0)
        start, end = hs[:-1], hs[1:]
        i = np.searchsorted(to, start, side="right")
        ok = i < len(to)
        t_off = np.where(ok, to[np.minimum(i, len(to) - 1)], np.nan)
        ok &= t_off < end
        return (100.0 * (t_off - start) / (end - start))[ok]


def _json(path: Path, required: tuple[str, ...] = ()) -> dict[str, Any]:
    from gaitscope.io.files import reading

    with reading(path, "JSON"):
        doc = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(doc, dict):
        raise InvalidInput(f"expected a JSON object, got {type(doc).__name__}", source=path)
    for key in required:
        if key not in doc:
            raise InvalidInput("missing", source=path, field=key)
    return doc


def _check_numbers(doc: dict, key: str, path: Path, prefix: str = "") -> None:
    """``doc[key]``, when there, must be ``{name: number or null}``."""
    value = doc.get(key)
    if value is None:
        return
    where = f"{prefix}{key}"
    if not isinstance(value, dict):
        raise InvalidInput(f"expected an object of numbers, got {type(value).__name__}",
                           source=path, field=where)
    for k, v in value.items():
        if v is not None and not _is_number(v):
            raise InvalidInput(f"expected a number, got {v!r}", source=path, field=f"{where}.{k}")


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _check_list(doc: dict, key: str, path: Path, length: int | None = None) -> None:
    """``doc[key]``, when there, must be a list of numbers (or null), or of such lists of
    ``length`` (e.g. 3 for ``[x, y, z]`` rows)."""
    value = doc.get(key)
    if value is None:
        return
    what = "numbers" if length is None else f"[{length} numbers] rows"
    if not isinstance(value, list):
        raise InvalidInput(f"expected a list of {what}, got {type(value).__name__}",
                           source=path, field=key)
    for i, v in enumerate(value):
        items = [v] if length is None else v
        ok = length is None or (isinstance(v, list) and len(v) == length)
        if not ok or not all(x is None or _is_number(x) for x in items):
            raise InvalidInput(f"expected {what}, got {v!r}", source=path, field=f"{key}[{i}]")


def _analysis(path: Path) -> dict[str, Any]:
    doc = _json(path, ("parameters",))
    for key in ("parameters", "gps_deg", "event_check", "gaps_filled"):
        _check_numbers(doc, key, path)
    gvs = doc.get("gvs_deg") or {}
    if not isinstance(gvs, dict):
        raise InvalidInput("expected side → {variable: degrees}", source=path, field="gvs_deg")
    for side in gvs:
        _check_numbers(gvs, side, path, prefix="gvs_deg.")
    bones = doc.get("bone_lengths_m") or {}
    if not isinstance(bones, dict):
        raise InvalidInput("expected segment → [mean, sd] metres", source=path,
                           field="bone_lengths_m")
    for name, v in bones.items():
        items = v if isinstance(v, list) else [v]
        if len(items) > 2 or not all(x is None or _is_number(x) for x in items):
            raise InvalidInput(f"expected [mean, sd] metres, got {v!r}", source=path,
                               field=f"bone_lengths_m.{name}")
    return doc


def _cycles(path: Path) -> tuple[np.ndarray, tuple[str, ...]]:
    """``cycles_<side>.csv`` (:func:`gaitscope.pipelines.analyze.write_analysis`) →
    ``(cycles, points, angles)`` degrees and the angle names.

    The rows must be the full grid: cycle ``0 … n−1``, each with percent ``0 … m−1``
    in order (101 points: every 1 % of the cycle).
    """
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInput(f"cannot read ({exc})", source=path) from None
    if not rows or rows[0][:2] != ["cycle", "percent"]:
        raise InvalidInput("expected a header 'cycle,percent,<angles>'", source=path,
                           field="header")
    names = tuple(rows[0][2:])
    try:
        a = np.array([[float(v) for v in r] for r in rows[1:]], dtype=float).reshape(
            -1, len(names) + 2)
    except ValueError as exc:
        raise InvalidInput(f"expected {len(names) + 2} numbers in every row ({exc})",
                           source=path, field="rows") from None
    if not len(a):
        return np.zeros((0, 101, len(names))), names
    index = a[:, :2]
    if not np.isfinite(index).all() or (index < 0).any() or (index != np.round(index)).any():
        raise InvalidInput("expected whole numbers ≥ 0 in 'cycle' and 'percent'",
                           source=path, field="cycle")
    n_cyc, n_pts = int(index[:, 0].max()) + 1, int(index[:, 1].max()) + 1
    grid_cycle = np.repeat(np.arange(n_cyc), n_pts)
    grid_pct = np.tile(np.arange(n_pts), n_cyc)
    if n_cyc * n_pts != len(a) or (index[:, 0] != grid_cycle).any():
        raise InvalidInput(f"{len(a)} rows are not {n_cyc} cycles × {n_pts} points in order",
                           source=path, field="cycle")
    if (index[:, 1] != grid_pct).any():
        raise InvalidInput(f"expected percent 0 … {n_pts - 1} in order within each cycle",
                           source=path, field="percent")
    return a[:, 2:].reshape(n_cyc, n_pts, len(names)), names


_EVENT_COLUMNS = ("time_s", "side", "kind")


def _events(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``events.csv`` → ``(time_s (n,), side (n,), kind (n,))``."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames or []
            rows = list(reader)
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInput(f"cannot read ({exc})", source=path) from None
    missing = [c for c in _EVENT_COLUMNS if c not in header]
    if missing:
        raise InvalidInput(f"expected columns {', '.join(_EVENT_COLUMNS)}; missing "
                           f"{', '.join(missing)}", source=path, field=missing[0])
    for i, r in enumerate(rows):
        if any(r[c] is None for c in _EVENT_COLUMNS):
            raise InvalidInput(f"row {i + 2} has fewer than {len(_EVENT_COLUMNS)} values",
                               source=path, field="rows")
    try:
        t = np.array([float(r["time_s"]) for r in rows], dtype=float)
    except ValueError as exc:
        raise InvalidInput(f"expected a number in every row ({exc})", source=path,
                           field="time_s") from None
    if not np.isfinite(t).all():
        raise InvalidInput("expected finite times", source=path, field="time_s")
    side = np.array([r["side"] for r in rows], dtype=object)
    kind = np.array([r["kind"] for r in rows], dtype=object)
    return t, side, kind


def _setup(found: set[str]) -> str:
    if "bones.json" in found:
        return "walkway"
    if "rgbd.json" in found:
        return "rgbd"
    if "reconstruction.json" in found:
        return "mocap"
    return "analysis"


def is_result_dir(path: Path) -> bool:
    """Whether ``path`` holds one trial's results (any of :data:`RESULT_FILES`)."""
    return any((path / f).is_file() for f in RESULT_FILES)


def find_trials(path: str | os.PathLike[str]) -> list[Path]:
    """The trial result folders of ``path``, in name order.

    Parameters
    ----------
    path
        One trial's result folder (returned alone), or a session: its sub-folders
        holding results, else their sub-folders (two levels deep).

    Returns
    -------
    list of Path

    Raises
    ------
    InvalidInput
        When ``path`` is no folder or holds no gaitscope results.
    """
    root = Path(path)
    if not root.is_dir():
        raise InvalidInput("result folder does not exist", source=root)
    if is_result_dir(root):
        return [root]
    found = sorted(p for p in root.glob("*/") if is_result_dir(p))
    if not found:
        found = sorted(p for p in root.glob("*/*/") if is_result_dir(p))
    if not found:
        raise InvalidInput(f"no gaitscope results (any of {', '.join(RESULT_FILES)})",
                           source=root, field="files")
    return found


def load_result(path: str | os.PathLike[str], *, name: str | None = None,
                read_motion: bool = True) -> ReportData:
    """Read one trial's result folder.

    Parameters
    ----------
    path
        The folder (see the module notes for its files).
    name
        The trial's name in the report (default: the folder's name).
    read_motion
        Read the 3D trajectories (coverage, stick figures); off for a quick look.

    Raises
    ------
    InvalidInput
        Naming the file (and field) that is corrupt, or the folder when it holds no
        results.
    """
    root = Path(path)
    if not root.is_dir() or not is_result_dir(root):
        raise InvalidInput(f"not a gaitscope result folder (none of {', '.join(RESULT_FILES)})",
                           source=root, field="files")
    found = {p.name for p in root.iterdir() if p.is_file()}
    data = ReportData(root, name or root.resolve().name, _setup(found),
                      files=sorted(found))
    if "parameters.json" in found:
        data.analysis = _analysis(root / "parameters.json")
    for side in "LR":
        if f"cycles_{side}.csv" in found:
            data.cycles[side] = _cycles(root / f"cycles_{side}.csv")
    if "events.csv" in found:
        data.events = _events(root / "events.csv")
    if "reconstruction.json" in found:
        data.reconstruction = _json(root / "reconstruction.json")
        _check_numbers(data.reconstruction, "coverage_pct", root / "reconstruction.json")
        _check_list(data.reconstruction, "offsets_ms", root / "reconstruction.json")
    if "rgbd.json" in found:
        data.rgbd = _json(root / "rgbd.json", ("camera_path_m",))
        _check_list(data.rgbd, "camera_path_m", root / "rgbd.json", length=3)
    if "quality.json" in found:
        data.quality = _json(root / "quality.json")
        for key in ("depth_valid_pct", "coverage_pct", "gaps_filled"):
            _check_numbers(data.quality, key, root / "quality.json")
    if "bones.json" in found:
        data.bones = _json(root / "bones.json")
        for key in ("bone_lengths_mm_paper", "bone_lengths_mm_least_squares",
                    "bone_lengths_sd_mm_least_squares"):
            _check_numbers(data.bones, key, root / "bones.json")
        _check_list(data.bones, "gammas", root / "bones.json")
        if not isinstance(data.bones.get("steps") or [], list):
            raise InvalidInput("expected a list of steps", source=root / "bones.json",
                               field="steps")
    if read_motion:
        for fname in MARKER_FILES:
            if fname in found:
                from gaitscope import io
                from gaitscope.data import Trial

                trial = io.read(root / fname)
                if isinstance(trial, Trial):
                    data.motion, data.subject = trial.motion, trial.subject
                    data.marker_file = root / fname
                break
    return data
