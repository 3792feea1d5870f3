"""examples/synthetic_table1.py end to end at a tiny size: generate, train both models, evaluate."""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_generate_train_and_evaluate_write_table_one(tmp_path, monkeypatch) -> None:
    out = tmp_path / "run"
    monkeypatch.setattr(sys, "argv", ["synthetic_table1.py", "--out", str(out), "--sessions", "1", "--test-sessions", "1", "--seconds", "2",
                                      "--iterations", "2", "--effort-iterations", "10"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(ROOT / "examples" / "synthetic_table1.py"), run_name="__main__")
    assert done.value.code == 0
    table = (out / "table1.md").read_text()
    for split in ("## test", "## seen"):
        assert split in table
    rows = json.loads((out / "table1.json").read_text())
    for split in ("test", "seen"):
        assert [r["method"] for r in rows[split]] == ["Zero-Guesser", "Mean-Guesser", "Effort Baseline", "VFTS-Net"]
    assert (out / "data" / "seen").is_dir() and (out / "vfts" / "best.pt").is_file() and (out / "effort" / "best.pt").is_file()
