"""A result folder is built aside and published whole, with its manifest; gaitscope
replaces only its own results and leaves nothing half-written."""

from __future__ import annotations

import json
import os
import stat

import pytest

from gaitscope.errors import InvalidInput
from gaitscope.results import (
    MANIFEST,
    SCHEMA_VERSION,
    ResultFolder,
    find_trials,
    is_result_dir,
    kind_of,
    read_manifest,
)
from gaitscope.results.layout import FORMAT


def _leftovers(parent):
    return sorted(p.name for p in parent.iterdir() if ".tmp-" in p.name or ".old-" in p.name)


def test_published_whole_with_its_manifest(tmp_path):
    target = tmp_path / "walk"
    with ResultFolder(target, "analysis", inputs={"trial": tmp_path / "w.c3d"},
                      options={"cutoff_hz": 6.0, "measure": ("leg_length_l=940",)}) as f:
        (f.path / "parameters.json").write_text("{}")
        assert not target.exists()                  # nothing visible while it is built
    doc = read_manifest(target)
    assert doc["format"] == FORMAT and doc["schema_version"] == SCHEMA_VERSION
    assert doc["kind"] == "analysis" and doc["files"] == ["parameters.json"]
    assert doc["inputs"] == {"trial": str(tmp_path / "w.c3d")}
    assert doc["options"] == {"cutoff_hz": 6.0, "measure": ["leg_length_l=940"]}
    assert f.files == sorted([target / MANIFEST, target / "parameters.json"])
    assert kind_of(target) == "analysis" and _leftovers(tmp_path) == []


def test_an_older_result_is_replaced_whole_and_kept_on_failure(tmp_path):
    target = tmp_path / "walk"
    with ResultFolder(target, "analysis") as f:
        (f.path / "parameters.json").write_text('{"old": 1}')
        (f.path / "cycles_L.csv").write_text("old")
    with pytest.raises(RuntimeError), ResultFolder(target, "analysis") as f:
        (f.path / "parameters.json").write_text('{"new": 1}')
        raise RuntimeError("the disk is full")
    assert json.loads((target / "parameters.json").read_text()) == {"old": 1}
    with ResultFolder(target, "analysis") as f:
        (f.path / "parameters.json").write_text('{"new": 1}')
    assert sorted(p.name for p in target.iterdir()) == sorted([MANIFEST, "parameters.json"])
    assert _leftovers(tmp_path) == []               # no old cycles_L.csv beside the new


def test_a_folder_that_is_not_gaitscopes_is_refused(tmp_path):
    mine = tmp_path / "data"
    mine.mkdir()
    (mine / "subject.c3d").write_bytes(b"precious")
    with pytest.raises(InvalidInput) as e, ResultFolder(mine, "analysis"):
        pass
    assert e.value.field == "out" and "not gaitscope's results" in str(e.value)
    assert (mine / "subject.c3d").read_bytes() == b"precious"
    (tmp_path / "file").write_text("x")
    with pytest.raises(InvalidInput, match="not a folder"), ResultFolder(tmp_path / "file",
                                                                         "analysis"):
        pass
    empty = tmp_path / "empty"
    empty.mkdir()
    with ResultFolder(empty, "walkway") as f:                 # an empty folder is fine
        (f.path / "bones.json").write_text("{}")
    assert kind_of(empty) == "walkway"


def test_files_honour_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        with ResultFolder(tmp_path / "r", "analysis") as f:
            (f.path / "parameters.json").write_text("{}")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "r" / "parameters.json").stat().st_mode)
    assert mode == 0o644 and stat.S_IMODE((tmp_path / "r").stat().st_mode) == 0o755


def test_a_session_of_trials(tmp_path):
    with ResultFolder(tmp_path / "s", "session") as s:
        for k in (1, 2):
            sub = s.subfolder(f"person_{k}", "mocap")
            (sub / "reconstruction.json").write_text("{}")
    assert kind_of(tmp_path / "s") == "session" and not is_result_dir(tmp_path / "s")
    assert find_trials(tmp_path / "s") == [tmp_path / "s" / "person_1",
                                           tmp_path / "s" / "person_2"]
    assert read_manifest(tmp_path / "s" / "person_2")["files"] == ["reconstruction.json"]


def test_manifests_of_other_tools_or_newer_versions_are_named(tmp_path):
    (tmp_path / MANIFEST).write_text(json.dumps({"format": FORMAT, "kind": "analysis",
                                                 "schema_version": SCHEMA_VERSION + 1}))
    with pytest.raises(InvalidInput) as e:
        read_manifest(tmp_path)
    assert e.value.field == "schema_version"
    (tmp_path / MANIFEST).write_text('{"format": "something else"}')
    with pytest.raises(InvalidInput, match="format"):
        kind_of(tmp_path)


def test_legacy_folders_are_known_by_their_files(tmp_path):
    for kind, marker in (("walkway", "bones.json"), ("rgbd", "rgbd.json"),
                         ("mocap", "reconstruction.json"), ("analysis", "parameters.json")):
        folder = tmp_path / kind
        folder.mkdir()
        (folder / marker).write_text("{}")
        (folder / "parameters.json").write_text("{}")      # every kind but the walkway's
        assert kind_of(folder) == kind
    assert kind_of(tmp_path) is None
    assert find_trials(tmp_path) == sorted(tmp_path / k for k in
                                           ("analysis", "mocap", "rgbd", "walkway"))
    (tmp_path / "demo_summary.json").write_text("{}")          # the old demo's folder
    assert kind_of(tmp_path) == "session"


def test_a_folder_with_a_users_file_beside_results_is_not_gaitscopes(tmp_path):
    """A folder holding a result file's name *and* anything else is refused: gaitscope
    never deletes a user's file (and one added to a result folder is kept, too)."""
    user = tmp_path / "u"
    user.mkdir()
    (user / "parameters.json").write_text("{}")
    (user / "thesis.docx").write_text("years of work")
    with pytest.raises(InvalidInput, match="not gaitscope's"), ResultFolder(user, "analysis"):
        pass
    assert (user / "thesis.docx").read_text() == "years of work"
    with ResultFolder(tmp_path / "r", "analysis") as f:
        (f.path / "parameters.json").write_text("{}")
    (tmp_path / "r" / "notes.txt").write_text("mine")          # added after publishing
    with pytest.raises(InvalidInput, match="not gaitscope's"), ResultFolder(tmp_path / "r",
                                                                            "analysis"):
        pass
    assert (tmp_path / "r" / "notes.txt").is_file()


def test_relative_targets_and_the_current_folder(tmp_path, monkeypatch):
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    for _ in range(2):                                         # published, then replaced
        with ResultFolder("../o1", "analysis") as f:
            (f.path / "parameters.json").write_text("{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o1", "work"]
    monkeypatch.chdir(tmp_path / "o1")
    with pytest.raises(InvalidInput, match="current folder"), ResultFolder(".", "analysis"):
        pass
    assert _leftovers(tmp_path) == [] and kind_of(tmp_path / "o1") == "analysis"
