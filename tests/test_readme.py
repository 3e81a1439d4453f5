"""The README's library examples run as printed, and its format table names what
``gaitscope.io`` exports."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from gaitscope import io
from gaitscope.pipelines.twin import simulate

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), re.S)


def test_the_io_example_runs_as_printed(tmp_path, monkeypatch):
    scene, _ = simulate("analysis", tmp_path)
    monkeypatch.chdir(tmp_path)
    env: dict = {}
    exec(compile(_blocks()[0], "README.md", "exec"), env)
    truth = scene.trial
    np.testing.assert_allclose(env["knee"], truth.angles["knee_flexion_l"], atol=1e-3)
    np.testing.assert_allclose(env["asis"], truth.motion["asis_r"], atol=1e-6)
    assert env["motion"].n_frames == truth.motion.n_frames
    assert io.read("copy.trc").n_frames == truth.motion.n_frames


def test_every_reader_and_writer_in_the_format_table_is_exported():
    table = README.read_text().split("| format | read | write | notes |")[1].split("\n\n")[0]
    names = set(re.findall(r"`((?:read|write|encode|decode|iter|video)_\w+)`", table))
    assert len(names) > 20
    missing = [n for n in sorted(names) if not callable(getattr(io, n, None))]
    assert missing == []
