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


def _sha8(source: str) -> str:
    import hashlib

    return hashlib.sha256(source.encode()).hexdigest()[:8]


def test_trial_ids_are_safe_readable_and_unique():
    from gaitscope.naming import is_safe_id, trial_ids

    sources = ["..c3d", "...c3d", "walk ü.c3d", "walk u.c3d", "Walk-U.c3d", "walk ä.c3d",
               "P7/barefoot/walk3.trc", "a.b.c.c3d", "cohort.csv.c3d", "CON.c3d",
               "x" * 100 + ".c3d", "三.c3d", ".hidden.c3d", "straße.c3d", "a/../b.c3d"]
    ids = trial_ids(sources, reserved=["cohort.csv"])
    assert dict(zip(sources, ids, strict=True)) == {
        "..c3d": f"trial-{_sha8('..c3d')}",             # nothing readable: trial + hash
        "...c3d": f"trial-{_sha8('...c3d')}",
        "walk ü.c3d": f"walk-u-{_sha8('walk ü.c3d')}",    # three ids the same ignoring case
        "walk u.c3d": f"walk-u-{_sha8('walk u.c3d')}",
        "Walk-U.c3d": f"Walk-U-{_sha8('Walk-U.c3d')}",
        "walk ä.c3d": "walk-a",
        "P7/barefoot/walk3.trc": "P7__barefoot__walk3",
        "a.b.c.c3d": "a.b-c",                             # one dot
        "cohort.csv.c3d": f"cohort.csv-{_sha8('cohort.csv.c3d')}",   # the batch's own file
        "CON.c3d": "_CON",                                # a device name elsewhere
        "x" * 100 + ".c3d": "x" * 55 + "-" + _sha8("x" * 100 + ".c3d"),   # 64 characters
        "三.c3d": f"trial-{_sha8('三.c3d')}",
        ".hidden.c3d": "hidden",
        "straße.c3d": "strasse",
        "a/../b.c3d": "a__b",
    }
    assert all(is_safe_id(i) for i in ids)
    assert len({i.casefold() for i in ids}) == len(ids)
    assert trial_ids(["S01/walk.c3d"], drop_suffix=False) == ["S01__walk.c3d"]
    assert [is_safe_id(n) for n in (".", "..", "a/b", ".a", "a.", "a.b.c", "NUL", "", "a b",
                                    "S01_normal_01", "trial-2ee96d29")] == [False] * 9 + [True] * 2
    with pytest.raises(InvalidInput, match="twice") as e:
        trial_ids(["a/b.c3d", "a/b.c3d"])
    assert e.value.source == "a/b.c3d"
