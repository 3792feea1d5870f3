"""The README's quickstart and the main-job example run as a user would run them."""

from __future__ import annotations

import re
import runpy
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_readme_quickstart_runs(capsys) -> None:
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "README has no python quickstart"
    exec(compile(blocks[0], "README quickstart", "exec"), {})
    out = capsys.readouterr().out
    fz = float(re.search(r"force in the base frame \(N\): \[.*?\s(\S+)\]", out, flags=re.S).group(1))
    assert 3.0 < fz < 8.0  # the comment in the README says about +5 N, up


def test_readme_commands_name_existing_files() -> None:
    text = (ROOT / "README.md").read_text()
    for script in re.findall(r"\.venv/bin/python (examples/\S+\.py|benchmarks/\S+\.py)", text) + re.findall(
        r"`python (benchmarks/\S+\.py)", text
    ):
        assert (ROOT / script).is_file(), script


def test_lower_onto_bed_stops_on_contact() -> None:
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        from lower_onto_bed import lower_onto_bed
    finally:
        sys.path.pop(0)
    out = lower_onto_bed(seed=0, noise_scale=0.0, threshold=3.0)
    assert out["stop_reason"] == "vertical force above 3.0 N"
    assert out["estimated_base"][2] > 3.0
    assert out["true_contact_base"][2] > 3.0  # it really touched the bed
    assert 0.05 < out["lift_travel_m"] < 0.3


def test_main_job_script_prints_the_wrench(capsys, monkeypatch) -> None:
    monkeypatch.setattr(sys, "argv", ["lower_onto_bed.py", "--seed", "1"])
    runpy.run_path(str(ROOT / "examples" / "lower_onto_bed.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "stopped:" in out and "estimated wrench, base" in out


def test_readme_skills_example_runs(capsys) -> None:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    assert len(blocks) >= 2, "README has no skills example"
    exec(compile(blocks[1], "README skills example", "exec"), {})
    ok_grasp, ok_cover, cleaned = capsys.readouterr().out.split()
    assert ok_grasp == "True" and ok_cover == "True" and float(cleaned) > 0.9
