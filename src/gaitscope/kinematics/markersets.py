"""Marker sets: the names other labs give the markers the Plug-in-Gait model needs.

The model (:mod:`gaitscope.kinematics.pig`) reads Plug-in Gait labels.  A marker set
maps each of them (a *target*: ``LASI``, ``LKNE``, ``LKNM`` …, and ``hip_l`` /
``hip_r`` for hip centres a file holds) onto a file's labels.  Built in
(:data:`MARKER_SETS`):

- ``pig`` — Vicon Plug-in Gait (and gaitscope's canonical names, ``knee_lat_l`` …);
- ``helen_hayes`` — Helen Hayes as Motion Analysis (Cortex) names it (``R.ASIS``,
  ``V.Sacral``, ``R.Thigh``, ``R.Knee``, ``R.Shank``, ``R.Ankle``, ``R.Heel``,
  ``R.Toe``);
- ``opensim`` — OpenSim's gait2354 / gait2392 example (``R.ASIS``, ``V.Sacral``,
  ``R.Knee.Lat/Med``, ``R.Ankle.Lat/Med``, ``R.Heel``, the toe as the mid-point of
  ``R.Toe.Med`` and ``R.Toe.Lat``, thigh and shank clusters ``R.Thigh.Upper/Front/Rear``,
  ``R.Shank.Upper/Front/Rear``);
- ``opencap`` — OpenCap's augmented markers (``r.ASIS_study``, ``r_knee_study``,
  ``r_mknee_study``, ``r_ankle_study``, ``r_mankle_study``, ``r_calc_study``,
  ``r_toe_study``, its hip centres ``RHJC_study``, clusters ``r_thigh1-3_study``,
  ``r_sh1-3_study``);
- ``qualisys`` — Qualisys' sports / animation marker set (``WaistLFront``,
  ``LKneeOut``, ``LKneeIn``, ``LAnkleOut``, ``LHeelBack``, ``LForefoot2`` …, with or
  without a ``Q_`` prefix);
- ``ior`` — the IOR gait protocol's anatomical names (Leardini et al. 2007, Qualisys'
  gait models: ``L_IAS``, ``L_IPS``, ``L_FLE``, ``L_FME``, ``L_FAL``, ``L_TAM``,
  ``L_FCC``, ``L_FM2``).

Labels match whatever their case, and also behind a prefix ending in ``:`` or ``_``
(``Q_WaistLFront``, ``Bob:LASI``).  A candidate ``A+B`` is the mid-point of ``A`` and
``B``.  Knee markers a walk lacks are rebuilt from the static trial through the
thigh's cluster, ankle markers through the shank's (:mod:`gaitscope.kinematics.
clusters`).

The model runs when the set gives, for the pelvis, LASI, RASI and SACR or both PSIs,
and per side KNE, ANK, HEE, TOE with THI or the medial KNM, and TIB or the medial MED
(:data:`REQUIRED`).  :func:`fit_marker_set` chooses the built-in set that gives all of
it with the most markers (or checks the one given, e.g. from ``--markers map.toml``,
:func:`read_marker_set`), and :meth:`MarkerSetFit.error` lists what is missing.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitscope.data.motion import Motion
from gaitscope.data.trial import Trial
from gaitscope.errors import InvalidInput
from gaitscope.kinematics.clusters import rebuild_markers
from gaitscope.kinematics.frames import z_up
from gaitscope.skeleton import PIG_MARKERS

__all__ = ["MarkerSet", "MarkerSetFit", "MARKER_SETS", "TARGETS", "REQUIRED",
           "fit_marker_set", "apply_marker_set", "read_marker_set"]

_STEMS = ("ASI", "PSI", "THI", "KNE", "KNM", "TIB", "ANK", "MED", "HEE", "TOE")
TARGETS: tuple[str, ...] = ("SACR", *(f"{s}{t}" for t in _STEMS for s in "LR"),
                            "hip_l", "hip_r")
"""Every label a marker set may map (Plug-in Gait labels; ``hip_*`` hip centres)."""

REQUIRED: tuple[tuple[str, ...], ...] = (
    ("LASI",), ("RASI",), ("SACR", "LPSI+RPSI"),
    *(alts for s in "LR" for alts in ((f"{s}KNE",), (f"{s}ANK",), (f"{s}HEE",), (f"{s}TOE",),
                                       (f"{s}THI", f"{s}KNM"), (f"{s}TIB", f"{s}MED"))),
)
"""What the model needs: each entry is satisfied by any one of its alternatives
(``A+B``: both)."""

_CARRIED = {"KNE": "thigh", "KNM": "thigh", "ANK": "shank", "MED": "shank"}
_WORDS = {"ASI": "anterior superior iliac spine", "PSI": "posterior superior iliac spine",
          "THI": "thigh wand", "KNE": "knee, lateral", "KNM": "knee, medial",
          "TIB": "tibia wand", "ANK": "ankle, lateral", "MED": "ankle, medial",
          "HEE": "heel", "TOE": "toe (2nd metatarsal head)"}


@dataclass(frozen=True)
class MarkerSet:
    """The labels one marker set gives the model's targets.

    Attributes
    ----------
    name
        Its name, for the report.
    labels
        Target (:data:`TARGETS`) → candidate file labels, first found first
        (``"A+B"``: the mid-point of ``A`` and ``B``).
    clusters
        ``thigh_l``, ``thigh_r``, ``shank_l``, ``shank_r`` → three or more labels of
        markers on that segment, to rebuild knee and ankle markers the walk lacks.
    """

    name: str
    labels: Mapping[str, tuple[str, ...]]
    clusters: Mapping[str, tuple[str, ...]] = field(default_factory=dict)


def _sided(prefix: Mapping[str, str], stems: Mapping[str, Sequence[str]]
           ) -> dict[str, tuple[str, ...]]:
    """``{"LKNE": ("L.Knee",), …}`` from per-side prefixes and stem candidates."""
    return {f"{s}{t}": tuple(c.replace("{s}", prefix[s]) for c in cands)
            for t, cands in stems.items() for s in "LR"}


def _canonical() -> dict[str, tuple[str, ...]]:
    """Plug-in Gait's labels, and gaitscope's canonical names of them."""
    return {t: (t, PIG_MARKERS[t]) if t in PIG_MARKERS else (t,) for t in TARGETS[:-2]}


MARKER_SETS: dict[str, MarkerSet] = {
    "pig": MarkerSet("Plug-in Gait (Vicon)", _canonical()),
    "helen_hayes": MarkerSet("Helen Hayes (Motion Analysis)", {
        "SACR": ("V.Sacral", "V.Sacrum", "Sacral", "Sacrum"),
        **_sided({"L": "L", "R": "R"}, {
            "ASI": ("{s}.ASIS",), "PSI": ("{s}.PSIS",),
            "THI": ("{s}.Thigh", "{s}.Bar.Thigh", "{s}.Thigh.Wand"),
            "KNE": ("{s}.Knee", "{s}.Knee.Lat"), "KNM": ("{s}.Knee.Med", "{s}.Knee.Medial"),
            "TIB": ("{s}.Shank", "{s}.Tibia", "{s}.Bar.Tibia", "{s}.Shank.Wand"),
            "ANK": ("{s}.Ankle", "{s}.Ankle.Lat"),
            "MED": ("{s}.Ankle.Med", "{s}.Ankle.Medial"),
            "HEE": ("{s}.Heel",), "TOE": ("{s}.Toe",)})}),
    "opensim": MarkerSet("OpenSim gait2354/gait2392 example", {
        "SACR": ("V.Sacral",),
        **_sided({"L": "L", "R": "R"}, {
            "ASI": ("{s}.ASIS",), "PSI": ("{s}.PSIS",),
            "KNE": ("{s}.Knee.Lat",), "KNM": ("{s}.Knee.Med",),
            "ANK": ("{s}.Ankle.Lat",), "MED": ("{s}.Ankle.Med",), "HEE": ("{s}.Heel",),
            "TOE": ("{s}.Toe.Med+{s}.Toe.Lat", "{s}.Toe.Tip")})},
        clusters={f"{seg}_{s.lower()}": tuple(f"{s}.{name}.{p}" for p in
                                              ("Upper", "Front", "Rear"))
                  for seg, name in (("thigh", "Thigh"), ("shank", "Shank")) for s in "LR"}),
    "opencap": MarkerSet("OpenCap (augmented markers)", {
        **_sided({"L": "L", "R": "R"}, {
            "ASI": ("{s}.ASIS_study",), "PSI": ("{s}.PSIS_study",),
            "KNE": ("{s}_knee_study",), "KNM": ("{s}_mknee_study",),
            "ANK": ("{s}_ankle_study",), "MED": ("{s}_mankle_study",),
            "HEE": ("{s}_calc_study",), "TOE": ("{s}_toe_study",)}),
        "hip_l": ("LHJC_study",), "hip_r": ("RHJC_study",)},
        clusters={f"{seg}_{s.lower()}": tuple(f"{s}_{name}{k}_study" for k in (1, 2, 3))
                  for seg, name in (("thigh", "thigh"), ("shank", "sh")) for s in "LR"}),
    "qualisys": MarkerSet("Qualisys sports marker set", {
        "SACR": ("WaistBack", "WaistCBack"),
        **_sided({"L": "L", "R": "R"}, {
            "ASI": ("Waist{s}Front",), "PSI": ("Waist{s}Back",),
            "THI": ("{s}Thigh", "{s}ThighSide"), "KNE": ("{s}KneeOut",),
            "KNM": ("{s}KneeIn",), "TIB": ("{s}Shin", "{s}ShinSide"),
            "ANK": ("{s}AnkleOut",), "MED": ("{s}AnkleIn",),
            "HEE": ("{s}HeelBack", "{s}Heel"), "TOE": ("{s}Forefoot2", "{s}ToeTip")})}),
    "ior": MarkerSet("IOR gait protocol (Leardini 2007; Qualisys gait models)", _sided(
        {"L": "L", "R": "R"}, {
            "ASI": ("{s}_IAS", "{s}IAS"), "PSI": ("{s}_IPS", "{s}IPS"),
            "KNE": ("{s}_FLE", "{s}FLE"), "KNM": ("{s}_FME", "{s}FME"),
            "ANK": ("{s}_FAL", "{s}FAL"), "MED": ("{s}_TAM", "{s}TAM"),
            "HEE": ("{s}_FCC", "{s}FCC"), "TOE": ("{s}_FM2", "{s}FM2")})),
}
"""The built-in marker sets (module notes), in order of preference."""


@dataclass
class MarkerSetFit:
    """How a marker set fits one trial.

    Attributes
    ----------
    key, marker_set
        The set (its key in :data:`MARKER_SETS`, or ``"given"``).
    found
        Target → the file label (or ``A+B``) it takes, in the walk.
    rebuilt
        Target → the cluster it is rebuilt from (from the static).
    missing
        The entries of :data:`REQUIRED` no label satisfies.
    source
        The walk's file, for errors.
    """

    key: str
    marker_set: MarkerSet
    found: dict[str, str]
    rebuilt: dict[str, str]
    missing: list[tuple[str, ...]]
    source: str = ""

    @property
    def complete(self) -> bool:
        """Whether the model can run."""
        return not self.missing

    @property
    def medial(self) -> bool:
        """Whether a knee or ankle centre comes from medial markers (no wand)."""
        have = {*self.found, *self.rebuilt}
        return any(f"{s}{t}" in have for s in "LR" for t in ("KNM", "MED"))

    def as_dict(self) -> dict[str, object]:
        """Name, labels taken and markers rebuilt, for result files."""
        return {"key": self.key, "name": self.marker_set.name, "labels": dict(self.found),
                "rebuilt_from_static": dict(self.rebuilt)}

    def _described(self, target: str) -> str:
        """``"R.Knee.Lat (right knee, lateral)"``: the set's label and what it is."""
        label = self.marker_set.labels.get(target, (target,))[0]
        if target == "SACR":
            return f"{label} (sacrum)"
        side = {"L": "left", "R": "right"}[target[0]]
        return f"{label} ({side} {_WORDS[target[1:]]})"

    def error(self) -> InvalidInput:
        """One error listing what is missing, in the set's own labels."""
        items = [" or ".join(" and ".join(self._described(t) for t in alt.split("+"))
                             for alt in alternatives) for alternatives in self.missing]
        return InvalidInput(
            f"the markers do not fit a known marker set; closest is {self.marker_set.name}, "
            f"which lacks: {'; '.join(items)}. A knee or ankle marker taken off after the "
            "static trial is rebuilt from it (give the static trial); or give the lab's own "
            "names with --markers map.toml", source=self.source, field="markers")


def _index(motion: Motion) -> dict[str, str]:
    """Lower-case label → label, also for each label's part after a ``:`` or ``_``."""
    out: dict[str, str] = {}
    for n in motion.names:
        out.setdefault(n.lower(), n)
    for n in motion.names:
        for sep in (":", "_"):
            head, found, tail = n.partition(sep)
            while found and tail:
                out.setdefault(tail.lower(), n)
                head, found, tail = tail.partition(sep)
    return out


def _seen(motion: Motion, label: str) -> bool:
    return bool(np.isfinite(motion[label]).all(axis=1).any())


def _resolve(index: Mapping[str, str], motion: Motion, candidate: str) -> str | None:
    """The file label(s) a candidate names (``A+B`` kept as ``A+B``), if seen."""
    parts = [index.get(p.strip().lower()) for p in candidate.split("+")]
    if any(p is None or not _seen(motion, p) for p in parts):
        return None
    return "+".join(parts)  # type: ignore[arg-type]


def _fit(key: str, ms: MarkerSet, walk: Motion, static: Motion | None,
         source: str) -> MarkerSetFit:
    index = _index(walk)
    s_index = _index(static) if static is not None else {}
    found: dict[str, str] = {}
    rebuilt: dict[str, str] = {}
    for target, candidates in ms.labels.items():
        hit = next((r for c in candidates if (r := _resolve(index, walk, c))), None)
        if hit is not None:
            found[target] = hit
            continue
        cluster = f"{_CARRIED.get(target[1:], '')}_{target[0].lower()}"
        members = ms.clusters.get(cluster, ())
        if static is None or len(target) != 4 or not members:
            continue
        in_static = next((r for c in candidates if (r := _resolve(s_index, static, c))), None)
        shared = [m for m in members if _resolve(index, walk, m) and _resolve(s_index, static, m)]
        if in_static is not None and "+" not in in_static and len(shared) >= 3:
            rebuilt[target] = cluster
    have = {*found, *rebuilt}
    missing = [alts for alts in REQUIRED
               if not any(all(t in have for t in alt.split("+")) for alt in alts)]
    return MarkerSetFit(key, ms, found, rebuilt, missing, source)


def fit_marker_set(walk: Trial, static: Trial | None = None,
                   given: MarkerSet | None = None) -> MarkerSetFit:
    """The marker set that fits ``walk`` best (module notes).

    Parameters
    ----------
    walk, static
        The walking trial, and the static trial when there is one (markers the walk
        lacks may be rebuilt from it).
    given
        A marker set to use instead of the built-in ones.

    Returns
    -------
    MarkerSetFit
        ``given``'s fit; else the first complete built-in set with the most targets
        found, or the incomplete one that lacks the least (check
        :attr:`MarkerSetFit.complete`).
    """
    src = str(walk.meta.get("source", "trial"))
    s_motion = static.motion if static is not None else None
    if given is not None:
        return _fit("given", given, walk.motion, s_motion, src)
    fits = [_fit(k, ms, walk.motion, s_motion, src) for k, ms in MARKER_SETS.items()]
    return min(fits, key=lambda f: (len(f.missing), -len(f.found) - len(f.rebuilt)))


def _renamed(motion: Motion, found: Mapping[str, str]) -> Motion:
    """``motion`` with each target's label renamed to the target (a mid-point added)."""
    renames = {label: t for t, label in found.items() if "+" not in label and label != t
               and PIG_MARKERS.get(t) != label}
    if len(set(renames)) == len(renames) and len(set(renames.values())) == len(renames):
        clash = set(renames.values()) & (set(motion.names) - set(renames))
        for t in clash:                             # a stale label of the target's name
            motion = motion.select([n for n in motion.names if n != t])
        motion = motion.rename(renames)
    for t, label in found.items():
        if "+" in label:
            a, b = label.split("+")
            if t in motion:
                motion = motion.select([n for n in motion.names if n != t])
            motion = motion.with_points(((motion[renames.get(a, a)] + motion[renames.get(b, b)])
                                         / 2.0)[:, None], [t])
    return motion


def apply_marker_set(fit: MarkerSetFit, walk: Trial, static: Trial | None = None
                     ) -> tuple[Trial, Trial | None]:
    """The walk and static with the model's labels: renamed, turned z up (OpenSim files
    are y up), and the markers the walk lacks rebuilt from the static."""
    out = []
    for trial in (walk, static):
        if trial is None:
            out.append(None)
            continue
        m = _renamed(trial.motion, fit.found if trial is walk else _static_found(fit, trial))
        out.append(trial.replace(motion=z_up(m)))
    w, s = out
    if fit.rebuilt and s is not None:
        index = _index(w.motion)
        clusters = {c: tuple(index.get(x.lower(), x) for x in fit.marker_set.clusters[c])
                    for c in set(fit.rebuilt.values())}
        motion, _ = rebuild_markers(s.motion, w.motion, clusters, fit.rebuilt,
                                    source=fit.source)
        w = w.replace(motion=motion)
    return w, s


def _static_found(fit: MarkerSetFit, static: Trial) -> dict[str, str]:
    """The set's labels in the static trial (it may hold more markers than the walk)."""
    index = _index(static.motion)
    found = {}
    for target, candidates in fit.marker_set.labels.items():
        hit = next((r for c in candidates if (r := _resolve(index, static.motion, c))), None)
        if hit is not None:
            found[target] = hit
    return found


def read_marker_set(path: str | os.PathLike[str]) -> MarkerSet:
    """A lab's own marker set from a TOML file.

    Layout::

        name = "our lab"                      # optional
        [markers]                             # target = the file's label
        LASI = "L_IAS"
        LTOE = "L_FM1+L_FM5"                  # the mid-point of two markers
        [clusters]                            # optional: rebuild knee/ankle markers
        thigh_l = ["L_TH1", "L_TH2", "L_TH3"]

    Targets are :data:`TARGETS`; a value may be one label or a list of candidates.

    Raises
    ------
    InvalidInput
        Naming the file and the key, for an unreadable file, an unknown target or
        cluster, or a value that is not a label.
    """
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise InvalidInput(f"cannot read the marker map: {e}", source=p, field="markers") from e
    except tomllib.TOMLDecodeError as e:
        raise InvalidInput(f"not valid TOML: {e}", source=p, field="markers") from e
    unknown = set(doc) - {"name", "markers", "clusters"}
    if unknown:
        raise InvalidInput(f"unknown table or key {sorted(unknown)[0]!r}; expected name, "
                           "markers, clusters", source=p, field=sorted(unknown)[0])
    markers, clusters = doc.get("markers", {}), doc.get("clusters", {})
    if not isinstance(markers, dict) or not markers:
        raise InvalidInput("expected a [markers] table: target = label", source=p,
                           field="markers")
    labels = {}
    for target, value in markers.items():
        if target not in TARGETS:
            raise InvalidInput(f"unknown target; known: {', '.join(TARGETS)}", source=p,
                               field=f"markers.{target}")
        values = [value] if isinstance(value, str) else value
        if not isinstance(values, list) or not values or \
                not all(isinstance(v, str) and v.strip() for v in values):
            raise InvalidInput(f"expected a label or a list of labels, got {value!r}",
                               source=p, field=f"markers.{target}")
        labels[target] = tuple(values)
    known = {f"{seg}_{s}" for seg in ("thigh", "shank") for s in "lr"}
    if not isinstance(clusters, dict):
        raise InvalidInput("expected a [clusters] table", source=p, field="clusters")
    for name, value in clusters.items():
        if name not in known or not isinstance(value, list) or len(value) < 3 or \
                not all(isinstance(v, str) for v in value):
            raise InvalidInput(f"expected thigh_l, thigh_r, shank_l or shank_r = three or "
                               f"more labels, got {name} = {value!r}", source=p,
                               field=f"clusters.{name}")
    name = doc.get("name", p.stem)
    return MarkerSet(str(name), labels, {k: tuple(v) for k, v in clusters.items()})
