"""The cohort report of a batch's output: numbers equal to cohort.csv, failures shown."""

from __future__ import annotations

import re

import numpy as np
import pytest

from gaitscope.batch import run_batch, twin_jobs
from gaitscope.errors import InvalidInput
from gaitscope.report import build_report, write_pdf, write_report
from gaitscope.results.cohort import read_cohort_csv


@pytest.fixture(scope="module")
def batch_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("batch")
    run_batch(twin_jobs(3, seed=2, patterns=("normal", "drop_foot")), out, serial=True)
    with open(out / "failures.csv", "a", encoding="utf-8") as f:      # one failed trial
        f.write("S09_normal_01,S09_normal_01.c3d,truncated file\n")
    return out


def _row(html: str, attr: str, value: str) -> list[str]:
    row = re.search(rf'<tr {attr}="{re.escape(value)}">(.*?)</tr>', html, re.S).group(1)
    return [re.sub(r"<[^>]+>", "", c).strip() for c in re.findall(r"<td[^>]*>(.*?)</td>",
                                                                  row, re.S)]


def test_cohort_numbers_equal_the_table(batch_dir):
    html = build_report(batch_dir)
    assert "<title>Cohort report" in html and 'data-section="conditions"' in html
    rows = read_cohort_csv(batch_dir / "cohort.csv")
    assert len(rows) == 6
    for cond in ("normal", "drop_foot"):
        group = [r for r in rows if r["condition"] == cond]
        cells = _row(html, "data-condition", cond)
        assert cells[0] == cond and int(cells[1]) == len(group) == 3 and int(cells[2]) == 3
        speed = np.array([r["speed_m_s"] for r in group])
        mean, sd = (float(v) for v in cells[3].split("±"))
        assert mean == pytest.approx(speed.mean(), abs=0.005)           # 2 decimals
        assert sd == pytest.approx(speed.std(ddof=1), abs=0.005)
        gps = np.array([(r["gps_deg_L"] + r["gps_deg_R"]) / 2 for r in group])
        assert float(cells[7].split("±")[0]) == pytest.approx(gps.mean(), abs=0.005)
    first = rows[0]
    cells = _row(html, "data-trial", first["trial_id"])
    assert float(cells[4]) == pytest.approx(first["speed_m_s"], abs=0.005)
    assert "S09_normal_01.c3d" in html and "truncated file" in html
    assert "data:image/png;base64," in html and "http://" not in html and "https://" not in html


def test_cohort_report_and_pdf_are_written(batch_dir, tmp_path):
    out = write_report(batch_dir, tmp_path / "cohort.html", title="Study X")
    assert "<title>Study X</title>" in out.read_text(encoding="utf-8")
    pdf = write_pdf(batch_dir, tmp_path / "cohort.pdf")
    assert pdf.read_bytes().startswith(b"%PDF")


def test_corrupt_cohort_table_names_the_file(batch_dir, tmp_path):
    bad = tmp_path / "bad"
    bad.mkdir()
    text = (batch_dir / "cohort.csv").read_text(encoding="utf-8").splitlines()
    cols = text[0].split(",")
    k = cols.index("speed_m_s")
    cells = text[1].split(",")
    cells[k] = "fast"
    (bad / "cohort.csv").write_text("\n".join([text[0], ",".join(cells)]) + "\n",
                                    encoding="utf-8")
    with pytest.raises(InvalidInput, match="cohort.csv"):
        write_report(bad, tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()
