"""One rank of the DDP training test (tests/test_ddp.py starts two under torchrun).

    python -m torch.distributed.run --standalone --nproc_per_node 2 tests/ddp_worker.py CONFIG.json OUT_DIR

Trains with the JSON config and writes this rank's final weight digest to OUT_DIR/rank<R>.txt.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import torch

from estimator.training.config import config_from_dict
from estimator.training.trainer import train


def main() -> int:
    config, out = Path(sys.argv[1]), Path(sys.argv[2])
    torch.set_num_threads(1)
    result = train(config_from_dict(json.loads(config.read_text())))
    (out / f"rank{os.environ['RANK']}.txt").write_text(result.weights_sha256)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
