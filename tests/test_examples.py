"""The README's quickstart and the main-job example run as a user would run them; every option of
the scripts in examples/ and benchmarks/ says what it does."""

from __future__ import annotations

import ast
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
    """Every script the README runs exists, and every console script it runs is installed by
    pyproject.toml (the main job is ``vfts-tasks``)."""
    text = (ROOT / "README.md").read_text()
    scripts = re.findall(r"\.venv/bin/python (examples/\S+\.py|benchmarks/\S+\.py)", text) + re.findall(
        r"`python (benchmarks/\S+\.py)", text
    )
    commands = set(re.findall(r"\.venv/bin/(vfts-[a-z0-9-]*[a-z0-9])", text))
    installed = re.findall(r"^(vfts-[a-z0-9-]*[a-z0-9]) = ", (ROOT / "pyproject.toml").read_text(), flags=re.M)
    assert "vfts-tasks" in commands and len(scripts) >= 4, (commands, scripts)  # the main job and the benchmarks
    for script in scripts:
        assert (ROOT / script).is_file(), script
    for command in commands:
        assert command in installed, f"README runs {command}, which pyproject.toml does not install"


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
    with pytest.raises(SystemExit) as done:  # the script exits with its status, as the console scripts do
        runpy.run_path(str(ROOT / "examples" / "lower_onto_bed.py"), run_name="__main__")
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert "stopped:" in out and "estimated wrench, base" in out


def test_readme_skills_example_runs(capsys) -> None:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    assert len(blocks) >= 2, "README has no skills example"
    exec(compile(blocks[1], "README skills example", "exec"), {})
    blanket, limb = capsys.readouterr().out.splitlines()
    assert blanket.split() == ["True", "True", "True"]  # grasp, cover, and the judge: it covers
    ok, wiped, cleaned = limb.split()
    assert ok == "True" and float(wiped) >= 0.8 and float(cleaned) > 0.9


def test_robustness_plot_is_an_svg_with_one_line_per_task() -> None:
    """``vfts-robustness --svg`` draws each task's figure against the noise scale."""
    import xml.etree.ElementTree as ET

    from skills.cli.robustness import svg_plot, task_percent
    blanket = {"trials": 4, "successes": 3, "mean_cleaned": float("nan")}
    limb = {"trials": 4, "successes": 4, "mean_cleaned": 0.9}
    points = [(k, {"grasp": blanket, "thigh": limb}) for k in (0.0, 1.0, 2.0)]
    assert task_percent(points[0][1], "grasp") == 75.0 and task_percent(points[0][1], "thigh") == pytest.approx(90.0)
    root = ET.fromstring(svg_plot(points, ["grasp", "thigh"], 4))
    lines = root.findall("{http://www.w3.org/2000/svg}polyline")
    assert len(lines) == 2
    ys = [[float(p.split(",")[1]) for p in line.get("points").split()] for line in lines]
    assert len(ys[0]) == 3 and ys[0][0] > ys[1][0]  # 75 % is drawn lower (larger y) than 90 %


def test_robustness_latency_figures_are_the_peak_force_false_successes_and_mean_duration() -> None:
    from skills.cli.robustness import latency_figures

    def rec(task: str, own: bool, judged: bool, peak: float, duration: float) -> dict:
        return {"task": task, "result": {"success": own, "duration": duration},
                "judged": {"success": judged, "metrics": {"peak_true_force_n": peak}}}

    records = [rec("grasp", True, True, 6.0, 20.0), rec("grasp", True, False, 9.5, 30.0),
               rec("grasp", False, False, 3.0, 10.0), rec("cover", True, True, 30.0, 99.0)]
    peak, false_ok, duration = latency_figures(records, "grasp")
    assert peak == 9.5 and false_ok == 1 and duration == pytest.approx(20.0)


def test_every_option_of_the_examples_and_benchmarks_has_a_help_text() -> None:
    missing = []
    for path in sorted([*(ROOT / "examples").glob("*.py"), *(ROOT / "benchmarks").glob("*.py")]):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "add_argument"
                    and not any(k.arg == "help" for k in node.keywords)):
                missing.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not missing, missing
