"""Cohort trial names: built and parsed by one module."""

import pytest

from gaitscope.errors import InvalidInput
from gaitscope.naming import parse_trial_name, subject_id, subject_of, trial_name


def test_names_round_trip():
    assert subject_id(0) == "S01" and subject_id(119, width=3) == "S120"
    name = trial_name("S03", "in_toeing", 6)
    assert name == "S03_in_toeing_07"
    assert parse_trial_name(f"x/{name}.c3d") == ("S03", "in_toeing", 7)
    with pytest.raises(InvalidInput, match="S01_normal_01"):
        parse_trial_name("walk.c3d")
    with pytest.raises(InvalidInput):
        trial_name("S_1", "normal", 0)                  # a subject with "_" would not parse


def test_subject_from_the_name_else_the_folders(tmp_path):
    (tmp_path / "P7" / "barefoot").mkdir(parents=True)
    walk = tmp_path / "P7" / "barefoot" / "walk3.trc"
    walk.write_text("")
    assert subject_of(walk, tmp_path) == ("P7", "barefoot")
    named = tmp_path / "P7" / "S02_normal_01.c3d"
    named.write_text("")
    assert subject_of(named, tmp_path) == ("S02", "normal")
    alone = tmp_path / "trial.c3d"
    alone.write_text("")
    assert subject_of(alone, tmp_path) == ("trial", "")
