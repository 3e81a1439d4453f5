"""Results of J.-Y. Bouguet's Camera Calibration Toolbox for Matlab (seed 002 §5.2).

Two forms are read and written, chosen by the file suffix:

``.mat``
    The toolbox's MATLAB data files: ``Calib_Results.mat`` (one camera: ``fc``,
    ``cc``, ``alpha_c``, ``kc``, ``nx``, ``ny``) or ``Calib_Results_stereo.mat``
    (``fc_left``, ``cc_left``, ``alpha_c_left``, ``kc_left``, the same ``_right``,
    ``om``, ``T``, ``nx``, ``ny``), each with ``*_error`` uncertainties when present.
``.m`` (any other suffix when reading)
    The MATLAB script the toolbox writes (``Calib_Results.m``)::

        %-- Focal length:
        fc = [ 657.303829 ; 657.744064 ];
        fc_error = [ 0.340702 ; 0.357221 ];

    and the same layout with the stereo names.  Lines of the toolbox's console
    report, ``fc_left = [ 702.09311 703.44209 ] +/- [ 22.01057 22.55728 ]`` (``±``
    too), are understood as well: the part after ``+/-`` is ``fc_left_error``.

The camera model is the toolbox's (seed 002 eq. 5.1; the same as OpenCV's, see
:class:`gaitscope.data.Camera`)::

    K = [[fc1, alpha_c·fc1, cc1], [0, fc2, cc2], [0, 0, 1]],  kc = (k1, k2, p1, p2, k3)

with pixel ``[0; 0]`` at the centre of the upper-left pixel, as in OpenCV.  In a
stereo file ``om`` and ``T`` give the right camera w.r.t. the left one,
``X_R = rodrigues(om) · X_L + T``, ``T`` in the calibration board's unit; the
left camera is the world frame (``R = I``, ``t = 0``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from gaitscope.data import Camera, CameraRig
from gaitscope.data.camera import matrix_to_rodrigues
from gaitscope.errors import InvalidInput
from gaitscope.io._mat5 import read_mat5
from gaitscope.io.files import atomic_path, existing_file, length_scale, reading

__all__ = ["read_bouguet", "read_bouguet_errors", "write_bouguet"]

_FMT = "Bouguet calibration"
_INTRINSICS = ("fc", "cc", "alpha_c", "kc")
_SIDES = ("left", "right")
_SIZES = {"fc": (2,), "cc": (2,), "alpha_c": (1,), "kc": (4, 5), "om": (3,), "T": (3,)}
_STEREO = tuple(f"{p}_{s}" for s in _SIDES for p in _INTRINSICS) + ("om", "T")
_KNOWN = frozenset(_INTRINSICS + _STEREO + ("nx", "ny")
                   + tuple(f"{p}_error" for p in _INTRINSICS + _STEREO))
_COMMENTS = {"fc": "Focal length", "cc": "Principal point", "alpha_c": "Skew coefficient",
             "kc": "Distortion coefficients"}

_NUM = r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?|[Nn]a[Nn]|[Ii]nf)"
_VALUE = rf"(\[[^\]]*\]|{_NUM})"
_ASSIGN = re.compile(r"^\s*(?:[A-Za-z][A-Za-z ]*:\s*)?([A-Za-z]\w*)\s*=\s*(.*)$")
_RHS = re.compile(rf"^{_VALUE}\s*(?:(?:\+/-|±)\s*{_VALUE})?\s*(=>.*)?$")
_TOKEN = re.compile(_NUM)


# -- text form ---------------------------------------------------------------------------
def _numbers(text: str, name: str) -> np.ndarray:
    """``[ 1 ; 2 ]``, ``[1, 2]`` or ``3`` → float array ``(n,)``."""
    body = text.strip()
    if body.startswith("["):
        body = body[1:-1]
    tokens = [t for t in re.split(r"[\s,;]+", body) if t]
    bad = [t for t in tokens if not _TOKEN.fullmatch(t)]
    if bad:
        raise InvalidInput(f"expected numbers, found {bad[0]!r}", field=name)
    return np.array([float(t.lower().replace("d", "e")) for t in tokens], dtype=float)


def _statements(text: str):
    """Matlab statements of ``text``: comments and ``...`` continuations dropped, split
    at ``;`` and ``,`` outside brackets; a bracket may span lines (a new row each)."""
    buf: list[str] = []
    depth = 0
    for raw in text.splitlines():
        line = raw.split("%", 1)[0]
        continued = "..." in line
        for ch in line.split("...", 1)[0]:
            depth += (ch == "[") - (ch == "]" and depth > 0)
            if depth == 0 and ch in ";,":
                yield "".join(buf)
                buf = []
            else:
                buf.append(ch)
        if depth == 0 and not continued:
            yield "".join(buf)
            buf = []
        else:
            buf.append(" ; " if depth else " ")
    yield "".join(buf)


def _parse_text(text: str) -> dict[str, np.ndarray]:
    """Numeric assignments of a toolbox ``.m`` script (later ones win, as in Matlab)."""
    out: dict[str, np.ndarray] = {}
    for statement in _statements(text):
        m = _ASSIGN.match(statement)
        if not m:
            continue
        name, rhs = m.groups()
        v = _RHS.match(rhs.strip())
        if not v:
            if name in _KNOWN:
                raise InvalidInput(f"cannot read the value {rhs.strip()[:40]!r}", field=name)
            continue
        try:
            out[name] = _numbers(v.group(1), name)
            if v.group(2) is not None:
                out[f"{name}_error"] = _numbers(v.group(2), f"{name}_error")
        except InvalidInput:
            if name in _KNOWN:
                raise
    return out


def _fmt(x: float) -> str:
    """Shortest round-trip decimal, with Matlab's spelling of NaN and Inf."""
    text = repr(float(x))
    return {"nan": "NaN", "inf": "Inf", "-inf": "-Inf"}.get(text, text)


def _text(variables: Mapping[str, np.ndarray], stereo: bool, unit: str) -> str:
    def assign(name: str) -> str:
        v = np.asarray(variables[name], dtype=float).reshape(-1)
        if name in ("nx", "ny"):
            return f"{name} = {int(v[0])};"
        if v.size == 1 and not name.startswith(("om", "T")):
            return f"{name} = {_fmt(v[0])};"
        return f"{name} = [ {' ; '.join(_fmt(x) for x in v)} ];"

    out = ["% Intrinsic and Extrinsic Camera Parameters" + (" (stereo)" if stereo else ""),
           "%",
           "% Written by gaitscope in the layout of the Camera Calibration Toolbox for Matlab",
           "% (J.-Y. Bouguet); numbers are exact (shortest round-trip decimal).",
           ""]
    for side in _SIDES if stereo else ("",):
        sfx = f"_{side}" if side else ""
        where = f" ({side} camera)" if side else ""
        for p in _INTRINSICS:
            out += [f"%-- {_COMMENTS[p]}{where}:", assign(p + sfx), ""]
        for p in _INTRINSICS:
            if f"{p}{sfx}_error" in variables:
                out += [f"%-- {_COMMENTS[p]} uncertainty{where}:", assign(f"{p}{sfx}_error"),
                        ""]
    out += ["%-- Image size:", assign("nx"), assign("ny"), ""]
    if stereo:
        out += ["%-- Extrinsic parameters (position of right camera wrt left camera):",
                f"%-- X_right = rodrigues(om) * X_left + T, T in {unit}", "",
                "%-- Rotation vector:", assign("om"), "",
                "%-- Translation vector:", assign("T"), ""]
        for p in ("om", "T"):
            if f"{p}_error" in variables:
                out += [f"%-- {p} uncertainty:", assign(f"{p}_error"), ""]
    return "\n".join(out) + "\n"


def _variables(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    p = existing_file(path, what="Bouguet calibration file")
    data = p.read_bytes()
    if p.suffix.lower() == ".mat":
        return read_mat5(data, _KNOWN)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")
    return _parse_text(text)


# -- variables ↔ cameras -----------------------------------------------------------------
def _get(v: Mapping[str, np.ndarray], name: str, sizes: tuple[int, ...]) -> np.ndarray:
    if name not in v:
        raise InvalidInput("missing", field=name)
    a = v[name]
    if a.size not in sizes:
        raise InvalidInput(f"expected {' or '.join(map(str, sizes))} numbers, got {a.size}",
                           field=name)
    if not np.isfinite(a).all():
        raise InvalidInput(f"must be finite, got {a.tolist()}", field=name)
    return a


def _intrinsics(v: Mapping[str, np.ndarray], sfx: str) -> tuple[np.ndarray, np.ndarray]:
    fc = _get(v, "fc" + sfx, (2,))
    if not (fc > 0).all():
        raise InvalidInput(f"focal lengths must be > 0, got {fc.tolist()}", field="fc" + sfx)
    cc = _get(v, "cc" + sfx, (2,))
    alpha = _get(v, "alpha_c" + sfx, (1,))[0] if "alpha_c" + sfx in v else 0.0
    kc = _get(v, "kc" + sfx, (4, 5))
    skew = float(alpha) * float(fc[0])  # Python floats overflow to inf without a warning
    K = np.array([[fc[0], skew, cc[0]], [0.0, fc[1], cc[1]], [0.0, 0.0, 1.0]])
    return K, kc


def _camera(name: str, wh: tuple[int, int], K: np.ndarray, kc: np.ndarray,
            om: np.ndarray | None = None, T: np.ndarray | None = None) -> Camera:
    """A camera at the world origin, or at ``X_c = rodrigues(om) X + T`` (metres)."""
    try:
        if om is None:
            return Camera(name, wh, K, kc, np.eye(3), np.zeros(3))
        return Camera.from_rvec(name, wh, K, kc, om, T)
    except InvalidInput as exc:  # the Camera's field, named as the toolbox's variable
        field = {"K": "fc, cc, alpha_c", "dist": "kc", "R": "om", "rotation": "om", "t": "T",
                 "size": "nx, ny"}.get(exc.field or "", exc.field)
        raise InvalidInput(exc.message, field=f"{field} ({name} camera)") from None


def _image_size(v: Mapping[str, np.ndarray], size: tuple[int, int] | None) -> tuple[int, int]:
    if "nx" in v or "ny" in v:
        nx, ny = _get(v, "nx", (1,))[0], _get(v, "ny", (1,))[0]
        if not (0 < nx < 2**31 and 0 < ny < 2**31 and nx == int(nx) and ny == int(ny)):
            raise InvalidInput(f"expected whole pixels > 0, got nx = {nx}, ny = {ny}",
                               field="nx")
        found = (int(nx), int(ny))
        if size is not None and tuple(size) != found:
            raise InvalidInput(f"size={tuple(size)} given but the file says {found}",
                               field="size")
        return found
    if size is None:
        raise InvalidInput("image size (nx, ny) is not in the file; pass size=(width, height)",
                           field="nx")
    return size


def read_bouguet(path: str | os.PathLike[str], *, length_unit: str = "mm",
                 size: tuple[int, int] | None = None,
                 names: Sequence[str] | None = None) -> CameraRig:
    """Read a Bouguet toolbox calibration (``.mat`` or ``.m``) as a rig.

    Parameters
    ----------
    path
        ``Calib_Results.mat`` / ``.m`` (one camera) or ``Calib_Results_stereo.mat``
        (or a ``.m`` file with the stereo variable names).
    length_unit
        Unit of ``T`` (that of the calibration board's square size), usually mm.
    size
        Image ``(width, height)`` in pixels, needed only when the file has no ``nx``,
        ``ny``.
    names
        Camera names; default ``("left", "right")`` or ``("camera",)``.

    Returns
    -------
    CameraRig
        One or two cameras.  Stereo: the left camera is the world frame (``R = I``,
        ``t = 0``); the right one has ``R = rodrigues(om)``, ``t = T`` in metres.  A
        one-camera file gives intrinsics only, with ``R = I``, ``t = 0``.

    Raises
    ------
    InvalidInput
        Unreadable file, missing or malformed variable (named), no image size.
    """
    with reading(path, _FMT):
        scale = length_scale(length_unit, source=path, field="length_unit")
        v = _variables(path)
        stereo = any(f"fc_{s}" in v for s in _SIDES)
        if not stereo and "fc" not in v:
            raise InvalidInput("neither fc (one camera, Calib_Results) nor fc_left / fc_right "
                               "(stereo, Calib_Results_stereo) found", field="fc")
        wh = _image_size(v, size)
        default = _SIDES if stereo else ("camera",)
        names = default if names is None else tuple(names)
        if len(names) != len(default):
            raise InvalidInput(f"expected {len(default)} names, got {len(names)}",
                               field="names")
        if not stereo:
            return CameraRig((_camera(names[0], wh, *_intrinsics(v, "")),))
        om = _get(v, "om", (3,))
        with np.errstate(over="ignore"):  # an overflow to inf is refused by Camera
            T = _get(v, "T", (3,)) * scale
        if np.abs(om).max() > 1e6:
            raise InvalidInput(f"not a rotation vector: {om.tolist()}", field="om")
        return CameraRig((_camera(names[0], wh, *_intrinsics(v, "_left")),
                          _camera(names[1], wh, *_intrinsics(v, "_right"), om, T)))


def read_bouguet_errors(path: str | os.PathLike[str], *, length_unit: str = "mm"
                        ) -> dict[str, np.ndarray]:
    """The toolbox's uncertainties (``*_error`` variables) of a calibration file.

    The toolbox reports about three standard deviations.

    Returns
    -------
    dict
        Parameter name → uncertainty array, e.g. ``{"fc_left": (2,), "kc_left": (5,),
        "om": (3,), "T": (3,)}``, in the file's units except ``T`` (metres, after
        ``length_unit``).  Only the variables present in the file.
    """
    with reading(path, _FMT):
        scale = length_scale(length_unit, source=path, field="length_unit")
        v = _variables(path)
        out = {}
        for p in _INTRINSICS + _STEREO:
            if f"{p}_error" in v:
                sizes = _SIZES[p.removesuffix("_left").removesuffix("_right")]
                with np.errstate(over="ignore"):
                    out[p] = _get(v, f"{p}_error", sizes) * (scale if p == "T" else 1.0)
        return out


def write_bouguet(path: str | os.PathLike[str], rig: CameraRig, *, length_unit: str = "mm",
                  errors: Mapping[str, np.ndarray] | None = None) -> None:
    """Write a one- or two-camera rig as a Bouguet toolbox file (atomically).

    ``.mat`` gives a MATLAB v5 data file with the toolbox's variables (plus ``KK``,
    or ``KK_left``, ``KK_right`` and ``R``); ``.m`` the toolbox's script layout.  A
    stereo rig is written relative to its first camera (``om``, ``T`` of the second
    w.r.t. the first), so the rig's world frame is not kept; a one-camera file holds
    intrinsics only.  Camera names are not kept (the format has none).
    ``alpha_c = K[0, 1] / K[0, 0]``; numbers are written exactly (shortest repr in
    ``.m``, float64 in ``.mat``), but ``om`` is recomputed from ``R`` (to ~1e-15).

    Parameters
    ----------
    path
        Output ``.mat`` or ``.m`` file.
    rig
        One camera, or two (left, right) of the same image size.
    length_unit
        Unit to write ``T`` (and ``T_error``) in.
    errors
        Uncertainties to store as ``*_error`` variables, keyed like
        :func:`read_bouguet_errors` returns them (``T`` in metres).
    """
    scale = length_scale(length_unit, source=path, field="length_unit")
    suffix = Path(path).suffix.lower()
    if suffix not in (".mat", ".m"):
        raise InvalidInput(f"expected a .mat or .m file, got {suffix!r}", source=path)
    if not isinstance(rig, CameraRig) or len(rig) not in (1, 2):
        raise InvalidInput("expected a CameraRig of 1 or 2 cameras", source=path, field="rig")
    stereo = len(rig) == 2
    if stereo and rig[0].size != rig[1].size:
        raise InvalidInput(f"both cameras must share one image size, got {rig[0].size} and "
                           f"{rig[1].size}", source=path, field="rig")
    v: dict[str, np.ndarray] = {"nx": np.array([float(rig[0].size[0])]),
                                "ny": np.array([float(rig[0].size[1])])}
    for cam, sfx in zip(rig, ("_left", "_right") if stereo else ("",), strict=True):
        K = cam.K
        v.update({"fc" + sfx: np.array([K[0, 0], K[1, 1]]), "cc" + sfx: K[:2, 2].copy(),
                  "alpha_c" + sfx: np.array([K[0, 1] / K[0, 0]]), "kc" + sfx: cam.dist.copy()})
    if stereo:
        R = rig[1].R @ rig[0].R.T
        v["om"] = matrix_to_rodrigues(R)
        v["T"] = (rig[1].t - R @ rig[0].t) / scale
    for name, value in (errors or {}).items():
        base = name.removesuffix("_left").removesuffix("_right")
        if name not in (_STEREO if stereo else _INTRINSICS):
            raise InvalidInput(f"unknown parameter {name!r} for a {len(rig)}-camera file",
                               source=path, field="errors")
        arr = np.asarray(value, dtype=float).reshape(-1)
        if arr.size not in _SIZES[base]:
            raise InvalidInput(f"expected {_SIZES[base]} numbers, got {arr.size}",
                               source=path, field=f"errors[{name!r}]")
        v[f"{name}_error"] = arr / scale if name == "T" else arr
    with atomic_path(path) as tmp:
        if suffix == ".m":
            tmp.write_text(_text(v, stereo, length_unit), encoding="utf-8")
        else:
            from scipy.io import savemat

            mat = {k: a.reshape(-1, 1) for k, a in v.items()}  # column vectors, as Matlab
            if stereo:
                mat.update(KK_left=rig[0].K, KK_right=rig[1].K, R=R)
            else:
                mat["KK"] = rig[0].K
            savemat(tmp, mat, format="5")
