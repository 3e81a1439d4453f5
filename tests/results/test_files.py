"""Each result file's writer and reader agree; JSON is strict; corrupt files are named."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gaitscope.data import Events
from gaitscope.errors import InvalidInput
from gaitscope.results import read_events, to_json, write_cycles, write_events, write_json
from gaitscope.results.files import read_cycles, read_parameters, write_parameters


def test_json_is_strict(tmp_path):
    doc = {"a": float("nan"), "b": np.float32(1.5), "c": np.arange(3), "d": (1, np.inf),
           "e": np.bool_(True), "f": np.int64(7)}
    assert to_json(doc) == {"a": None, "b": 1.5, "c": [0, 1, 2], "d": [1, None], "e": True,
                            "f": 7}
    text = write_json(tmp_path, "x.json", doc).read_text()
    assert "NaN" not in text and "Infinity" not in text and json.loads(text)["a"] is None


def test_events_round_trip(tmp_path):
    ev = Events(np.array([0.1234564, 0.9, 1.5]), np.array(["L", "R", "L"]),
                np.array(["heel_strike", "toe_off", "heel_strike"]))
    t, s, k = read_events(write_events(tmp_path, ev))
    np.testing.assert_allclose(t, ev.time_s, atol=5e-7)         # written to 1 µs
    assert list(s) == ["L", "R", "L"] and list(k) == list(ev.kind)
    (tmp_path / "events.csv").write_text("time_s,side\n0.1,L\n")
    with pytest.raises(InvalidInput) as e:
        read_events(tmp_path / "events.csv")
    assert e.value.field == "kind" and "events.csv" in str(e.value)


def test_cycles_round_trip_and_grid_checks(tmp_path):
    rng = np.random.default_rng(0)
    cycles = rng.normal(size=(3, 101, 2)) * 10
    path = write_cycles(tmp_path, "L", cycles, ("knee_flexion_l", "hip_flexion_l"))
    back, names = read_cycles(path)
    assert path.name == "cycles_L.csv" and names == ("knee_flexion_l", "hip_flexion_l")
    np.testing.assert_allclose(back, cycles, rtol=1e-5)           # 6 significant digits
    empty, _ = read_cycles(write_cycles(tmp_path, "R", np.zeros((0, 101, 2)), names))
    assert empty.shape == (0, 101, 2)
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], *lines[1:50], *lines[51:]]))   # a row missing
    with pytest.raises(InvalidInput, match="cycles_L.csv"):
        read_cycles(path)


def test_parameters_json_and_csv(tmp_path):
    files = write_parameters(tmp_path, {"model": "joint-centres", "parameters": {
        "speed_m_s": 1.25, "stance_pct_L_mean": float("nan")}})
    doc = read_parameters(files[0])
    assert doc["parameters"] == {"speed_m_s": 1.25, "stance_pct_L_mean": None}
    assert files[1].read_text().splitlines() == ["parameter,value", "speed_m_s,1.25",
                                                 "stance_pct_L_mean,"]
    files[0].write_text(json.dumps({"parameters": {"speed_m_s": "fast"}}))
    with pytest.raises(InvalidInput) as e:
        read_parameters(files[0])
    assert e.value.field == "parameters.speed_m_s"
