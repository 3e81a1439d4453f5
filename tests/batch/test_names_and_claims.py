"""Trial ids that are safe folder names, and one computation per trial when several
batches share an output folder (claims)."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gaitscope import io
from gaitscope.batch import TrialJob, discover_trials, run_batch
from gaitscope.batch.claims import claim_path, claim_state, claim_trial
from gaitscope.errors import InvalidInput
from gaitscope.naming import is_safe_id
from gaitscope.results.cohort import read_cohort_csv

ODD = ("..c3d", "...c3d", "walk ü.c3d", "walk ä.c3d", "Walk ä.c3d")


@pytest.fixture(scope="module")
def small_walk(tmp_path_factory) -> Path:
    """A 2-s twin walk as a C3D file (written once; copy it)."""
    from gaitscope.sim import walk

    path = tmp_path_factory.mktemp("walk") / "walk.c3d"
    io.write(path, walk(duration_s=2))
    return path


def _folder_of(small_walk: Path, folder: Path, names) -> Path:
    folder.mkdir(parents=True)
    for name in names:
        shutil.copy(small_walk, folder / name)
    return folder


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _write_claim(out: Path, trial_id: str, **doc) -> Path:
    path = claim_path(out, trial_id)
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def test_odd_file_names_each_get_their_own_folder_inside_out(small_walk, tmp_path, capsys):
    from tests.cli.test_app import run

    trials = _folder_of(small_walk, tmp_path / "in", ODD)
    parent = tmp_path / "parent"
    out = parent / "out"
    out.mkdir(parents=True)
    (parent / "keep.txt").write_text("the user's")
    before = sorted(p.name for p in parent.iterdir())
    inode = os.stat(out).st_ino
    code, text, err = run(["batch", "analyze", str(trials), "--out", str(out), "--serial"],
                          capsys)
    assert code == 0, text + err
    assert "5 done, 0 skipped" in " ".join(text.split())
    # the --out folder is the same folder (never moved aside), its parent as it was
    assert os.stat(out).st_ino == inode
    assert sorted(p.name for p in parent.iterdir()) == before
    assert (parent / "keep.txt").read_text() == "the user's"
    # one folder per file, safe and distinct ids, each holding that file's results
    folders = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(folders) == 5 and all(is_safe_id(p.name) for p in folders)
    assert len({p.name.casefold() for p in folders}) == 5
    read = {Path(json.loads((p / "batch.json").read_text())["inputs"]["trial"]).name: p.name
            for p in folders}
    assert sorted(read) == sorted(ODD)
    assert read["walk ä.c3d"].startswith("walk-a-") and read["Walk ä.c3d"].startswith("Walk-a-")
    assert read["..c3d"].startswith("trial-") and read["...c3d"].startswith("trial-")
    assert read["walk ü.c3d"] == "walk-u"
    rows = read_cohort_csv(out / "cohort.csv")
    assert sorted(r["trial_id"] for r in rows) == sorted(read.values())
    assert not [p for p in out.iterdir() if p.name.startswith(".")]    # no claim left
    # a rerun finds them up to date under the same ids
    code, text, _ = run(["batch", "analyze", str(trials), "--out", str(out), "--serial"],
                        capsys)
    assert code == 0 and "0 done, 5 skipped" in " ".join(text.split())


def test_unsafe_or_clashing_ids_are_refused_naming_the_files(tmp_path):
    def job(trial_id, source):
        return TrialJob(trial_id, "analyze", inputs={"trial": source})

    with pytest.raises(InvalidInput, match="cannot name folders") as e:
        run_batch([job("..", "/data/...c3d")], tmp_path / "out", serial=True)
    assert e.value.source == "/data/...c3d" and e.value.field == "trial_id"
    with pytest.raises(InvalidInput, match="ignoring case") as e:
        run_batch([job("walk", "/data/walk.c3d"), job("WALK", "/data/WALK.trc")],
                  tmp_path / "out", serial=True)
    assert "/data/walk.c3d" in str(e.value) and "/data/WALK.trc" in str(e.value)
    assert not (tmp_path / "out").exists()                 # refused before anything


def test_a_trial_claimed_by_a_live_process_is_left_to_it(small_walk, tmp_path, capsys):
    from tests.cli.test_app import run

    trials = _folder_of(small_walk, tmp_path / "in", ("a.c3d", "b.c3d"))
    out = tmp_path / "out"
    out.mkdir()
    claim, holder = claim_trial(out, "a")                  # this test's own process
    assert claim is not None and holder == {}
    staging = out / ".a.tmp-other"                         # the holder's folder being built
    staging.mkdir()
    code, text, err = run(["batch", "analyze", str(trials), "--out", str(out), "--serial"],
                          capsys)
    assert code == 0, text + err
    said = " ".join(text.split())                          # as printed, unwrapped
    assert "1 done, 0 skipped (up to date), 1 being computed by another batch, 0 failed" \
        in said
    assert f"{trials / 'a.c3d'} is being computed by process {os.getpid()} on " \
        f"{socket.gethostname()}" in said
    assert not (out / "a").exists() and (out / "b" / "batch.json").is_file()
    assert staging.is_dir() and claim.path.is_file()       # the holder's, untouched
    assert (out / "failures.csv").read_text().splitlines()[1:] == []   # not a failure
    assert [r["trial_id"] for r in read_cohort_csv(out / "cohort.csv")] == ["b"]
    (again,) = [o for o in run_batch(discover_trials(trials), out, serial=True).outcomes
                if o.trial_id == "a"]
    assert again.status == "busy" and str(os.getpid()) in again.error
    claim.release()
    staging.rmdir()
    result = run_batch(discover_trials(trials), out, serial=True)
    assert [o.status for o in result.outcomes] == ["done", "skipped"]
    assert not claim.path.exists()


def test_a_stale_claim_is_taken_over(small_walk, tmp_path):
    trials = _folder_of(small_walk, tmp_path / "in", ("a.c3d", "b.c3d"))
    out = tmp_path / "out"
    out.mkdir()
    dead = _write_claim(out, "a", pid=_dead_pid(), host=socket.gethostname(),
                        started_s=time.time())
    away = _write_claim(out, "b", pid=1, host="another-host", started_s=time.time() - 7200)
    assert claim_state(dead)[0] == claim_state(away)[0] == "stale"
    result = run_batch(discover_trials(trials), out, serial=True)
    assert [o.status for o in result.outcomes] == ["done", "done"]
    assert not dead.exists() and not away.exists()         # taken over, then released
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_which_claims_are_fresh(tmp_path):
    here, now = socket.gethostname(), time.time()
    cases = {
        "mine": ({"pid": os.getpid(), "host": here, "started_s": now - 1e5}, "fresh"),
        "dead": ({"pid": _dead_pid(), "host": here, "started_s": now}, "stale"),
        "away_young": ({"pid": 1, "host": "another-host", "started_s": now - 60}, "fresh"),
        "away_old": ({"pid": 1, "host": "another-host", "started_s": now - 3700}, "stale"),
    }
    for name, (doc, state) in cases.items():
        assert claim_state(_write_claim(tmp_path, name, **doc))[0] == state, name
    empty = claim_path(tmp_path, "being_written")           # created, not yet written
    empty.touch()
    assert claim_state(empty)[0] == "fresh"
    os.utime(empty, (now - 3700, now - 3700))
    assert claim_state(empty)[0] == "stale"
    assert claim_state(claim_path(tmp_path, "none"))[0] == "free"
    if Path(f"/proc/{os.getpid()}/stat").is_file():        # Linux: a reused process id
        reused = _write_claim(tmp_path, "reused", pid=os.getpid(), host=here,
                              process_start="1", started_s=now)
        assert claim_state(reused)[0] == "stale"


def test_two_batches_on_one_out_compute_each_trial_once(small_walk, tmp_path):
    names = [f"S{k:02d}_normal_01.c3d" for k in range(1, 9)]
    trials = _folder_of(small_walk, tmp_path / "in", names)
    out = tmp_path / "out"
    code = ("import json, sys; from gaitscope.batch import discover_trials, run_batch; "
            "r = run_batch(discover_trials(sys.argv[1]), sys.argv[2], serial=True); "
            "print(json.dumps({o.trial_id: o.status for o in r.outcomes}))")
    other = subprocess.Popen([sys.executable, "-c", code, str(trials), str(out)],
                             stdout=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120                  # wait until it has begun
        while time.monotonic() < deadline and other.poll() is None and \
                not (out.is_dir() and any(out.iterdir())):
            time.sleep(0.01)
        mine = run_batch(discover_trials(trials)[::-1], out, serial=True)
        theirs = json.loads(other.communicate(timeout=300)[0])
    finally:
        other.kill()
        other.wait()
    mine_done = {o.trial_id for o in mine.done}
    theirs_done = {t for t, s in theirs.items() if s == "done"}
    ids = sorted(Path(n).stem for n in names)
    assert not mine_done & theirs_done                     # none computed twice
    assert sorted(mine_done | theirs_done) == ids          # every one computed once
    assert not mine.failed and "failed" not in theirs.values()
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ids
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
