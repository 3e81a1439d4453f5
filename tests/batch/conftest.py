"""A tiny synthetic cohort on disk and one 2-process LocalCluster for the batch tests."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from gaitscope import io
from gaitscope.naming import subject_id, trial_name
from gaitscope.sim.cohort import cohort

PATTERNS = ("normal", "drop_foot")
CORRUPT = "S03_broken_01.c3d"


def write_cohort(folder: Path, n_subjects: int = 3) -> Path:
    """``n_subjects`` × (normal, drop_foot) × 1 C3D trials, as ``simulate --scene cohort``
    names them."""
    folder.mkdir(parents=True, exist_ok=True)
    for item in cohort(n_subjects, PATTERNS, 1, seed=0):
        name = f"{trial_name(subject_id(item.subject), item.pattern, item.repeat)}.c3d"
        io.write(folder / name, item.trial)
    return folder


@pytest.fixture(scope="session")
def cohort_master(tmp_path_factory) -> Path:
    """Six good trials and one corrupt C3D (written once; copy before changing)."""
    folder = write_cohort(tmp_path_factory.mktemp("cohort") / "trials")
    (folder / CORRUPT).write_bytes(b"this is not a C3D file" * 8)
    return folder


@pytest.fixture
def cohort_dir(cohort_master, tmp_path) -> Path:
    """A private copy of :func:`cohort_master`."""
    return Path(shutil.copytree(cohort_master, tmp_path / "trials"))


@pytest.fixture(scope="session")
def cluster_client():
    """A LocalCluster of 2 worker processes (1 thread each), shared by the tests."""
    pytest.importorskip("distributed")
    from gaitscope.cluster import client

    with client(n_workers=2, threads_per_worker=1, processes=True) as c:
        yield c
