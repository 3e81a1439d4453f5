"""The result folder: one format for what every set-up writes, the report reads and the
batch collects.

- :mod:`~gaitscope.results.layout` — file names, result kinds, the manifest and its
  schema version, finding the trials of a session;
- :mod:`~gaitscope.results.folder` — :class:`ResultFolder`: built aside, published
  whole, never over a folder that is not gaitscope's;
- :mod:`~gaitscope.results.files` — each file's writer and reader, side by side;
- :mod:`~gaitscope.results.load` — :func:`load_result`: a folder back as one object;
- :mod:`~gaitscope.results.cohort` — a batch's cohort table and failure list.
"""

from gaitscope.results import layout
from gaitscope.results.files import (
    calibration_brief,
    read_events,
    read_twin_check,
    to_json,
    write_calibration_report,
    write_cycles,
    write_events,
    write_json,
    write_parameters,
    write_twin_check,
)
from gaitscope.results.folder import ResultFolder, check_target, publish_dir
from gaitscope.results.layout import (
    KINDS,
    MANIFEST,
    SCHEMA_VERSION,
    ResultKind,
    find_trials,
    is_result_dir,
    kind_of,
    read_manifest,
)
from gaitscope.results.load import ResultData, load_result

__all__ = ["KINDS", "MANIFEST", "SCHEMA_VERSION", "ResultData", "ResultFolder", "ResultKind",
           "calibration_brief", "check_target", "find_trials", "is_result_dir", "kind_of",
           "layout", "load_result", "publish_dir", "read_events", "read_manifest",
           "read_twin_check", "to_json", "write_calibration_report", "write_cycles",
           "write_events", "write_json", "write_parameters", "write_twin_check"]
