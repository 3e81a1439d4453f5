"""Qualisys Track Manager camera calibrations (``.qca.txt``, XML).

QTM exports a calibration as XML, one ``<camera>`` per camera::

    <calibration ...>
      <cameras>
        <camera serial="cam01" model="Miqus Video" viewrotation="0" avg-residual="0.40">
          <fov_video left="0" top="0" right="1087" bottom="1919"/>
          <transform x="1460.2" y="-1909.2" z="1896.5"            (mm)
                     r11=".." r12=".." r13=".." r21=".." … r33=".."/>
          <intrinsic focalLengthU="107599.67" focalLengthV="107588.83"
                     centerPointU="34110.32" centerPointV="60680.79"
                     radialDistortion1="-0.046" radialDistortion2="0.140"
                     radialDistortion3="0" tangentalDistortion1="0.0006"
                     tangentalDistortion2="0.0007" skew="0" .../>
        </camera>
      </cameras>
    </calibration>

:func:`read_qualisys_calibration` converts it as **Pose2Sim 0.10.49** does
(``Pose2Sim/calibration.py``: ``read_qca``, ``world_to_camera_persp``, ``rotate_cam``
— the conversion Pose2Sim's own pipeline uses; we followed it and wrote our own code).
With ``b`` the binning factor, ``fov`` the ``<fov_video>`` element and
``M = [[r11, r12, r13], [r21, r22, r23], [r31, r32, r33]]``:

- ``size = ((right − left + 1) / b, (bottom − top + 1) / b)`` pixels;
- ``fx = focalLengthU / 64 / b``, ``fy = focalLengthV / 64 / b`` (QTM stores image
  quantities in sub-pixels, 64 per pixel);
  ``cx = centerPointU / 64 / b − left``, ``cy = centerPointV / 64 / b − top``;
- ``dist = (k1, k2, p1, p2, k3)`` = ``radialDistortion1``, ``radialDistortion2``,
  ``tangentalDistortion1``, ``tangentalDistortion2``, ``radialDistortion3``, each
  ``/ 64 / b`` (Pose2Sim divides the distortion coefficients by 64 too, and ignores
  ``radialDistortion3``; we scale it like the others — it is 0 in every file we know).
  That division is doubtful: fitted afresh on the demo's own checkerboard images
  (``bench/stereo_real_pose2sim.py``), the four cameras' ``k1`` come out within 15 % of
  the *undivided* values (−0.043 … −0.054 against −0.046 … −0.048), 60 times the
  divided ones, and distortion coefficients act on dimensionless normalised
  coordinates, where a sub-pixel factor has no place.  We therefore take them as
  stored by default; ``divide_distortion=True`` reproduces Pose2Sim;
- world → camera ``R = diag(1, −1, −1) · M``, ``t = −R · (x, y, z) / 1000`` (metres):
  ``(x, y, z)`` is the camera centre in the world in mm, the rows of ``M`` are the
  QTM camera's axes in the world with y up and z out of the back of the camera, and
  Pose2Sim turns that frame by π about x into OpenCV's (y down, z forward);
- ``M`` must be a proper rotation to 1e-4 (files print it to 6 or more digits) and is
  replaced by the nearest rotation (SVD), a change of ~1e-16 for the demo's 16 digits;
- only video cameras are kept (``model`` containing ``"video"`` or ``"none"``,
  case-insensitive; QTM's marker cameras are dropped) and they are sorted by
  ``serial`` in natural order (``cam2`` before ``cam10``).

``skew`` is ignored, as by Pose2Sim (QTM writes 0); ``viewrotation`` other than 0 is
refused unless ``ignore_viewrotation=True`` (Pose2Sim ignores it; how QTM's exported
videos relate to a rotated view is not documented, so we do not guess).
:func:`write_qualisys_calibration` is the exact inverse of the reader.
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping

import numpy as np

from gaitscope.data import Camera, CameraRig
from gaitscope.errors import InvalidInput
from gaitscope.io._text import finite_number
from gaitscope.io.files import atomic_path, existing_file, reading

__all__ = ["read_qualisys_calibration", "write_qualisys_calibration"]

_FMT = "Qualisys calibration"
_SUBPIXELS = 64.0                        # QTM sub-pixel units per pixel
_FLIP = np.diag([1.0, -1.0, -1.0])       # QTM camera frame (y up, z back) → OpenCV
_ROT = tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
_FOV = ("left", "top", "right", "bottom")
_INTRINSIC = ("focalLengthU", "focalLengthV", "centerPointU", "centerPointV",
              "radialDistortion1", "radialDistortion2", "tangentalDistortion1",
              "tangentalDistortion2")
_ORTHO_TOL = 1e-4        # ‖M Mᵀ − I‖ accepted (and M re-orthonormalised) below this


def _natural_key(s: str) -> list:
    """Sort key putting ``cam2`` before ``cam10`` (Pose2Sim's ``natural_sort_key``)."""
    return [(0, int(c), "") if c.isdigit() else (1, 0, c.lower())
            for c in re.split(r"(\d+)", s)]


def _number(elem: ET.Element, attr: str, where: str, *, default: float | None = None
            ) -> float:
    """Attribute ``attr`` of ``elem`` as a finite float; InvalidInput naming it."""
    field = f"{where}@{attr}"
    text = elem.get(attr)
    if text is None:
        if default is not None:
            return default
        raise InvalidInput("missing", field=field)
    return finite_number(text, field)


def _child(cam: ET.Element, tag: str, where: str) -> ET.Element:
    elem = cam.find(tag)
    if elem is None:
        raise InvalidInput(f"no <{tag}> element", field=f"{where}/{tag}")
    return elem


def _rotation(M: np.ndarray, field: str) -> np.ndarray:
    """The rotation nearest ``M`` (SVD); refuses a matrix that is not one to 1e-4."""
    if np.abs(M @ M.T - np.eye(3)).max() > _ORTHO_TOL or np.linalg.det(M) <= 0:
        raise InvalidInput(f"not a proper rotation matrix: {np.round(M, 6).tolist()}",
                           field=field)
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt


def _camera(cam: ET.Element, where: str, binning: int, ignore_viewrotation: bool,
            divide_distortion: bool) -> Camera:
    """One ``<camera>`` element → :class:`Camera` (Pose2Sim's conversion)."""
    name = cam.get("serial")
    if not name:
        raise InvalidInput("missing or empty", field=f"{where}@serial")
    rotation = _number(cam, "viewrotation", where, default=0.0)
    if rotation != 0 and not ignore_viewrotation:
        raise InvalidInput(f"view rotation {rotation:g}° is not supported (Pose2Sim ignores "
                           "it; pass ignore_viewrotation=True to do the same)",
                           field=f"{where}@viewrotation")
    fov_where = f"{where}/fov_video"
    left, top, right, bottom = (_number(_child(cam, "fov_video", where), a, fov_where)
                                for a in _FOV)
    w, h = (right - left + 1) / binning, (bottom - top + 1) / binning
    if not (w >= 1 and h >= 1 and w == int(w) and h == int(h)):
        raise InvalidInput(f"image size ({w:g}, {h:g}) is not whole pixels ≥ 1 (binning "
                           f"{binning})", field=fov_where)
    intr = _child(cam, "intrinsic", where)
    iw = f"{where}/intrinsic"
    fu, fv, cu, cv = (_number(intr, a, iw) / _SUBPIXELS / binning for a in _INTRINSIC[:4])
    scale = _SUBPIXELS * binning if divide_distortion else 1.0
    k1, k2, p1, p2 = (_number(intr, a, iw) / scale for a in _INTRINSIC[4:])
    k3 = _number(intr, "radialDistortion3", iw, default=0.0) / scale
    if not (fu > 0 and fv > 0):
        raise InvalidInput(f"focal lengths must be > 0, got ({fu:g}, {fv:g}) px", field=iw)
    K = np.array([[fu, 0.0, cu - left], [0.0, fv, cv - top], [0.0, 0.0, 1.0]])
    tr = _child(cam, "transform", where)
    tw = f"{where}/transform"
    M = np.array([_number(tr, a, tw) for a in _ROT]).reshape(3, 3)
    centre_m = np.array([_number(tr, a, tw) for a in "xyz"]) / 1000.0
    R = _FLIP @ _rotation(M, tw)
    return Camera(name, (int(w), int(h)), K, np.array([k1, k2, p1, p2, k3]), R, -R @ centre_m)


def _is_video(cam: ET.Element) -> bool:
    model = (cam.get("model") or "").lower()
    return "video" in model or "none" in model


def read_qualisys_calibration(path: str | os.PathLike[str], *, binning_factor: int = 1,
                              video_only: bool = True, ignore_viewrotation: bool = False,
                              divide_distortion: bool = False) -> CameraRig:
    """Read a Qualisys Track Manager calibration (``.qca.txt``) as a camera rig.

    The conversion is Pose2Sim 0.10.49's (see the module docstring for every formula).

    Parameters
    ----------
    path
        The ``.qca.txt`` XML file.
    binning_factor
        Pixel binning of the videos (Pose2Sim's ``binning_factor``: 1, or 2 for
        Miqus videos filmed in 540p).  Divides sizes, focal lengths, principal points
        and (as Pose2Sim does) distortion coefficients.
    video_only
        Keep only video cameras (``model`` containing ``"video"`` or ``"none"``), as
        Pose2Sim does; otherwise every camera.
    ignore_viewrotation
        Read cameras with a non-zero ``viewrotation`` as if it were 0 (Pose2Sim's
        behaviour) instead of refusing them.
    divide_distortion
        Divide the distortion coefficients by ``64 · binning_factor`` as Pose2Sim does;
        by default they are taken as stored — they are dimensionless, and a fresh fit
        on the recording's own board images agrees with the stored values (module
        docstring).

    Returns
    -------
    CameraRig
        The cameras sorted by ``serial`` in natural order, each with ``size (w, h)``,
        ``K (3, 3)``, ``dist (5,)`` = (k1, k2, p1, p2, k3), world → camera ``R (3, 3)``
        and ``t (3,)`` in metres.

    Raises
    ------
    InvalidInput
        Naming the file and the field (``xml``, ``calibration``, ``cameras``,
        ``cameras/camera[2]/intrinsic@focalLengthU`` …): not XML or truncated, no
        camera, a missing element or attribute, a value that is not a finite number,
        a transform that is not a rotation, duplicate serials, a non-zero view
        rotation, or a bad ``binning_factor``.
    """
    with reading(path, _FMT):
        if isinstance(binning_factor, bool) or not isinstance(binning_factor, int | np.integer) \
                or binning_factor < 1:
            raise InvalidInput(f"expected a whole number ≥ 1, got {binning_factor!r}",
                               field="binning_factor")
        data = existing_file(path, what="Qualisys calibration file").read_bytes()
        try:
            root = ET.fromstring(data)
        except (ET.ParseError, LookupError, ValueError) as exc:  # LookupError: encoding
            raise InvalidInput(f"not XML ({str(exc)[:200]})", field="xml") from None
        if root.tag != "calibration":
            raise InvalidInput(f"expected a <calibration> root element, found <{root.tag}>",
                               field="calibration")
        elems = root.findall("cameras/camera")
        if not elems:
            raise InvalidInput("no <camera> element in <cameras>", field="cameras")
        chosen = [(i, e) for i, e in enumerate(elems, start=1) if not video_only or _is_video(e)]
        if not chosen:
            raise InvalidInput(f"none of the {len(elems)} cameras is a video camera (model "
                               "containing 'video' or 'none'); pass video_only=False to read "
                               "marker cameras", field="cameras")
        cameras, seen = [], set()
        for i, e in chosen:
            where = f"cameras/camera[{i}]"
            cam = _camera(e, where, int(binning_factor), ignore_viewrotation,
                          bool(divide_distortion))
            if cam.name in seen:
                raise InvalidInput(f"serial {cam.name!r} appears twice", field=f"{where}@serial")
            seen.add(cam.name)
            cameras.append(cam)
        cameras.sort(key=lambda c: _natural_key(c.name))
        return CameraRig(tuple(cameras))


def _fmt(v: float) -> str:
    return repr(float(v))


def write_qualisys_calibration(path: str | os.PathLike[str], rig: CameraRig, *,
                               binning_factor: int = 1, divide_distortion: bool = False,
                               residuals_mm: Mapping[str, float] | None = None) -> None:
    """Write ``rig`` as a Qualisys ``.qca.txt`` calibration (atomically).

    The inverse of :func:`read_qualisys_calibration`: reading the file back with the
    same ``binning_factor`` and ``divide_distortion`` gives the same sizes, ``K``,
    ``dist`` and ``t`` to ~1e-15 (relative) and ``R`` to ~1e-16.  Every camera gets
    ``model="none"`` (a video camera for Pose2Sim and for the reader),
    ``viewrotation="0"``, ``fov_video`` from ``(0, 0)``, and skew 0 (the skew
    ``K[0, 1]`` of a camera must be 0).

    Parameters
    ----------
    path
        Output file, normally ``*.qca.txt``.
    rig
        The cameras (their names become ``serial``).
    binning_factor
        Binning to encode (see the reader).
    divide_distortion
        Store the distortion coefficients times ``64 · binning_factor`` (the reader's
        default, Pose2Sim's convention) or as they are.
    residuals_mm
        Optional ``avg-residual`` per camera name (QTM: mm); default 0.
    """
    if not isinstance(rig, CameraRig):
        raise InvalidInput(f"expected a CameraRig, got {type(rig).__name__}", source=path,
                           field="rig")
    if isinstance(binning_factor, bool) or not isinstance(binning_factor, int | np.integer) \
            or binning_factor < 1:
        raise InvalidInput(f"expected a whole number ≥ 1, got {binning_factor!r}",
                           source=path, field="binning_factor")
    b = float(binning_factor)
    residuals_mm = dict(residuals_mm or {})
    root = ET.Element("calibration", {"source": os.path.basename(os.fspath(path)),
                                      "type": "regular"})
    ET.SubElement(root, "results", {"std-dev": "0.", "min-max-diff": "0."})
    cams = ET.SubElement(root, "cameras")
    for cam in rig:
        if cam.K[0, 1] != 0:
            raise InvalidInput("a camera with skew (K[0, 1] ≠ 0) cannot be written: the "
                               "reader ignores QTM's skew, as Pose2Sim does", source=path,
                               field=f"{cam.name}.K")
        w, h = cam.size
        el = ET.SubElement(cams, "camera", {
            "active": "1", "avg-residual": _fmt(residuals_mm.get(cam.name, 0.0)),
            "model": "none", "serial": cam.name, "viewrotation": "0"})
        fov = {"left": "0", "top": "0", "right": str(int(w * b) - 1),
               "bottom": str(int(h * b) - 1)}
        for tag in ("fov_marker", "fov_marker_max", "fov_video", "fov_video_max"):
            ET.SubElement(el, tag, fov)
        M = _FLIP @ cam.R                 # _FLIP is its own inverse
        centre_mm = cam.center * 1000.0
        tr = {a: _fmt(v) for a, v in zip(_ROT, M.reshape(-1), strict=True)}
        tr.update({a: _fmt(v) for a, v in zip("xyz", centre_mm, strict=True)})
        ET.SubElement(el, "transform", tr)
        k1, k2, p1, p2, k3 = (v * (_SUBPIXELS * b if divide_distortion else 1.0)
                              for v in cam.dist)
        K = cam.K * _SUBPIXELS * b
        ET.SubElement(el, "intrinsic", {
            "focalLengthU": _fmt(K[0, 0]), "focalLengthV": _fmt(K[1, 1]),
            "centerPointU": _fmt(K[0, 2]), "centerPointV": _fmt(K[1, 2]), "skew": "0",
            "radialDistortion1": _fmt(k1), "radialDistortion2": _fmt(k2),
            "radialDistortion3": _fmt(k3), "tangentalDistortion1": _fmt(p1),
            "tangentalDistortion2": _fmt(p2),
            "sensorMinU": "0", "sensorMaxU": _fmt(w * b * _SUBPIXELS),
            "sensorMinV": "0", "sensorMaxV": _fmt(h * b * _SUBPIXELS)})
    ET.indent(root)
    data = ET.tostring(root, encoding="us-ascii", xml_declaration=True)  # names as &#…;
    with atomic_path(path) as tmp:
        tmp.write_bytes(data + b"\n")
