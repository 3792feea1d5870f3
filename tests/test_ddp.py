"""Training under torchrun: two gloo ranks on the CPU write one checkpoint, and their weights agree."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from estimator.model.checkpoint import load_checkpoint
from estimator.data.layout import write_sample
from estimator.training.trainer import weights_digest

ROOT = Path(__file__).resolve().parents[1]


def _dataset(root: Path) -> None:
    """A tiny dataset whose image shows the force (a bright square moved by Fx, Fy)."""
    rng = np.random.default_rng(0)
    for s in range(3):
        for k in range(12):
            fx, fy = rng.uniform(-2.5, 2.5, 2)
            w = np.array([fx, fy, -4 + fx, 0.1 * fy, -0.1 * fx, 0.02 * fx * fy])
            img = np.full((480, 640, 3), 40, np.uint8)
            cx, cy = int(300 - 50 * fy), int(285 + 50 * fx)
            img[cy - 30:cy + 30, cx - 30:cx + 30] = 255
            t = 1663012345.0 + 1000 * s + k / 10
            write_sample(root / "train" / f"s{s}", t, img, t + 0.008, w)


def test_two_gloo_ranks_write_one_checkpoint_and_agree(tmp_path) -> None:
    data, out = tmp_path / "data", tmp_path / "run"
    _dataset(data)
    out.mkdir()
    config = {"data_roots": [str(data)], "val_split": None, "val_fraction": 0.3, "test_split": "test",
              "iterations": 6, "batch_size": 2, "val_every": 3, "log_every": 3, "val_batch_size": 4,
              "output_dir": str(out), "device": "cpu", "progress": False, "seed": 0, "learning_rate": 1e-3,
              "preprocess": {"resize_short": 96, "crop_size": 64, "crop_top": 16}}
    cfg_path = tmp_path / "config.json"
    cfg_path.write_text(json.dumps(config))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
         str(ROOT / "tests" / "ddp_worker.py"), str(cfg_path), str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    digests = [(out / f"rank{r}.txt").read_text() for r in (0, 1)]
    assert len(digests[0]) == 64 and digests[0] == digests[1], "the ranks' weights differ"
    assert sorted(p.name for p in out.glob("*.pt")) == ["best.pt", "last.pt"]  # written once, by rank 0
    model, meta = load_checkpoint(out / "last.pt")
    assert meta.step == 6 and weights_digest(model.state_dict()) == digests[0]
