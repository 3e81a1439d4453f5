"""Camera geometry: calibration, bundle adjustment, metric scaling, sync, triangulation.

The camera model itself (:class:`~gaitscope.data.Camera`, :class:`~gaitscope.data.CameraRig`)
is part of the data model; this stage computes and refines it from images (seed 002).
"""

from gaitscope.data.camera import Camera, CameraRig

__all__ = ["Camera", "CameraRig"]
